//! The two learners of the paper: the discriminative attention model (MEAD) and the
//! non-parametric count model it is compared with.

use std::sync::Arc;

use mead_abstraction::embedding::{HashedTextEmbedder, IdentityEmbedder};
use mead_abstraction::{AbstractState, Identity, SuccessModel, TransitionStats};
use mead_world_model::{AttentionConfig, AttentionModel, CompiledModel, NonParametric};

use crate::AgentError;
use crate::learner::{FitSummary, Learner, accuracy};

/// MEAD's learner: the attention model is refitted from scratch on all data after every
/// collection, then compiled into plain-Rust tables for the planners.
pub struct AttentionLearner {
    model: AttentionModel,
    compiled: CompiledModel,
    rho_epsilon: f64,
}

impl AttentionLearner {
    /// A learner with `config`, for `num_attributes` attributes; identity embeddings come from
    /// the items' descriptions (the deterministic text embedding); `seed` draws the weights
    /// used before the first fit.
    pub fn new(
        config: AttentionConfig,
        num_attributes: usize,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        Self::with_embedder(config, num_attributes, seed, embedder)
    }

    /// As [`new`](Self::new), with identity embeddings from `embedder` (its dimension must be
    /// `config.identity_dim`).
    pub fn with_embedder(
        config: AttentionConfig,
        num_attributes: usize,
        seed: u64,
        embedder: Arc<dyn IdentityEmbedder>,
    ) -> Result<Self, AgentError> {
        let rho_epsilon = config.rho_epsilon;
        let mut model = AttentionModel::new(config, num_attributes, embedder)
            .map_err(|e| AgentError::Model(e.to_string()))?;
        model.reset(seed);
        let compiled = model.compile();
        Ok(Self {
            model,
            compiled,
            rho_epsilon,
        })
    }

    /// A learner around an existing (e.g. loaded) model.
    pub fn from_model(model: AttentionModel) -> Self {
        let rho_epsilon = model.config().rho_epsilon;
        let compiled = model.compile();
        Self {
            model,
            compiled,
            rho_epsilon,
        }
    }

    /// The burn model.
    pub fn attention(&self) -> &AttentionModel {
        &self.model
    }

    /// The compiled model the planners query.
    pub fn compiled(&self) -> &CompiledModel {
        &self.compiled
    }
}

impl Learner for AttentionLearner {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitSummary, AgentError> {
        let report = self
            .model
            .fit(stats, describe, seed)
            .map_err(|e| AgentError::Model(e.to_string()))?;
        self.compiled = self.model.compile();
        tracing::debug!(
            steps = report.steps,
            resets = report.resets,
            seconds = report.seconds,
            "fit"
        );
        Ok(FitSummary {
            steps: report.steps as u64,
            resets: report.resets as u32,
            accuracy: accuracy(&self.compiled, stats, self.rho_epsilon),
        })
    }

    fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        for item in state.items() {
            self.compiled.extend(item.identity, describe);
        }
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.compiled
    }
}

/// The non-parametric learner (Zhang et al. 2018): f(X, b) = ρ(X, b), 0.5 where unseen.
pub struct CountLearner {
    model: NonParametric,
    epsilon: f64,
    unseen: f64,
}

impl CountLearner {
    /// A count learner with smoothing `epsilon`; a pair never seen scores 0.5 (the smoothing's
    /// value) unless [`with_unseen`](Self::with_unseen) says otherwise.
    pub fn new(epsilon: f64) -> Self {
        Self {
            model: NonParametric::from_stats(&TransitionStats::new(), epsilon),
            epsilon,
            unseen: 0.5,
        }
    }

    /// The same learner scoring `unseen` for pairs never seen (0: no edge, as in the tabular
    /// attribute planner).
    pub fn with_unseen(mut self, unseen: f64) -> Self {
        self.unseen = unseen;
        self.model = self.model.with_unseen(unseen);
        self
    }
}

impl Learner for CountLearner {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        _describe: &dyn Fn(Identity) -> String,
        _seed: u64,
    ) -> Result<FitSummary, AgentError> {
        self.model = NonParametric::from_stats(stats, self.epsilon).with_unseen(self.unseen);
        Ok(FitSummary {
            steps: 0,
            resets: 0,
            accuracy: accuracy(&self.model, stats, self.epsilon),
        })
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.model
    }
}

impl<T: Learner + ?Sized> Learner for Box<T> {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitSummary, AgentError> {
        (**self).fit(stats, describe, seed)
    }

    fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        (**self).prepare(state, describe);
    }

    fn model(&self) -> &dyn SuccessModel {
        (**self).model()
    }
}
