//! Dreamer-v3 (Hafner et al., 2023) for discrete actions with per-state masks, in burn: the
//! paper's model-based baseline on the Ab-MDP.
//!
//! - **World model**: a set-attention encoder over the observation's item slots, an RSSM
//!   with a GRU deterministic state h and `stoch × classes` categorical latents z (1% uniform
//!   mix, straight-through gradients), a decoder of the observation in symlog space (and of
//!   the legal-action mask, ours), a two-hot symlog reward head and a continue head; loss =
//!   prediction + 0.5 · max(1, KL(sg(q) ‖ p)) + 0.1 · max(1, KL(q ‖ sg(p))).
//! - **Actor-critic in imagination**: from every replayed step, `horizon` steps imagined
//!   with the prior and the actor; λ-returns on the critic's values; the actor by REINFORCE
//!   on (R − v) / max(1, P95 − P5) (percentiles as moving averages) with an entropy bonus; a
//!   two-hot critic pulled toward a slow (EMA) copy of itself.
//! - **Replay**: uniformly drawn sequences (`batch_size × batch_length`), one training step
//!   per `batch_size × batch_length / train_ratio` policy steps after `prefill` random ones.
//!
//! Every random choice (weights, latent samples, actions, replay draws) comes from ChaCha
//! streams of the learner's seed, drawn on the host: the same seed and environment give the
//! same run.

mod checkpoint;
mod config;
pub(crate) mod dist;
mod error;
mod learner;
mod nets;
mod replay;
mod train;

#[cfg(test)]
mod probes;

pub use checkpoint::{ACTOR_FILE, CRITIC_FILE, DREAMER_FILE, WORLD_MODEL_FILE};
pub use config::{DreamerConfig, DreamerSize};
pub use error::DreamerError;
pub(crate) use learner::argmax;
pub use learner::{ActMode, Dreamer, DreamerSession, Filter, TrainStats};
pub use train::TrainStep;
