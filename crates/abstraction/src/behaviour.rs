//! Behaviours b = (item, new attribute), and the success test of an abstract transition.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::{AbstractState, Attribute, Item};

/// A single-item behaviour b = (α⁽ⁱ⁾, ξ′) (paper §2.1): try to give one item a new attribute.
///
/// The paper indexes the item by its slot i in the ordered set; in a multiset the slot is
/// named by the item itself (identity *and* current attribute), which is what
/// Δ(X, b) needs to know which copy changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Behaviour {
    /// The item to change, as it is now.
    pub item: Item,
    /// The attribute ξ′ it should have afterwards.
    pub to: Attribute,
}

impl Behaviour {
    /// The behaviour "give `item` the attribute `to`".
    pub const fn new(item: Item, to: Attribute) -> Self {
        Self { item, to }
    }

    /// The item x′ = (α⁽ⁱ⁾, ξ′) the behaviour tries to create.
    pub const fn target(&self) -> Item {
        self.item.with_attribute(self.to)
    }

    /// The success test of an abstract transition (X, b, X′) (paper Eq. 1): X′ holds the
    /// target item x′.
    ///
    /// For multisets we ask that X′ holds *more* copies of x′ than X did, so that a second
    /// copy that already had ξ′ does not count as success. With unique identities (every
    /// paper task but the Sandbox) this is exactly the paper's x′ ∈ X′.
    pub fn succeeded(&self, before: &AbstractState, after: &AbstractState) -> bool {
        let target = self.target();
        after.count(target) > before.count(target)
    }
}

impl fmt::Display for Behaviour {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} -> {}", self.item, self.to)
    }
}

/// Every single-item behaviour of `state`: each distinct item paired with each of the
/// `num_attributes` attributes other than its own (N × (m − 1) behaviours), in canonical order.
pub fn single_item_behaviours(state: &AbstractState, num_attributes: usize) -> Vec<Behaviour> {
    let mut out = Vec::with_capacity(state.len() * num_attributes.saturating_sub(1));
    for item in state.distinct() {
        for a in 0..num_attributes {
            let to = Attribute(u8::try_from(a).expect("at most 256 attributes"));
            if to != item.attribute {
                out.push(Behaviour::new(item, to));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Identity;

    fn item(id: u32, attr: u8) -> Item {
        Item::new(Identity(id), Attribute(attr))
    }

    #[test]
    fn success_means_the_target_item_appeared() {
        let x = AbstractState::new([item(1, 0), item(2, 0)]);
        let b = Behaviour::new(item(2, 0), Attribute(3));
        assert!(b.succeeded(&x, &x.apply(&b).unwrap()));
        assert!(!b.succeeded(&x, &x));
        let other = AbstractState::new([item(1, 3), item(2, 0)]);
        assert!(!b.succeeded(&x, &other));
    }

    #[test]
    fn a_copy_that_already_had_the_attribute_is_not_success() {
        let x = AbstractState::new([item(5, 0), item(5, 3)]);
        let b = Behaviour::new(item(5, 0), Attribute(3));
        assert!(!b.succeeded(&x, &x));
        assert!(b.succeeded(&x, &x.apply(&b).unwrap()));
    }

    #[test]
    fn single_item_behaviours_skip_the_current_attribute_and_duplicates() {
        let x = AbstractState::new([item(1, 0), item(2, 1), item(2, 1)]);
        let bs = single_item_behaviours(&x, 3);
        assert_eq!(bs.len(), 4);
        assert!(bs.iter().all(|b| b.to != b.item.attribute));
    }
}
