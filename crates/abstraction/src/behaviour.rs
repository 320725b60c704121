//! Behaviours b = (item, new attribute), single- or two-item, and the success test of an
//! abstract transition.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::{AbstractState, Attribute, Item};

/// One item's change inside a behaviour: give `item` the attribute `to`.
///
/// `to == item.attribute` is a *keep*: the item must still be there afterwards. Keeps only
/// make sense as one half of a two-item behaviour (paper App. "Multi-Item Behaviours" counts
/// them in its m^I attribute choices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Change {
    /// The item to change, as it is now.
    pub item: Item,
    /// The attribute it should have afterwards.
    pub to: Attribute,
}

impl Change {
    /// The change "give `item` the attribute `to`".
    pub const fn new(item: Item, to: Attribute) -> Self {
        Self { item, to }
    }

    /// The item x′ = (α, ξ′) the change creates.
    pub const fn target(&self) -> Item {
        self.item.with_attribute(self.to)
    }

    /// Whether the change keeps the item's attribute.
    pub fn is_keep(&self) -> bool {
        self.to == self.item.attribute
    }
}

/// A behaviour (paper §2.1): b = (α⁽ⁱ⁾, ξ′) tries to give one item a new attribute; a
/// two-item behaviour b = {(α⁽ⁱ⁾, ξ′), (α⁽ʲ⁾, ξ″)} (paper App. "Multi-Item Behaviours")
/// names a second change in [`also`](Self::also) and succeeds only when both happen.
///
/// The paper indexes the item by its slot i in the ordered set; in a multiset the slot is
/// named by the item itself (identity *and* current attribute), which is what
/// Δ(X, b) needs to know which copy changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Behaviour {
    /// The (first) item to change, as it is now.
    pub item: Item,
    /// The attribute ξ′ it should have afterwards.
    pub to: Attribute,
    /// The second item's change of a two-item behaviour; `None` for a single-item one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub also: Option<Change>,
}

impl Behaviour {
    /// The single-item behaviour "give `item` the attribute `to`".
    pub const fn new(item: Item, to: Attribute) -> Self {
        Self {
            item,
            to,
            also: None,
        }
    }

    /// The two-item behaviour made of changes `a` and `b`, in canonical order (so {a, b} and
    /// {b, a} are the same behaviour).
    pub fn pair(a: Change, b: Change) -> Self {
        let (first, second) = if b < a { (b, a) } else { (a, b) };
        Self {
            item: first.item,
            to: first.to,
            also: Some(second),
        }
    }

    /// The first change.
    pub const fn first(&self) -> Change {
        Change::new(self.item, self.to)
    }

    /// The changes: one, or two for a two-item behaviour.
    pub fn changes(&self) -> impl Iterator<Item = Change> + '_ {
        std::iter::once(self.first()).chain(self.also)
    }

    /// Whether the behaviour changes two items.
    pub const fn is_two_item(&self) -> bool {
        self.also.is_some()
    }

    /// The item x′ = (α⁽ⁱ⁾, ξ′) the (first) change creates.
    pub const fn target(&self) -> Item {
        self.item.with_attribute(self.to)
    }

    /// The second change's target, for a two-item behaviour.
    pub fn second_target(&self) -> Option<Item> {
        self.also.map(|c| c.target())
    }

    /// Whether `state` holds the items the behaviour changes (two copies when both changes
    /// name the same item).
    pub fn applies_to(&self, state: &AbstractState) -> bool {
        match self.also {
            None => state.contains(self.item),
            Some(c) if c.item == self.item => state.count(self.item) >= 2,
            Some(c) => state.contains(self.item) && state.contains(c.item),
        }
    }

    /// The success test of an abstract transition (X, b, X′) (paper Eq. 1): X′ holds the
    /// target item x′ (for a two-item behaviour: both targets).
    ///
    /// For multisets we ask that X′ holds as many copies of each target as Δ(X, b) does, so
    /// that a second copy that already had ξ′ does not count as success. For a single change
    /// this is "more copies of x′ than X held"; with unique identities (every paper task but
    /// the Sandbox) it is exactly the paper's x′ ∈ X′. A keep asks that the item is still
    /// there.
    pub fn succeeded(&self, before: &AbstractState, after: &AbstractState) -> bool {
        let Some(also) = self.also else {
            let target = self.target();
            return after.count(target) > before.count(target);
        };
        let Some(expected) = before.apply(self) else {
            return false;
        };
        [self.target(), also.target()]
            .into_iter()
            .all(|t| after.count(t) >= expected.count(t))
    }
}

impl Behaviour {
    /// The exact success test: X′ = Δ(X, b), i.e. the items the behaviour names took their
    /// new attributes *and no other item changed*.
    ///
    /// With this test Δ(X, b) is a full prediction of a successful transition, which is what
    /// lets multi-item behaviours plan through transitions that change several items
    /// (crafting uses its ingredient up): under [`succeeded`](Self::succeeded), a behaviour
    /// that names the product alone also succeeds, and its Δ keeps the ingredient.
    pub fn happened_exactly(&self, before: &AbstractState, after: &AbstractState) -> bool {
        before.apply(self).as_ref() == Some(after)
    }
}

impl fmt::Display for Behaviour {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} -> {}", self.item, self.to)?;
        if let Some(c) = self.also {
            write!(f, " & {} -> {}", c.item, c.to)?;
        }
        Ok(())
    }
}

/// The attributes of `num_attributes` other than the item's own: every change of an item.
pub fn other_attributes(num_attributes: usize) -> impl Fn(Item) -> Vec<Attribute> + Copy {
    move |item| {
        (0..num_attributes)
            .map(|a| Attribute(u8::try_from(a).expect("at most 256 attributes")))
            .filter(|&to| to != item.attribute)
            .collect()
    }
}

/// Every single-item behaviour of `state`: each distinct item paired with each of the
/// `num_attributes` attributes other than its own (N × (m − 1) behaviours), in canonical order.
pub fn single_item_behaviours(state: &AbstractState, num_attributes: usize) -> Vec<Behaviour> {
    single_item_behaviours_with(state, other_attributes(num_attributes))
}

/// The single-item behaviours of `state` whose new attributes `moves(item)` lists for each
/// distinct item (a task whose attributes are counts offers only ±1, say), in canonical order.
pub fn single_item_behaviours_with(
    state: &AbstractState,
    mut moves: impl FnMut(Item) -> Vec<Attribute>,
) -> Vec<Behaviour> {
    let mut out = Vec::with_capacity(state.len() * 2);
    for item in state.distinct() {
        for to in moves(item) {
            if to != item.attribute {
                out.push(Behaviour::new(item, to));
            }
        }
    }
    out
}

/// Every two-item behaviour of `state` (paper App. "Multi-Item Behaviours", I = 2): each
/// pair of item slots with each of the m² attribute choices, less the pair that keeps both
/// ((N choose 2) × m² − (N choose 2) behaviours, fewer when X holds duplicates).
///
/// A single-item change is the two-item behaviour that changes one item and keeps another,
/// so this set is complete on its own: its success test sees what happened to both items.
pub fn two_item_behaviours(state: &AbstractState, num_attributes: usize) -> Vec<Behaviour> {
    two_item_behaviours_with(state, other_attributes(num_attributes))
}

/// The two-item behaviours of `state` where each item of a pair either keeps its attribute
/// or takes one of `moves(item)`, and at least one changes, in canonical order. Two copies
/// of one item form a pair too.
pub fn two_item_behaviours_with(
    state: &AbstractState,
    moves: impl FnMut(Item) -> Vec<Attribute>,
) -> Vec<Behaviour> {
    let mut out = Vec::new();
    push_pairs(state, moves, true, &mut out);
    out
}

/// Every single change of `state` (as [`single_item_behaviours_with`]) and every pair of
/// changes of two items (no keeps), in canonical order: the behaviour set whose success
/// test is [`Behaviour::happened_exactly`], where a change with a keep would just repeat
/// the single change.
pub fn up_to_two_changes_with(
    state: &AbstractState,
    mut moves: impl FnMut(Item) -> Vec<Attribute>,
) -> Vec<Behaviour> {
    let mut out = single_item_behaviours_with(state, &mut moves);
    push_pairs(state, moves, false, &mut out);
    out
}

/// Appends the pairs of changes of two item slots of `state`, each item keeping its
/// attribute (when `keeps`) or taking one of `moves(item)`, at least one changing.
fn push_pairs(
    state: &AbstractState,
    mut moves: impl FnMut(Item) -> Vec<Attribute>,
    keeps: bool,
    out: &mut Vec<Behaviour>,
) {
    let items = state.items();
    let options: Vec<Vec<Attribute>> = items
        .iter()
        .map(|&item| {
            let mut to = if keeps {
                vec![item.attribute]
            } else {
                Vec::new()
            };
            to.extend(moves(item).into_iter().filter(|&a| a != item.attribute));
            to
        })
        .collect();
    for i in 0..items.len() {
        // A slot holding the same item as the slot before it adds no new pairs of its own,
        // except the pair of those two copies.
        if i > 0 && items[i - 1] == items[i] {
            continue;
        }
        for j in i + 1..items.len() {
            if j > i + 1 && items[j - 1] == items[j] {
                continue;
            }
            for &a in &options[i] {
                for &b in &options[j] {
                    let (x, y) = (Change::new(items[i], a), Change::new(items[j], b));
                    // Two copies of one item: {a, b} and {b, a} are the same behaviour.
                    if (x.is_keep() && y.is_keep()) || (items[i] == items[j] && a > b) {
                        continue;
                    }
                    out.push(Behaviour::pair(x, y));
                }
            }
        }
    }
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
        assert!(
            bs.iter()
                .all(|b| b.to != b.item.attribute && !b.is_two_item())
        );
    }

    #[test]
    fn a_two_item_behaviour_succeeds_only_when_both_changes_happen() {
        // Crafting a plank from the last wood: plank 0 → 1 and wood 1 → 0.
        let (wood, plank) = (item(1, 1), item(2, 0));
        let x = AbstractState::new([wood, plank]);
        let craft = Behaviour::pair(
            Change::new(plank, Attribute(1)),
            Change::new(wood, Attribute(0)),
        );
        let crafted = AbstractState::new([item(1, 0), item(2, 1)]);
        assert_eq!(x.apply(&craft), Some(crafted.clone()));
        assert!(craft.succeeded(&x, &crafted));
        // "Plank 0 → 1 while the wood stays" fails when the wood was used up ...
        let keep = Behaviour::pair(
            Change::new(plank, Attribute(1)),
            Change::new(wood, wood.attribute),
        );
        assert!(!keep.succeeded(&x, &crafted));
        // ... and holds when it was not.
        let kept = AbstractState::new([item(1, 1), item(2, 1)]);
        assert!(keep.succeeded(&x, &kept));
        assert!(!craft.succeeded(&x, &kept));
        assert!(!craft.succeeded(&x, &x));
    }

    #[test]
    fn the_exact_test_asks_that_nothing_else_changed() {
        let (wood, plank) = (item(1, 1), item(2, 0));
        let x = AbstractState::new([wood, plank]);
        let crafted = AbstractState::new([item(1, 0), item(2, 1)]);
        let plank_alone = Behaviour::new(plank, Attribute(1));
        assert!(plank_alone.succeeded(&x, &crafted));
        assert!(
            !plank_alone.happened_exactly(&x, &crafted),
            "the wood changed too"
        );
        let both = Behaviour::pair(
            Change::new(plank, Attribute(1)),
            Change::new(wood, Attribute(0)),
        );
        assert!(both.happened_exactly(&x, &crafted));
        assert!(!both.happened_exactly(&x, &x));
    }

    #[test]
    fn pairs_are_canonical_and_display_both_changes() {
        let a = Change::new(item(1, 0), Attribute(1));
        let b = Change::new(item(2, 0), Attribute(2));
        assert_eq!(Behaviour::pair(a, b), Behaviour::pair(b, a));
        assert_eq!(Behaviour::pair(a, b).changes().count(), 2);
        assert_eq!(
            Behaviour::pair(b, a).to_string(),
            "(#1, attr0) -> attr1 & (#2, attr0) -> attr2"
        );
    }

    #[test]
    fn two_item_behaviours_follow_the_papers_count() {
        // N = 3 distinct items, m = 3: (3 choose 2) × 3² − 3 keep-keep pairs = 24.
        let x = AbstractState::new([item(1, 0), item(2, 0), item(3, 0)]);
        let bs = two_item_behaviours(&x, 3);
        assert_eq!(bs.len(), 24);
        let mut unique = bs.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), 24);
        assert!(bs.iter().all(|b| b.applies_to(&x) && x.apply(b).is_some()));
    }

    #[test]
    fn two_copies_of_an_item_make_one_pair_per_unordered_choice() {
        let x = AbstractState::new([item(5, 0), item(5, 0)]);
        let bs = two_item_behaviours(&x, 2);
        // Choices for the two copies: {keep, 1} each, unordered, not both keep: {0,1}, {1,1}.
        assert_eq!(bs.len(), 2);
        let both = bs
            .iter()
            .find(|b| b.changes().all(|c| !c.is_keep()))
            .unwrap();
        assert_eq!(
            x.apply(both),
            Some(AbstractState::new([item(5, 1), item(5, 1)]))
        );
        assert!(!both.applies_to(&AbstractState::new([item(5, 0)])));
    }
}
