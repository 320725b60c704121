//! The abstract state X: a canonical multiset of items.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::{Behaviour, Item};

/// An abstract state X (paper §2.1): a *multiset* of items.
///
/// The items are kept sorted, so two states with the same items in any order are equal and
/// hash alike. Duplicates are kept: the Sandbox can hold two copies of one identity with the
/// same attribute, and `{(boots, in_world), (boots, in_world)}` differs from `{(boots, in_world)}`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(from = "Vec<Item>", into = "Vec<Item>")]
pub struct AbstractState {
    items: Vec<Item>,
}

impl AbstractState {
    /// The state holding exactly these items (in any order).
    pub fn new(items: impl IntoIterator<Item = Item>) -> Self {
        let mut items: Vec<Item> = items.into_iter().collect();
        items.sort_unstable();
        Self { items }
    }

    /// The items, in canonical (sorted) order.
    pub fn items(&self) -> &[Item] {
        &self.items
    }

    /// The number of items, duplicates counted.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the state holds no item.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// How many copies of `item` the state holds.
    pub fn count(&self, item: Item) -> usize {
        let start = self.items.partition_point(|x| *x < item);
        self.items[start..]
            .iter()
            .take_while(|x| **x == item)
            .count()
    }

    /// Whether the state holds at least one copy of `item`.
    pub fn contains(&self, item: Item) -> bool {
        self.items.binary_search(&item).is_ok()
    }

    /// The distinct items, each once, in canonical order.
    pub fn distinct(&self) -> impl Iterator<Item = Item> + '_ {
        self.items
            .iter()
            .enumerate()
            .filter(|(i, x)| *i == 0 || self.items[i - 1] != **x)
            .map(|(_, x)| *x)
    }

    /// Δ(X, b) (paper Eq. 2): one copy of the behaviour's item replaced by the item with the
    /// new attribute (for a two-item behaviour, both items replaced). `None` when X does not
    /// hold the behaviour's items.
    pub fn apply(&self, behaviour: &Behaviour) -> Option<AbstractState> {
        let mut items = self.items.clone();
        for change in behaviour.changes() {
            let at = items.binary_search(&change.item).ok()?;
            items.remove(at);
        }
        for change in behaviour.changes() {
            let target = change.target();
            let insert_at = items.partition_point(|x| *x < target);
            items.insert(insert_at, target);
        }
        Some(Self { items })
    }
}

impl From<Vec<Item>> for AbstractState {
    fn from(items: Vec<Item>) -> Self {
        Self::new(items)
    }
}

impl From<AbstractState> for Vec<Item> {
    fn from(state: AbstractState) -> Self {
        state.items
    }
}

impl FromIterator<Item> for AbstractState {
    fn from_iter<T: IntoIterator<Item = Item>>(iter: T) -> Self {
        Self::new(iter)
    }
}

impl fmt::Display for AbstractState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("{")?;
        for (i, item) in self.items.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{item}")?;
        }
        f.write_str("}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attribute, Identity};

    fn item(id: u32, attr: u8) -> Item {
        Item::new(Identity(id), Attribute(attr))
    }

    #[test]
    fn order_of_items_does_not_matter() {
        let a = AbstractState::new([item(3, 0), item(1, 2), item(2, 1)]);
        let b = AbstractState::new([item(2, 1), item(3, 0), item(1, 2)]);
        assert_eq!(a, b);
    }

    #[test]
    fn duplicates_are_kept_and_counted() {
        let two = AbstractState::new([item(7, 0), item(7, 0)]);
        let one = AbstractState::new([item(7, 0)]);
        assert_ne!(two, one);
        assert_eq!(two.count(item(7, 0)), 2);
        assert_eq!(two.distinct().count(), 1);
    }

    #[test]
    fn delta_replaces_exactly_one_copy() {
        let x = AbstractState::new([item(7, 0), item(7, 0), item(1, 0)]);
        let b = Behaviour::new(item(7, 0), Attribute(2));
        let next = x.apply(&b).unwrap();
        assert_eq!(
            next,
            AbstractState::new([item(7, 0), item(7, 2), item(1, 0)])
        );
    }

    #[test]
    fn delta_of_an_absent_item_is_none() {
        let x = AbstractState::new([item(1, 0)]);
        assert!(x.apply(&Behaviour::new(item(2, 0), Attribute(1))).is_none());
    }

    #[test]
    fn serde_round_trip_keeps_the_canonical_form() {
        let x = AbstractState::new([item(3, 1), item(1, 0)]);
        let json = serde_json::to_string(&x).unwrap();
        let back: AbstractState = serde_json::from_str(&json).unwrap();
        assert_eq!(back, x);
        let shuffled: AbstractState =
            serde_json::from_str(r#"[{"identity":3,"attribute":1},{"identity":1,"attribute":0}]"#)
                .unwrap();
        assert_eq!(shuffled, x);
    }
}
