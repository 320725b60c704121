//! The non-parametric count model of Zhang et al. (2018): plan with ρ(X, b) itself.

use std::collections::HashMap;

use mead_abstraction::{AbstractState, Behaviour, SuccessModel, TransitionStats};

/// The count-based success model the paper compares against (App. "Parametric vs.
/// Non-Parametric"): f(X, b) = ρ(X, b), the smoothed empirical success rate.
///
/// It is a snapshot: later records in the [`TransitionStats`] do not show until the next
/// [`from_stats`](Self::from_stats). A pair never seen gets ρ = ε / 2ε = 0.5, exactly as the
/// smoothing gives, unless [`with_unseen`](Self::with_unseen) says otherwise (0: an unseen
/// transition is no edge at all, as in the tabular attribute planner of Zhang et al.); it does
/// not generalise to any state or object it has not visited.
#[derive(Clone, Debug, Default)]
pub struct NonParametric {
    epsilon: f64,
    /// f of a pair the snapshot has never seen.
    unseen: f64,
    /// ρ per behaviour, grouped by state so one lookup per call finds a state's table.
    rho: HashMap<AbstractState, HashMap<Behaviour, f64>>,
    pairs: usize,
}

impl NonParametric {
    /// A snapshot of `stats` with smoothing `epsilon` (the paper uses
    /// [`DEFAULT_RHO_EPSILON`](mead_abstraction::DEFAULT_RHO_EPSILON)).
    pub fn from_stats(stats: &TransitionStats, epsilon: f64) -> Self {
        let mut rho: HashMap<AbstractState, HashMap<Behaviour, f64>> = HashMap::new();
        for entry in stats.entries() {
            rho.entry(entry.state.clone())
                .or_default()
                .insert(entry.behaviour, entry.counts.rho(epsilon));
        }
        Self {
            epsilon,
            unseen: 0.5,
            rho,
            pairs: stats.len(),
        }
    }

    /// The same snapshot, answering `unseen` for pairs it has never seen.
    pub fn with_unseen(mut self, unseen: f64) -> Self {
        self.unseen = unseen;
        self
    }

    /// ρ(X, b); the unseen value (0.5 unless set) for a pair the snapshot has never seen.
    pub fn rho(&self, state: &AbstractState, behaviour: &Behaviour) -> f64 {
        self.rho
            .get(state)
            .and_then(|table| table.get(behaviour))
            .copied()
            .unwrap_or(self.unseen)
    }

    /// The smoothing constant ε.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// The number of distinct (X, b) pairs in the snapshot.
    pub fn len(&self) -> usize {
        self.pairs
    }

    /// Whether the snapshot holds no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs == 0
    }
}

impl SuccessModel for NonParametric {
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        match self.rho.get(state) {
            Some(table) => out.extend(
                behaviours
                    .iter()
                    .map(|b| table.get(b).copied().unwrap_or(self.unseen)),
            ),
            None => out.resize(behaviours.len(), self.unseen),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Attribute, DEFAULT_RHO_EPSILON, Identity, Item};

    fn item(id: u32, attr: u8) -> Item {
        Item::new(Identity(id), Attribute(attr))
    }

    #[test]
    fn success_probabilities_are_the_smoothed_counts() {
        let x = AbstractState::new([item(1, 0), item(2, 0)]);
        let pick = Behaviour::new(item(2, 0), Attribute(1));
        let zap = Behaviour::new(item(2, 0), Attribute(2));
        let mut stats = TransitionStats::new();
        for success in [true, true, false] {
            stats.record(&x, &pick, success);
        }
        stats.record(&x, &zap, false);
        let model = NonParametric::from_stats(&stats, DEFAULT_RHO_EPSILON);
        let mut out = Vec::new();
        model.success_probs(&x, &[pick, zap], &mut out);
        assert_eq!(out[0], stats.rho(&x, &pick, DEFAULT_RHO_EPSILON));
        assert_eq!(out[1], stats.rho(&x, &zap, DEFAULT_RHO_EPSILON));
        assert!((out[0] - 2.001 / 3.002).abs() < 1e-12);
        assert!(out[1] < 1e-3);
        assert_eq!(model.len(), 2);
    }

    #[test]
    fn a_pair_never_seen_gets_one_half_or_the_unseen_value() {
        let x = AbstractState::new([item(1, 0)]);
        let b = Behaviour::new(item(1, 0), Attribute(1));
        let mut stats = TransitionStats::new();
        stats.record(&x, &b, true);
        let model = NonParametric::from_stats(&stats, DEFAULT_RHO_EPSILON);
        let elsewhere = AbstractState::new([item(1, 0), item(3, 0)]);
        assert_eq!(model.success_prob(&elsewhere, &b), 0.5);
        assert_eq!(
            model.success_prob(&x, &Behaviour::new(item(1, 0), Attribute(2))),
            0.5
        );
        assert!(NonParametric::from_stats(&TransitionStats::new(), 1e-3).is_empty());
        // The tabular planner's convention: an unseen pair is no edge; seen pairs keep ρ.
        let tabular = NonParametric::from_stats(&stats, DEFAULT_RHO_EPSILON).with_unseen(0.0);
        assert_eq!(tabular.success_prob(&elsewhere, &b), 0.0);
        assert!(tabular.success_prob(&x, &b) > 0.99);
    }

    #[test]
    fn the_snapshot_does_not_see_later_records() {
        let x = AbstractState::new([item(1, 0)]);
        let b = Behaviour::new(item(1, 0), Attribute(1));
        let mut stats = TransitionStats::new();
        stats.record(&x, &b, false);
        let model = NonParametric::from_stats(&stats, DEFAULT_RHO_EPSILON);
        stats.record(&x, &b, true);
        assert!(model.rho(&x, &b) < 0.01);
    }
}
