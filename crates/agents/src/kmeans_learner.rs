//! The k-means learner of NCS (Chang et al. 2023), the paper's comparison in App. "Other Model
//! Learning Approaches": `[agent] model = "kmeans"`, with `[kmeans]`. Planned with Dijkstra (the
//! paper's hybrid) or, with `[agent] planner = "greedy"`, greedily as NCS plans.

use mead_abstraction::config::{check_count, check_probability};
use mead_abstraction::{ConfigError, Identity, SuccessModel, TransitionStats};
use mead_world_model::KMeansModel;
use serde::{Deserialize, Serialize};

use crate::AgentError;
use crate::learner::{FitSummary, Learner, accuracy};

/// `[kmeans]`: the k-means model's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KMeansConfig {
    /// Cores (clusters of attribute vectors); 0, the default, is one per attribute the data
    /// holds.
    pub clusters: usize,
    /// Rounds of Lloyd's algorithm at most (it stops once no assignment changes).
    pub iterations: usize,
    /// f(X, b) of a behaviour along an edge of the core graph (ours: the graph has no
    /// weights, and below 1 Dijkstra prefers the shorter of two plans).
    pub edge_prob: f64,
}

impl Default for KMeansConfig {
    fn default() -> Self {
        Self {
            clusters: 0,
            iterations: 100,
            edge_prob: 0.9,
        }
    }
}

impl KMeansConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("clusters", self.clusters as u64, 0, 1_000_000)?;
        check_count("iterations", self.iterations as u64, 1, 1_000_000)?;
        check_probability("edge_prob", self.edge_prob)?;
        if self.edge_prob == 0.0 {
            return Err(ConfigError::new(
                "edge_prob",
                "must be above 0 (0 is no edge)",
            ));
        }
        Ok(())
    }
}

/// The k-means learner: refits the cores and their edges on all data after each collection.
pub struct KMeansLearner {
    config: KMeansConfig,
    num_attributes: usize,
    model: KMeansModel,
}

impl KMeansLearner {
    /// A learner for `num_attributes` attributes, with no edge before its first fit.
    pub fn new(config: KMeansConfig, num_attributes: usize) -> Self {
        Self {
            config,
            num_attributes,
            model: KMeansModel::default(),
        }
    }

    /// The fitted model.
    pub fn kmeans(&self) -> &KMeansModel {
        &self.model
    }
}

impl Learner for KMeansLearner {
    fn fit(
        &mut self,
        stats: &TransitionStats,
        _describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitSummary, AgentError> {
        let c = &self.config;
        self.model = KMeansModel::fit(
            stats,
            self.num_attributes,
            c.clusters,
            c.iterations,
            c.edge_prob,
            seed,
        );
        Ok(FitSummary {
            steps: 0,
            resets: 0,
            accuracy: accuracy(&self.model, stats, mead_abstraction::DEFAULT_RHO_EPSILON),
        })
    }

    fn model(&self) -> &dyn SuccessModel {
        &self.model
    }
}
