//! Learners: what turns the transition statistics into the success model the planners query.

use std::path::Path;

use mead_abstraction::{AbstractState, Identity, SuccessModel, TransitionStats};
use mead_world_model::FitReport;

use crate::AgentError;

/// What one fit reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitSummary {
    /// Optimizer steps taken (0 for a count model).
    pub steps: u64,
    /// Weight resets after a local minimum.
    pub resets: u32,
    /// The model's accuracy on the data at the end of the fit: the fraction of (X, b) pairs
    /// where (f > 0.5) equals (ρ > 0.5).
    pub accuracy: f64,
}

impl FitSummary {
    /// The summary of a neural fit's `report`, with the fitted `model`'s accuracy on `stats`
    /// (ρ smoothed with `epsilon`).
    pub fn of(
        report: &FitReport,
        model: &dyn SuccessModel,
        stats: &TransitionStats,
        epsilon: f64,
    ) -> Self {
        tracing::debug!(
            steps = report.steps,
            resets = report.resets,
            seconds = report.seconds,
            "fit"
        );
        Self {
            steps: report.steps as u64,
            resets: report.resets as u32,
            accuracy: accuracy(model, stats, epsilon),
        }
    }
}

/// A success model learned from transition statistics.
pub trait Learner {
    /// Fits the model to `stats` (paper Algorithm 1's inner loop for a parametric model).
    /// `describe` names identities (for text-derived embeddings); `seed` seeds the fit.
    fn fit(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitSummary, AgentError>;

    /// Makes the model ready to score `state` (e.g. extends a compiled table with identities
    /// first seen after the last fit).
    fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        let _ = (state, describe);
    }

    /// The current success model.
    fn model(&self) -> &dyn SuccessModel;

    /// Saves the fitted model into the folder `dir` (a learner whose model is its data, like
    /// the count model, saves nothing).
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        let _ = dir;
        Ok(())
    }

    /// Replaces the model with the one saved in `dir` (which must have this learner's
    /// settings), fitted on `stats`.
    fn load(&mut self, dir: &Path, stats: &TransitionStats) -> Result<(), AgentError> {
        let _ = (dir, stats);
        Err(AgentError::NoCheckpoint("this learner's"))
    }

    /// Whether [`save`](Self::save) and [`load`](Self::load) give back the model exactly.
    fn resumable(&self) -> bool {
        false
    }
}

/// The fraction of recorded (X, b) pairs on which `model` agrees with ρ about success.
pub fn accuracy(model: &dyn SuccessModel, stats: &TransitionStats, epsilon: f64) -> f64 {
    if stats.is_empty() {
        return 1.0;
    }
    let mut agree = 0usize;
    let mut probs = Vec::with_capacity(1);
    for e in stats.entries() {
        model.success_probs(&e.state, std::slice::from_ref(&e.behaviour), &mut probs);
        agree += usize::from((probs[0] > 0.5) == (e.counts.rho(epsilon) > 0.5));
    }
    agree as f64 / stats.len() as f64
}
