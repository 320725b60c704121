//! Candidate behaviours: which behaviours a planner may try from a state.

use mead_abstraction::{AbstractState, Behaviour, single_item_behaviours, two_item_behaviours};

/// The behaviours a planner may try from an abstract state: the agent's behaviour set π_b, seen
/// abstractly.
///
/// The order of the returned list matters: every planner in this crate breaks exact ties by it,
/// so an implementation should return its behaviours in a deterministic order.
pub trait Candidates {
    /// The candidate behaviours of `state`, in a deterministic order.
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour>;
}

impl<F> Candidates for F
where
    F: Fn(&AbstractState) -> Vec<Behaviour>,
{
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        self(state)
    }
}

/// Every single-item behaviour of a state, N × (m − 1) of them (paper App. "Multi-Item
/// Behaviours"), in the canonical order of [`single_item_behaviours`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingleItemBehaviours {
    /// m: the size of the attribute vocabulary.
    pub num_attributes: usize,
}

impl Candidates for SingleItemBehaviours {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        single_item_behaviours(state, self.num_attributes)
    }
}

/// Every two-item behaviour of a state, (N choose 2) × m² − (N choose 2) of them (paper App.
/// "Multi-Item Behaviours", I = 2), in the canonical order of [`two_item_behaviours`]. Each
/// single-item change appears as a change of one item that keeps another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TwoItemBehaviours {
    /// m: the size of the attribute vocabulary.
    pub num_attributes: usize,
}

impl Candidates for TwoItemBehaviours {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        two_item_behaviours(state, self.num_attributes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Attribute, Identity, Item};

    #[test]
    fn closures_are_candidate_sets() {
        let wand = Item::new(Identity(1), Attribute(0));
        let pick_up = Behaviour::new(wand, Attribute(2));
        let only_pick_up = |_: &AbstractState| vec![pick_up];
        assert_eq!(
            only_pick_up.candidates(&AbstractState::new([wand])),
            [pick_up]
        );
    }

    #[test]
    fn single_item_behaviours_change_every_item_to_every_other_attribute() {
        let x = AbstractState::new([
            Item::new(Identity(1), Attribute(0)),
            Item::new(Identity(2), Attribute(1)),
        ]);
        let all = SingleItemBehaviours { num_attributes: 3 }.candidates(&x);
        assert_eq!(all.len(), 4);
        assert!(all.iter().all(|b| x.apply(b).is_some_and(|y| y != x)));
    }
}
