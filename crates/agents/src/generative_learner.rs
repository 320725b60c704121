//! The generative learner: the paper's generative comparison, Pr(X′ | X, b) with the attention
//! model's encoder and settings (`[model]`).

use mead_abstraction::{AbstractState, Identity, SuccessModel, TransitionStats};
use mead_world_model::{AttentionConfig, GenerativeModel};

use crate::AgentError;
use crate::learner::{FitSummary, Learner};

/// The generative world model, refitted from scratch on every transition's next state after
/// each collection (the agent records X′ with every transition). Planners see f(X, b) = the
/// probability that b's item takes its new attribute, and Dijkstra expands each behaviour's
/// modal next state.
pub struct GenerativeLearner {
    model: GenerativeModel,
    rho_epsilon: f64,
}

impl GenerativeLearner {
    /// A learner with the attention model's `config` (its encoder and fit settings), for
    /// `num_attributes` attributes, identity embeddings from the items' descriptions; `seed`
    /// draws the weights used before the first fit.
    pub fn new(
        config: AttentionConfig,
        num_attributes: usize,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let rho_epsilon = config.rho_epsilon;
        let embedder = config.text_embedder();
        let mut model = GenerativeModel::new(config, num_attributes, embedder)?;
        model.reset(seed);
        Ok(Self { model, rho_epsilon })
    }

    /// The model.
    pub fn generative(&self) -> &GenerativeModel {
        &self.model
    }
}

impl Learner for GenerativeLearner {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitSummary, AgentError> {
        let report = self.model.fit(stats, describe, seed)?;
        Ok(FitSummary::of(
            &report,
            &self.model,
            stats,
            self.rho_epsilon,
        ))
    }

    fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        self.model.prepare(state, describe);
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.model
    }
}
