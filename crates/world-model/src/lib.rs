//! Success models for MEAD (GX-Chen, Marino and Fergus, ICLR 2025): f(X, b), the probability
//! that behaviour b succeeds from abstract state X, learned from transition statistics.
//!
//! [`AttentionModel`] is the paper's discriminative world model: a small key-query attention
//! network over the item set, trained in burn with binary cross-entropy against the smoothed
//! empirical success rate ρ(X, b), and [`fit`](AttentionModel::fit) runs Algorithm 1's inner
//! loop (reset the weights, train until the running accuracy reaches the target, reset again
//! at a local minimum). Items and behaviours are rows of a [`Vocabulary`] of (identity,
//! attribute) pairs, each embedded as identity embedding ++ attribute one-hot, which is what
//! makes the exact "pair-table" training fast. [`AttentionModel::compile`] turns a fitted model
//! into a [`CompiledModel`], plain Rust tables that planners query in microseconds. The
//! baseline [`NonParametric`] plans with ρ itself (Zhang et al., 2018), [`KMeansModel`] is
//! the k-means model of NCS (Chang et al., 2023): cores of attribute vectors, edges between
//! them, and [`GenerativeModel`] is the paper's generative comparison: the same encoder with a
//! head that predicts each item's next attribute, Pr(X′ | X, b).
//!
//! Everything implements [`SuccessModel`](mead_abstraction::SuccessModel) where it can, and
//! knows nothing of environments or planners. Fits are deterministic given a seed: batches and
//! initial weights come from ChaCha streams ([`mead_abstraction::rng`]), not from burn's
//! process-global seed. Hyper-parameters live in [`AttentionConfig`], whose `Default` is the
//! paper's table.
//!
//! ```
//! use std::sync::Arc;
//! use mead_abstraction::{
//!     AbstractState, Attribute, Behaviour, HashedTextEmbedder, Identity, Item, SuccessModel,
//!     TransitionStats,
//! };
//! use mead_world_model::{AttentionConfig, AttentionModel, NonParametric};
//!
//! // Two attributes: 0 = in the world, 1 = in the inventory.
//! let wand = Item::new(Identity(7), Attribute(0));
//! let x = AbstractState::new([Item::new(Identity(1), Attribute(0)), wand]);
//! let pick_up = Behaviour::new(wand, Attribute(1));
//! let mut stats = TransitionStats::new();
//! stats.record(&x, &pick_up, true);
//!
//! // A small model and a short fit for the example; `AttentionConfig::default()` is the paper's.
//! let config = AttentionConfig {
//!     identity_dim: 16, d_hidden: 16, d_k: 16, learning_rate: 1e-2,
//!     min_steps: 50, max_steps: 1000, ..AttentionConfig::default()
//! };
//! let describe = |id: Identity| if id == Identity(7) { "oak wand".into() } else { "human".into() };
//! let mut model = AttentionModel::new(config, 2, Arc::new(HashedTextEmbedder::new(16)))?;
//! let report = model.fit(&stats, &describe, 42)?;
//! assert!(report.converged);
//!
//! let planner_model = model.compile();
//! assert!(planner_model.success_prob(&x, &pick_up) > 0.5);
//! assert!(NonParametric::from_stats(&stats, 1e-3).success_prob(&x, &pick_up) > 0.99);
//! # Ok::<(), mead_world_model::WorldModelError>(())
//! ```

mod adam;
mod attention;
mod backend;
mod compiled;
mod config;
mod cost;
mod dataset;
mod dense;
mod error;
mod generative;
mod helper;
mod init;
mod joint;
mod kmeans;
mod net;
mod nonparametric;
mod pair_loss;
mod persist;
mod progress;
mod report;
mod table_grad;
mod vocab;

#[cfg(test)]
mod testing;

pub use attention::AttentionModel;
pub use backend::BackendKind;
pub use compiled::{CompiledModel, Describer};
pub use config::{AttentionConfig, IdentityEmbeddingKind, PairQuery};
pub use cost::{Gemm, StepFlops, StepShape, gemm_seconds};
pub use error::WorldModelError;
pub use generative::GenerativeModel;
pub use helper::{FIT_THREADS_VAR, fit_threads};
pub use init::random_identity_vector;
pub use kmeans::{KMeansModel, kmeans};
pub use nonparametric::NonParametric;
pub use persist::{MODEL_FILE, WEIGHTS_FILE};
pub use report::FitReport;
pub use vocab::Vocabulary;
