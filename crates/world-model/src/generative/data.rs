//! The generative head's training data: for each (X, b) pair seen with its next states, each
//! item slot's empirical distribution over its next class (an attribute, or gone).

use mead_abstraction::{AbstractState, Behaviour, TransitionStats};

use crate::Vocabulary;

/// The slots of X that b's changes address: the first copy of the first change's item, and
/// for a two-item behaviour the second change's (the next copy when both name one item).
pub(crate) fn target_slots(state: &AbstractState, behaviour: &Behaviour) -> [Option<usize>; 2] {
    let items = state.items();
    let first = items.iter().position(|&x| x == behaviour.item);
    let second = behaviour.also.and_then(|c| {
        let skip = if c.item == behaviour.item {
            first.map_or(items.len(), |at| at + 1)
        } else {
            0
        };
        items
            .iter()
            .skip(skip)
            .position(|&x| x == c.item)
            .map(|at| at + skip)
    });
    [first, second]
}

/// The class each slot of X takes in X′: its attribute there, or `gone` (the last class) when
/// its identity has no copy left. Slots are matched by identity: first the items that kept
/// their attribute (the slots b does not address before the ones it does, so that a copy of
/// the target that stayed is not read as the target staying), then the rest in order. Items
/// new in X′ have no slot and are not modelled.
pub(crate) fn slot_classes(
    state: &AbstractState,
    targets: [Option<usize>; 2],
    next: &AbstractState,
    gone: usize,
) -> Vec<usize> {
    let items = state.items();
    let mut left: Vec<Option<_>> = next.items().iter().copied().map(Some).collect();
    let mut class = vec![None; items.len()];
    let is_target = |slot: usize| targets.contains(&Some(slot));
    let order = (0..items.len())
        .filter(|&s| !is_target(s))
        .chain((0..items.len()).filter(|&s| is_target(s)));
    for slot in order {
        if let Some(at) = left.iter().position(|&x| x == Some(items[slot])) {
            left[at] = None;
            class[slot] = Some(usize::from(items[slot].attribute.0));
        }
    }
    for (slot, item) in items.iter().enumerate() {
        if class[slot].is_some() {
            continue;
        }
        let same = left
            .iter()
            .position(|x| x.is_some_and(|x| x.identity == item.identity));
        class[slot] = Some(match same {
            Some(at) => usize::from(left[at].take().expect("a match").attribute.0),
            None => gone,
        });
    }
    class.into_iter().map(|c| c.expect("every slot")).collect()
}

/// The pairs with next states, flattened: `slots` item slots per pair (padded), `classes`
/// classes per slot.
#[derive(Clone, Debug)]
pub(crate) struct NextStateSet {
    /// Item slots per pair (the longest state).
    pub slots: usize,
    /// Classes per slot: the attributes, then gone.
    pub classes: usize,
    /// Per pair: the vocabulary row of the first change's target x′.
    pub behaviour_rows: Vec<u32>,
    /// Per pair: the second change's target row, for a two-item behaviour.
    pub second_rows: Vec<Option<u32>>,
    /// Per slot: the item's row (0 on padding).
    pub item_rows: Vec<u32>,
    /// Per slot: true on padding.
    pub pad: Vec<bool>,
    /// Per slot: the row of the change's target x′ when b addresses the slot, else 0.
    pub change_rows: Vec<u32>,
    /// Per slot: 1 when b addresses it.
    pub addressed: Vec<f32>,
    /// Per slot and class: the share of X′ in which the slot took the class (0 on padding).
    pub distribution: Vec<f32>,
    /// Per pair: the slots b addresses with the class each change asks for (its ξ′).
    pub asked: Vec<Vec<(usize, usize)>>,
    /// Per pair: whether b succeeded more often than not, ρ(X, b) > 0.5.
    pub succeeded: Vec<bool>,
}

impl NextStateSet {
    /// The pairs of `stats` recorded with next states, every identity in `vocabulary`; ρ
    /// smoothed with `rho_epsilon`.
    pub fn from_stats(stats: &TransitionStats, vocabulary: &Vocabulary, rho_epsilon: f64) -> Self {
        let classes = vocabulary.num_attributes() + 1;
        let entries: Vec<_> = stats
            .entries()
            .iter()
            .filter(|e| !e.outcomes.is_empty() && e.behaviour.applies_to(&e.state))
            .collect();
        let slots = entries
            .iter()
            .map(|e| e.state.len())
            .max()
            .unwrap_or(0)
            .max(1);
        let row = |item| vocabulary.row(item).expect("the vocabulary holds the data") as u32;
        let mut set = Self {
            slots,
            classes,
            behaviour_rows: Vec::with_capacity(entries.len()),
            second_rows: Vec::with_capacity(entries.len()),
            item_rows: vec![0; entries.len() * slots],
            pad: vec![true; entries.len() * slots],
            change_rows: vec![0; entries.len() * slots],
            addressed: vec![0.0; entries.len() * slots],
            distribution: vec![0.0; entries.len() * slots * classes],
            asked: Vec::with_capacity(entries.len()),
            succeeded: Vec::with_capacity(entries.len()),
        };
        for (pair, entry) in entries.iter().enumerate() {
            let (state, behaviour) = (&entry.state, &entry.behaviour);
            set.behaviour_rows.push(row(behaviour.target()));
            set.second_rows.push(behaviour.second_target().map(row));
            let targets = target_slots(state, behaviour);
            let base = pair * slots;
            for (slot, &item) in state.items().iter().enumerate() {
                set.item_rows[base + slot] = row(item);
                set.pad[base + slot] = false;
            }
            let mut asked = Vec::with_capacity(2);
            for (target, change) in targets.iter().zip(behaviour.changes()) {
                if let Some(slot) = *target {
                    set.change_rows[base + slot] = row(change.target());
                    set.addressed[base + slot] = 1.0;
                    asked.push((slot, usize::from(change.to.0)));
                }
            }
            set.asked.push(asked);
            set.succeeded.push(entry.counts.rho(rho_epsilon) > 0.5);
            let total: u64 = entry.outcomes.iter().map(|(_, n)| n).sum();
            for (next, n) in &entry.outcomes {
                let share = *n as f32 / total as f32;
                for (slot, class) in slot_classes(state, targets, next, classes - 1)
                    .into_iter()
                    .enumerate()
                {
                    set.distribution[(base + slot) * classes + class] += share;
                }
            }
        }
        set
    }

    /// The number of pairs.
    pub fn len(&self) -> usize {
        self.behaviour_rows.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Attribute, Identity, Item};

    fn item(id: u32, attr: u8) -> Item {
        Item::new(Identity(id), Attribute(attr))
    }

    #[test]
    fn slots_take_their_attribute_in_the_next_state_or_gone() {
        let x = AbstractState::new([item(1, 0), item(2, 0), item(3, 2)]);
        let b = Behaviour::new(item(2, 0), Attribute(1));
        let targets = target_slots(&x, &b);
        assert_eq!(targets, [Some(1), None]);
        let next = AbstractState::new([item(1, 0), item(2, 1), item(4, 0)]);
        assert_eq!(slot_classes(&x, targets, &next, 6), vec![0, 1, 6]);
    }

    #[test]
    fn a_copy_that_stayed_is_not_read_as_the_target_staying() {
        // Two copies of (5, 0); b moves one of them, the first slot.
        let x = AbstractState::new([item(5, 0), item(5, 0)]);
        let b = Behaviour::new(item(5, 0), Attribute(2));
        let targets = target_slots(&x, &b);
        assert_eq!(targets, [Some(0), None]);
        let next = AbstractState::new([item(5, 0), item(5, 2)]);
        assert_eq!(slot_classes(&x, targets, &next, 6), vec![2, 0]);
    }
}
