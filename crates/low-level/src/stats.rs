//! What each PPO update reports.

use serde::{Deserialize, Serialize};

/// The statistics of one PPO update (one rollout and the optimisation on it).
///
/// Losses and diagnostics are means over every minibatch of the update. Nothing here depends
/// on wall-clock time, so two runs with the same seeds report identical statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    /// The update's number over the learner's life, from 1.
    pub update: usize,
    /// Environment steps (over all copies) taken over the learner's life, this rollout included.
    pub env_steps: u64,
    /// The learning rate of this update.
    pub learning_rate: f64,
    /// Episodes that finished during the rollout.
    pub episodes: usize,
    /// Mean undiscounted return of the episodes that finished during the rollout (`None` if
    /// none did).
    pub mean_episode_return: Option<f64>,
    /// Mean length of the episodes that finished during the rollout.
    pub mean_episode_length: Option<f64>,
    /// The clipped surrogate loss −min(ρÂ, clip(ρ, 1 ± ε)Â) (ρ the probability ratio).
    pub policy_loss: f64,
    /// ½ (V − R)², clipped around V_old if the config says so.
    pub value_loss: f64,
    /// The entropy of the masked policy, in nats.
    pub entropy: f64,
    /// The approximate KL(π_old ‖ π), estimated as E[(ρ − 1) − log ρ] (Schulman's k3).
    pub approx_kl: f64,
    /// The fraction of transitions whose ratio left [1 − ε, 1 + ε].
    pub clip_fraction: f64,
    /// 1 − Var(R − V_old) / Var(R) over the rollout: how much of the returns the old values
    /// explained (1 perfect, ≤ 0 no better than a constant); `None` when the returns were
    /// all equal.
    pub explained_variance: Option<f64>,
    /// The mean global gradient norm before clipping.
    pub grad_norm: f64,
    /// Epochs run (fewer than `n_epochs` when `target_kl` stopped the update early).
    pub epochs: usize,
}
