//! Transition statistics: success / total counts per (X, b), and the smoothed estimate ρ.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::{AbstractState, Behaviour};

/// The paper's smoothing constant ε for ρ (App. "Model Fitting": "usually 1e-3").
pub const DEFAULT_RHO_EPSILON: f64 = 1e-3;

/// Success and visit counts of one (X, b) pair.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Transitions from (X, b) whose X′ held the behaviour's target item.
    pub successes: u64,
    /// All transitions from (X, b): N(X, b).
    pub total: u64,
}

impl Counts {
    /// ρ = (successes + ε) / (total + 2ε) (paper App. "Model Fitting"); 0.5 when never visited.
    pub fn rho(&self, epsilon: f64) -> f64 {
        (self.successes as f64 + epsilon) / (self.total as f64 + 2.0 * epsilon)
    }
}

/// One recorded (X, b) pair with its counts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The state X.
    pub state: AbstractState,
    /// The behaviour b.
    pub behaviour: Behaviour,
    /// Its counts.
    pub counts: Counts,
    /// The next states X′ seen from (X, b), with how often each, in first-seen order (only
    /// the transitions recorded with [`TransitionStats::record_next`]): the data of a
    /// generative model.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outcomes: Vec<(AbstractState, u64)>,
}

/// Success / total counts per (X, b), the data that the world models are fitted to.
///
/// Entries are kept in first-seen order, and every iteration follows that order, so results
/// never depend on hash order.
///
/// It serializes as its list of entries (a checkpoint's dataset).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(into = "Vec<Entry>", try_from = "Vec<Entry>")]
pub struct TransitionStats {
    entries: Vec<Entry>,
    index: HashMap<(AbstractState, Behaviour), usize>,
    transitions: u64,
}

impl From<TransitionStats> for Vec<Entry> {
    fn from(stats: TransitionStats) -> Self {
        stats.entries
    }
}

impl TryFrom<Vec<Entry>> for TransitionStats {
    type Error = String;

    /// The statistics of these entries, in their order; refuses a pair listed twice.
    fn try_from(entries: Vec<Entry>) -> Result<Self, String> {
        let mut index = HashMap::with_capacity(entries.len());
        let mut transitions = 0;
        for (at, e) in entries.iter().enumerate() {
            if index.insert((e.state.clone(), e.behaviour), at).is_some() {
                return Err(format!(
                    "the pair ({}, {:?}) is listed twice",
                    e.state, e.behaviour
                ));
            }
            transitions += e.counts.total;
        }
        Ok(Self {
            entries,
            index,
            transitions,
        })
    }
}

impl TransitionStats {
    /// Empty statistics.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records one transition from `state` under `behaviour`, its next state unknown.
    pub fn record(&mut self, state: &AbstractState, behaviour: &Behaviour, success: bool) {
        self.record_with(state, behaviour, None, success);
    }

    /// Records one transition (X, b, X′) with its next state.
    pub fn record_next(
        &mut self,
        state: &AbstractState,
        behaviour: &Behaviour,
        next: &AbstractState,
        success: bool,
    ) {
        self.record_with(state, behaviour, Some(next), success);
    }

    fn record_with(
        &mut self,
        state: &AbstractState,
        behaviour: &Behaviour,
        next: Option<&AbstractState>,
        success: bool,
    ) {
        let key = (state.clone(), *behaviour);
        let at = match self.index.get(&key) {
            Some(&at) => at,
            None => {
                self.entries.push(Entry {
                    state: key.0.clone(),
                    behaviour: key.1,
                    counts: Counts::default(),
                    outcomes: Vec::new(),
                });
                self.index.insert(key, self.entries.len() - 1);
                self.entries.len() - 1
            }
        };
        let entry = &mut self.entries[at];
        entry.counts.total += 1;
        entry.counts.successes += u64::from(success);
        if let Some(next) = next {
            match entry.outcomes.iter_mut().find(|(x, _)| x == next) {
                Some((_, n)) => *n += 1,
                None => entry.outcomes.push((next.clone(), 1)),
            }
        }
        self.transitions += 1;
    }

    /// Takes back one recorded transition (e.g. of an episode that was lost midway). A pair
    /// left with no transition is removed; the others keep their first-seen order. Returns
    /// false, changing nothing, when no such transition was recorded.
    pub fn forget(&mut self, state: &AbstractState, behaviour: &Behaviour, success: bool) -> bool {
        self.forget_with(state, behaviour, None, success)
    }

    /// As [`forget`](Self::forget), for a transition recorded with
    /// [`record_next`](Self::record_next): its next state's count goes too.
    pub fn forget_next(
        &mut self,
        state: &AbstractState,
        behaviour: &Behaviour,
        next: &AbstractState,
        success: bool,
    ) -> bool {
        self.forget_with(state, behaviour, Some(next), success)
    }

    fn forget_with(
        &mut self,
        state: &AbstractState,
        behaviour: &Behaviour,
        next: Option<&AbstractState>,
        success: bool,
    ) -> bool {
        let key = (state.clone(), *behaviour);
        let Some(&at) = self.index.get(&key) else {
            return false;
        };
        let entry = &mut self.entries[at];
        let outcome = match next {
            Some(next) => match entry.outcomes.iter().position(|(x, _)| x == next) {
                Some(i) => Some(i),
                None => return false,
            },
            None => None,
        };
        let counts = &mut entry.counts;
        if counts.total == 0 || (success && counts.successes == 0) {
            return false;
        }
        counts.total -= 1;
        counts.successes -= u64::from(success);
        if let Some(i) = outcome {
            entry.outcomes[i].1 -= 1;
            if entry.outcomes[i].1 == 0 {
                entry.outcomes.remove(i);
            }
        }
        let emptied = entry.counts.total == 0;
        self.transitions -= 1;
        if emptied {
            self.entries.remove(at);
            self.index.remove(&key);
            for slot in self.index.values_mut() {
                if *slot > at {
                    *slot -= 1;
                }
            }
        }
        true
    }

    /// The counts of (state, behaviour); zero when never seen.
    pub fn counts(&self, state: &AbstractState, behaviour: &Behaviour) -> Counts {
        // The key is looked up by value; cloning the state is the price of a std HashMap key.
        self.index
            .get(&(state.clone(), *behaviour))
            .map(|&at| self.entries[at].counts)
            .unwrap_or_default()
    }

    /// N(X, b): how often `behaviour` was executed from `state`.
    pub fn visits(&self, state: &AbstractState, behaviour: &Behaviour) -> u64 {
        self.counts(state, behaviour).total
    }

    /// ρ(X, b) with smoothing `epsilon`.
    pub fn rho(&self, state: &AbstractState, behaviour: &Behaviour, epsilon: f64) -> f64 {
        self.counts(state, behaviour).rho(epsilon)
    }

    /// The recorded pairs, in first-seen order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The number of distinct (X, b) pairs.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// T: the number of recorded transitions.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attribute, Identity, Item};

    fn pair(id: u32) -> (AbstractState, Behaviour) {
        let item = Item::new(Identity(id), Attribute(0));
        (
            AbstractState::new([item]),
            Behaviour::new(item, Attribute(1)),
        )
    }

    #[test]
    fn rho_is_smoothed_towards_one_half() {
        let mut stats = TransitionStats::new();
        let (x, b) = pair(1);
        assert_eq!(stats.rho(&x, &b, DEFAULT_RHO_EPSILON), 0.5);
        stats.record(&x, &b, true);
        stats.record(&x, &b, true);
        stats.record(&x, &b, false);
        let rho = stats.rho(&x, &b, DEFAULT_RHO_EPSILON);
        assert!((rho - (2.001 / 3.002)).abs() < 1e-12);
        assert_eq!(stats.visits(&x, &b), 3);
        assert_eq!(stats.transitions(), 3);
    }

    #[test]
    fn forgetting_takes_a_transition_back() {
        let mut stats = TransitionStats::new();
        let (x, b) = pair(1);
        let (y, c) = pair(2);
        stats.record(&x, &b, true);
        stats.record(&y, &c, false);
        stats.record(&x, &b, false);
        assert!(stats.forget(&x, &b, false));
        assert_eq!(
            stats.counts(&x, &b),
            Counts {
                successes: 1,
                total: 1
            }
        );
        assert!(
            !stats.forget(&y, &c, true),
            "no success of (y, c) was recorded"
        );
        assert!(stats.forget(&x, &b, true));
        assert_eq!(stats.len(), 1);
        assert_eq!(stats.entries()[0].behaviour, c);
        assert_eq!(stats.counts(&y, &c).total, 1);
        assert_eq!(stats.transitions(), 1);
        assert!(!stats.forget(&x, &b, true));
    }

    #[test]
    fn next_states_are_counted_and_taken_back_with_their_transition() {
        let mut stats = TransitionStats::new();
        let (x, b) = pair(1);
        let (y, _) = pair(2);
        let after = x.apply(&b).unwrap();
        stats.record_next(&x, &b, &after, true);
        stats.record_next(&x, &b, &x, false);
        stats.record_next(&x, &b, &after, true);
        stats.record(&x, &b, false);
        assert_eq!(
            stats.entries()[0].outcomes,
            vec![(after.clone(), 2), (x.clone(), 1)]
        );
        assert_eq!(stats.counts(&x, &b).total, 4);
        assert!(
            !stats.forget_next(&x, &b, &y, false),
            "y was never a next state"
        );
        assert!(stats.forget_next(&x, &b, &x, false));
        assert_eq!(stats.entries()[0].outcomes, vec![(after, 2)]);
        assert_eq!(stats.transitions(), 3);
    }

    #[test]
    fn statistics_round_trip_through_json() {
        let mut stats = TransitionStats::new();
        let (x, b) = pair(1);
        let (y, c) = pair(2);
        stats.record_next(&x, &b, &y, true);
        stats.record(&y, &c, false);
        stats.record(&x, &b, false);
        let json = serde_json::to_string(&stats).unwrap();
        let back: TransitionStats = serde_json::from_str(&json).unwrap();
        assert_eq!(back.entries(), stats.entries());
        assert_eq!(back.transitions(), 3);
        assert_eq!(back.counts(&x, &b), stats.counts(&x, &b));
        let twice = format!(
            "[{0},{0}]",
            serde_json::to_string(&stats.entries()[0]).unwrap()
        );
        let err = serde_json::from_str::<TransitionStats>(&twice).unwrap_err();
        assert!(err.to_string().contains("listed twice"), "{err}");
    }

    #[test]
    fn entries_keep_first_seen_order() {
        let mut stats = TransitionStats::new();
        for id in [5, 3, 9, 3, 5] {
            let (x, b) = pair(id);
            stats.record(&x, &b, false);
        }
        let ids: Vec<u32> = stats
            .entries()
            .iter()
            .map(|e| e.behaviour.item.identity.0)
            .collect();
        assert_eq!(ids, [5, 3, 9]);
        assert_eq!(stats.len(), 3);
    }
}
