//! The learners: the paper's discriminative attention model (MEAD), the non-parametric count
//! model it is compared with, and (in their own files) the generative model and NCS's k-means
//! model.

use std::path::Path;
use std::sync::Arc;

use mead_abstraction::config::{check_positive, check_probability};
use mead_abstraction::embedding::IdentityEmbedder;
use mead_abstraction::{AbstractState, ConfigError, Identity, SuccessModel, TransitionStats};
use mead_world_model::{AttentionConfig, AttentionModel, CompiledModel, NonParametric};
use serde::{Deserialize, Serialize};

use crate::generative_learner::GenerativeLearner;
use crate::kmeans_learner::KMeansLearner;
use crate::learner::{FitSummary, Learner, accuracy};
use crate::{AgentError, AgentsConfig, setting_differences};

/// Builds a learner from the config, for a number of attributes, its initial weights drawn
/// from a seed.
pub type LearnerBuildFn = fn(&AgentsConfig, usize, u64) -> Result<Box<dyn Learner>, AgentError>;

/// One kind of learner: its name in `[agent] model`, and how it is built.
pub struct LearnerKind {
    /// Its name.
    pub name: &'static str,
    /// One line on what it is.
    pub about: &'static str,
    /// Builds it from the config, for `num_attributes` attributes; `seed` draws its initial
    /// weights.
    pub build: LearnerBuildFn,
}

/// Every learner: a new one is a file in this crate and a line here.
pub const LEARNERS: &[LearnerKind] = &[
    LearnerKind {
        name: "attention",
        about: "the paper's discriminative attention model, `[model]`",
        build: |config, num_attributes, seed| {
            let learner = AttentionLearner::new(config.model.clone(), num_attributes, seed)?;
            Ok(Box::new(learner))
        },
    },
    LearnerKind {
        name: "count",
        about: "the non-parametric count model, `[count]`",
        build: |config, _, _| Ok(Box::new(CountLearner::from_config(&config.count))),
    },
    LearnerKind {
        name: "generative",
        about: "the paper's generative comparison, Pr(X' | X, b) with the attention encoder, `[model]`",
        build: |config, num_attributes, seed| {
            let learner = GenerativeLearner::new(config.model.clone(), num_attributes, seed)?;
            Ok(Box::new(learner))
        },
    },
    LearnerKind {
        name: "kmeans",
        about: "NCS's k-means over attribute vectors with edges between the cores, `[kmeans]`",
        build: |config, num_attributes, _| {
            let learner = KMeansLearner::new(config.kmeans.clone(), num_attributes);
            Ok(Box::new(learner))
        },
    },
];

/// The learner called `name`; the error (key `model`) lists the known ones.
pub fn learner_kind(name: &str) -> Result<&'static LearnerKind, ConfigError> {
    LEARNERS.iter().find(|k| k.name == name).ok_or_else(|| {
        let known: Vec<String> = LEARNERS
            .iter()
            .map(|k| format!("{:?} ({})", k.name, k.about))
            .collect();
        ConfigError::new(
            "model",
            format!("{name:?} is not a learner; known: {}", known.join(", ")),
        )
    })
}

/// The count model's settings (`[count]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CountConfig {
    /// ε of ρ = (successes + ε) / (total + 2ε) (10⁻³).
    pub rho_epsilon: f64,
    /// f(X, b) of a pair never seen: 0 (the default) is no edge, as in the tabular attribute
    /// planner of Zhang et al. (2018); 0.5 is what the ε-smoothing alone gives (optimistic).
    pub unseen: f64,
}

impl Default for CountConfig {
    fn default() -> Self {
        Self {
            rho_epsilon: mead_abstraction::DEFAULT_RHO_EPSILON,
            unseen: 0.0,
        }
    }
}

impl CountConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("rho_epsilon", self.rho_epsilon, 1.0)?;
        check_probability("unseen", self.unseen)
    }
}

/// MEAD's learner: the attention model is refitted from scratch on all data after every
/// collection, then compiled into plain-Rust tables for the planners.
pub struct AttentionLearner {
    model: AttentionModel,
    compiled: CompiledModel,
    rho_epsilon: f64,
}

impl AttentionLearner {
    /// A learner with `config`, for `num_attributes` attributes; identity embeddings come from
    /// the items' descriptions (the deterministic text embedding, with the config's head
    /// weight); `seed` draws the weights used before the first fit.
    pub fn new(
        config: AttentionConfig,
        num_attributes: usize,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let embedder = config.text_embedder();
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
        let mut model = AttentionModel::new(config, num_attributes, embedder)?;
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
        let report = self.model.fit(stats, describe, seed)?;
        self.compiled = self.model.compile();
        Ok(FitSummary::of(
            &report,
            &self.compiled,
            stats,
            self.rho_epsilon,
        ))
    }

    fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        for item in state.items() {
            self.compiled.extend(item.identity, describe);
        }
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.compiled
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.model.save(dir)?)
    }

    fn load(&mut self, dir: &Path, _stats: &TransitionStats) -> Result<(), AgentError> {
        let embedder = Arc::clone(self.model.embedder());
        let loaded = AttentionModel::load(dir, embedder)?;
        let differs: Vec<String> = setting_differences(self.model.config(), loaded.config())
            .into_iter()
            .map(|(key, theirs, ours)| {
                format!("{key}: the checkpoint's {theirs}, this run's {ours}")
            })
            .collect();
        if !differs.is_empty() {
            return Err(AgentError::Checkpoint(format!(
                "the model in {} has another shape or settings than this run's: {}",
                dir.display(),
                differs.join(", ")
            )));
        }
        if loaded.vocabulary().num_attributes() != self.model.vocabulary().num_attributes() {
            return Err(AgentError::Checkpoint(format!(
                "the model in {} knows {} attributes, this task has {}",
                dir.display(),
                loaded.vocabulary().num_attributes(),
                self.model.vocabulary().num_attributes()
            )));
        }
        *self = Self::from_model(loaded);
        Ok(())
    }

    fn resumable(&self) -> bool {
        true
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

    /// The learner `config` describes.
    pub fn from_config(config: &CountConfig) -> Self {
        Self::new(config.rho_epsilon).with_unseen(config.unseen)
    }

    /// The count model of `stats` with this learner's smoothing and unseen value.
    fn model_of(&self, stats: &TransitionStats) -> NonParametric {
        NonParametric::from_stats(stats, self.epsilon).with_unseen(self.unseen)
    }
}

impl Learner for CountLearner {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        _describe: &dyn Fn(Identity) -> String,
        _seed: u64,
    ) -> Result<FitSummary, AgentError> {
        self.model = self.model_of(stats);
        Ok(FitSummary {
            steps: 0,
            resets: 0,
            accuracy: accuracy(&self.model, stats, self.epsilon),
        })
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.model
    }

    /// The count model is its data: loading rebuilds it from `stats`.
    fn load(&mut self, _dir: &Path, stats: &TransitionStats) -> Result<(), AgentError> {
        self.model = self.model_of(stats);
        Ok(())
    }

    fn resumable(&self) -> bool {
        true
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

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        (**self).save(dir)
    }

    fn load(&mut self, dir: &Path, stats: &TransitionStats) -> Result<(), AgentError> {
        (**self).load(dir, stats)
    }

    fn resumable(&self) -> bool {
        (**self).resumable()
    }
}
