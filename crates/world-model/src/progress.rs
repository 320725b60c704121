//! Algorithm 1's stopping and reset tests: the running accuracy and the local-minimum check.

use crate::AttentionConfig;

/// The running (exponentially smoothed) batch accuracy of the current weights, and the smoothed
/// change of that running accuracy, which is near zero at a local minimum (paper App.
/// "Model Fitting").
#[derive(Clone, Debug)]
pub(crate) struct RunningAccuracy {
    smoothing: f64,
    plateau_smoothing: f64,
    patience: usize,
    tolerance: f64,
    value: Option<f64>,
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
            value: None,
            change: 0.0,
            steps: 0,
        }
    }

    /// Forgets everything (after a weight reset).
    pub fn restart(&mut self) {
        self.value = None;
        self.change = 0.0;
        self.steps = 0;
    }

    /// Records one batch's accuracy.
    pub fn observe(&mut self, batch_accuracy: f64) {
        self.steps += 1;
        match self.value {
            None => self.value = Some(batch_accuracy),
            Some(old) => {
                let new = self.smoothing * old + (1.0 - self.smoothing) * batch_accuracy;
                self.change = self.plateau_smoothing * self.change
                    + (1.0 - self.plateau_smoothing) * (new - old);
                self.value = Some(new);
            }
        }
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

    /// A local minimum: past the patience, below `target`, and the accuracy has stopped moving.
    pub fn at_local_minimum(&self, target: f64) -> bool {
        self.steps >= self.patience.max(2)
            && self.value() < target
            && self.change().abs() < self.tolerance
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
