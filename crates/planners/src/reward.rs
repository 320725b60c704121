//! The count-based intrinsic reward of exploration (paper Eq. 4) and the counts it reads.

use mead_abstraction::{AbstractState, Behaviour, TransitionStats};

/// r_intr(X, b) = √(T / (N(X, b) + εT)) (paper Eq. 4, from Zhang et al. 2018).
///
/// `visits` is N(X, b), `total` is T (all abstract steps so far), `epsilon` is ε (paper: 0.001).
/// Rarely tried pairs earn more, and T keeps the reward from vanishing, so the agent explores
/// indefinitely. Before the first step T = 0 and the formula is 0/0; T is read as max(T, 1), so
/// an unvisited pair earns [`max_intrinsic_reward`] = 1/√ε at every T. ε must be positive.
pub fn intrinsic_reward(visits: u64, total: u64, epsilon: f64) -> f64 {
    let t = total.max(1) as f64;
    (t / (visits as f64 + epsilon * t)).sqrt()
}

/// The largest intrinsic reward, 1/√ε: the reward of a pair never visited (N = 0).
pub fn max_intrinsic_reward(epsilon: f64) -> f64 {
    epsilon.sqrt().recip()
}

/// The real visit counts the intrinsic reward reads: N(X, b) and T.
pub trait VisitCounts {
    /// N(X, b): how often `behaviour` was executed from `state`.
    fn visits(&self, state: &AbstractState, behaviour: &Behaviour) -> u64;
    /// T: the number of abstract steps taken so far.
    fn total(&self) -> u64;
}

/// N(X, b) is [`TransitionStats::visits`], T is [`TransitionStats::transitions`].
impl VisitCounts for TransitionStats {
    fn visits(&self, state: &AbstractState, behaviour: &Behaviour) -> u64 {
        TransitionStats::visits(self, state, behaviour)
    }

    fn total(&self) -> u64 {
        self.transitions()
    }
}

impl<C: VisitCounts + ?Sized> VisitCounts for &C {
    fn visits(&self, state: &AbstractState, behaviour: &Behaviour) -> u64 {
        (**self).visits(state, behaviour)
    }

    fn total(&self) -> u64 {
        (**self).total()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{behaviour, state};

    #[test]
    fn intrinsic_reward_decreases_with_visits() {
        let rewards: Vec<f64> = (0..50).map(|n| intrinsic_reward(n, 1000, 1e-3)).collect();
        assert!(rewards.windows(2).all(|w| w[1] < w[0]), "{rewards:?}");
        assert!((rewards[0] - max_intrinsic_reward(1e-3)).abs() < 1e-9);
        // √(1000 / (10 + 1)).
        assert!((rewards[10] - (1000.0f64 / 11.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn intrinsic_reward_grows_with_time_for_a_fixed_count() {
        let early = intrinsic_reward(5, 100, 1e-3);
        let late = intrinsic_reward(5, 10_000, 1e-3);
        assert!(late > early);
        assert!(late < max_intrinsic_reward(1e-3));
    }

    #[test]
    fn before_the_first_step_an_unvisited_pair_earns_the_maximum() {
        let r = intrinsic_reward(0, 0, 1e-3);
        assert!(r.is_finite());
        assert_eq!(r, intrinsic_reward(0, 1, 1e-3));
        assert!((r - 1e3f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn transition_stats_are_visit_counts() {
        let mut stats = TransitionStats::new();
        let (x, b) = (state(&[0]), behaviour(0, 0, 1));
        stats.record(&x, &b, true);
        stats.record(&x, &b, false);
        stats.record(&state(&[1]), &behaviour(0, 1, 2), false);
        let counts: &dyn VisitCounts = &stats;
        assert_eq!(counts.visits(&x, &b), 2);
        assert_eq!(counts.visits(&x, &behaviour(0, 0, 2)), 0);
        assert_eq!((&counts).total(), 3);
    }
}
