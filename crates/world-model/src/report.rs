//! What a fit reports.

use serde::{Deserialize, Serialize};

/// The outcome of one [`fit`](crate::AttentionModel::fit) (or
/// [`train_steps`](crate::AttentionModel::train_steps)) call.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Optimizer steps taken, over all resets.
    pub steps: usize,
    /// Weight resets at a local minimum (the reset that starts every fit is not counted).
    pub resets: usize,
    /// The running batch accuracy at the end: the fraction of pairs with
    /// (f > 0.5) == (ρ > 0.5), smoothed over steps.
    pub accuracy: f64,
    /// The last batch's mean binary cross-entropy against the soft targets ρ.
    pub loss: f64,
    /// Whether the running accuracy reached the target (else the step budget ran out).
    pub converged: bool,
    /// Unique (X, b) pairs in the data.
    pub pairs: usize,
    /// Vocabulary rows V (identities × attributes).
    pub vocabulary: usize,
    /// Wall-clock seconds of the call.
    pub seconds: f64,
}
