//! Algorithm 1's stopping and reset tests: the running accuracy and the local-minimum check.

use crate::AttentionConfig;

/// The running (exponentially smoothed) batch accuracy of the current weights, and the smoothed
/// change of that running accuracy, which is near zero at a local minimum (paper App.
/// "Model Fitting").
///
/// The first weights' running accuracy starts at their first batch's accuracy; after a
/// [`restart`](Self::restart) it starts from no evidence, as the bias-corrected average
/// m / (1 − sⁿ) of m ← s·m + (1 − s)·(batch accuracy) from m = 0 over the n batches since,
/// so that no batch of the new weights weighs more than the steady state gives it, and the
/// stop test [`reached`](Self::reached) waits for a horizon of ⌈1/(1 − s)⌉ batches of them
/// (see [`AttentionConfig::accuracy_smoothing`]). The first weights' fit is held back by
/// `min_steps` alone, as in the paper's Algorithm 1.
#[derive(Clone, Debug)]
pub(crate) struct RunningAccuracy {
    smoothing: f64,
    plateau_smoothing: f64,
    patience: usize,
    tolerance: f64,
    /// ⌈1/(1 − smoothing)⌉: batches of the current weights before the stop test may fire.
    horizon: usize,
    value: Option<f64>,
    /// After a restart: the raw EMA m of the batch accuracies and the same EMA w of ones
    /// (w = 1 − sⁿ), whose ratio is `value`; `None` before any restart.
    from_no_evidence: Option<(f64, f64)>,
    /// Raw (not bias-corrected) EMA of the per-step change of `value`.
    change: f64,
    /// Steps observed since the last restart.
    steps: usize,
}

impl RunningAccuracy {
    /// A fresh tracker with the config's smoothing and plateau parameters.
    pub fn new(config: &AttentionConfig) -> Self {
        Self {
            smoothing: config.accuracy_smoothing,
            plateau_smoothing: config.plateau_smoothing,
            patience: config.plateau_patience,
            tolerance: config.plateau_tolerance,
            horizon: horizon(config.accuracy_smoothing),
            value: None,
            from_no_evidence: None,
            change: 0.0,
            steps: 0,
        }
    }

    /// Forgets everything (after a weight reset): the running accuracy starts again from no
    /// evidence.
    pub fn restart(&mut self) {
        self.value = None;
        self.from_no_evidence = Some((0.0, 0.0));
        self.change = 0.0;
        self.steps = 0;
    }

    /// Records one batch's accuracy.
    pub fn observe(&mut self, batch_accuracy: f64) {
        self.steps += 1;
        let s = self.smoothing;
        let new = match (self.from_no_evidence, self.value) {
            (Some((m, w)), _) => {
                let (m, w) = (s * m + (1.0 - s) * batch_accuracy, s * w + (1.0 - s));
                self.from_no_evidence = Some((m, w));
                m / w
            }
            (None, None) => batch_accuracy,
            (None, Some(old)) => s * old + (1.0 - s) * batch_accuracy,
        };
        if let Some(old) = self.value {
            self.change =
                self.plateau_smoothing * self.change + (1.0 - self.plateau_smoothing) * (new - old);
        }
        self.value = Some(new);
    }

    /// The running accuracy (0 before any step).
    pub fn value(&self) -> f64 {
        self.value.unwrap_or(0.0)
    }

    /// The bias-corrected smoothed change of the running accuracy per step.
    pub fn change(&self) -> f64 {
        let changes = self.steps.saturating_sub(1);
        if changes == 0 {
            return 0.0;
        }
        let exponent = i32::try_from(changes).unwrap_or(i32::MAX);
        let correction = 1.0 - self.plateau_smoothing.powi(exponent);
        if correction > 0.0 {
            self.change / correction
        } else {
            self.change
        }
    }

    /// The fit's stop test on the running accuracy: it has reached `target` and, after a
    /// restart, has seen at least a horizon of ⌈1/(1 − s)⌉ batches of the new weights.
    pub fn reached(&self, target: f64) -> bool {
        let settled = self.from_no_evidence.is_none() || self.steps >= self.horizon;
        settled && self.value() >= target
    }

    /// A local minimum: past the patience, below `target`, and the accuracy has stopped moving.
    pub fn at_local_minimum(&self, target: f64) -> bool {
        self.steps >= self.patience.max(2)
            && self.value() < target
            && self.change().abs() < self.tolerance
    }
}

/// ⌈1/(1 − s)⌉, the number of batches an exponential average with smoothing `s` spans (an
/// integer up to rounding, as 1/(1 − 0.9) = 10.000000000000002, is that integer).
fn horizon(s: f64) -> usize {
    // `validate` keeps s in [0, 1); the cast saturates for s within rounding of 1.
    let span = 1.0 / (1.0 - s);
    let nearest = span.round();
    if (span - nearest).abs() <= 1e-9 * nearest {
        nearest as usize
    } else {
        span.ceil() as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracker() -> RunningAccuracy {
        RunningAccuracy::new(&AttentionConfig {
            plateau_patience: 50,
            ..AttentionConfig::default()
        })
    }

    #[test]
    fn the_running_accuracy_starts_at_the_first_batch_and_smooths() {
        let mut a = tracker();
        a.observe(0.5);
        assert_eq!(a.value(), 0.5);
        a.observe(1.0);
        assert!((a.value() - 0.505).abs() < 1e-12);
        a.restart();
        assert_eq!(a.value(), 0.0);
    }

    #[test]
    fn the_horizon_is_the_smoothings_span() {
        assert_eq!(horizon(0.99), 100);
        assert_eq!(horizon(0.9), 10);
        assert_eq!(horizon(0.0), 1);
        assert_eq!(horizon(0.999), 1000);
        assert_eq!(horizon(0.75), 4);
        assert_eq!(horizon(0.7), 4);
    }

    #[test]
    fn after_a_restart_one_lucky_batch_does_not_reach_the_target() {
        let mut a = tracker();
        for _ in 0..500 {
            a.observe(0.5);
        }
        a.restart();
        a.observe(1.0);
        assert!(
            !a.reached(0.95),
            "one batch of the new weights: {}",
            a.value()
        );
        for _ in 1..1000 {
            a.observe(0.9);
            assert!(!a.reached(0.95), "{}", a.value());
        }
        // Every batch since the restart counts as in the steady state: the lucky one is
        // forgotten at the average's own rate.
        assert!((a.value() - 0.9).abs() < 1e-4, "{}", a.value());
    }

    #[test]
    fn the_stop_test_waits_for_a_horizon_of_batches_of_weights_after_a_reset() {
        let mut a = tracker();
        for step in 1..=150 {
            a.observe(1.0);
            assert!(
                a.reached(0.95),
                "first weights, step {step}: min_steps alone holds them"
            );
        }
        a.restart();
        for step in 1..=150 {
            a.observe(1.0);
            assert_eq!(a.reached(0.95), step >= 100, "after a restart, step {step}");
        }
        assert!((a.value() - 1.0).abs() < 1e-12, "{}", a.value());
    }

    #[test]
    fn a_flat_accuracy_below_target_is_a_local_minimum_after_the_patience() {
        let mut a = tracker();
        for step in 0..60 {
            a.observe(0.8);
            assert_eq!(a.at_local_minimum(0.95), step + 1 >= 50, "step {step}");
        }
        assert!(!a.at_local_minimum(0.8), "at target is not a minimum");
    }

    #[test]
    fn a_rising_accuracy_is_not_a_local_minimum() {
        let mut a = tracker();
        for step in 0..2000 {
            a.observe(0.5 + 0.4 * step as f64 / 2000.0);
        }
        assert!(a.change() > 1e-4, "{}", a.change());
        assert!(!a.at_local_minimum(0.95));
    }
}
