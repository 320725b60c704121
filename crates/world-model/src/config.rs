//! The attention model's hyper-parameters, with the paper's values as defaults.

use mead_abstraction::DEFAULT_RHO_EPSILON;
use mead_abstraction::config::{ConfigError, check_count, check_number, check_positive};
use mead_abstraction::embedding::PAPER_DIM;
use serde::{Deserialize, Serialize};

use crate::BackendKind;

/// Where an identity's input vector comes from (paper App. "GloVe Semantic Embedding").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IdentityEmbeddingKind {
    /// The default: the embedding of the identity's text description
    /// ([`IdentityEmbedder`](mead_abstraction::IdentityEmbedder)), kept frozen during training.
    #[default]
    FrozenText,
    /// The ablation: an embedding matrix initialised from N(0, 1) at every weight reset and
    /// trained by gradient descent with the rest of the model.
    TrainableRandom,
}

/// How a two-item behaviour b = {c₁, c₂} queries the items (paper App. "Multi-Item
/// Behaviours", which does not say).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairQuery {
    /// The default: q(c₁) + q(c₂), the sum of the two changes' queries (Q is linear, so the
    /// pair's scores are the sum of theirs).
    #[default]
    Sum,
    /// Ours: the pair is one input to the shared MLP, x(c₁) + π(x(c₂)) with π a fixed
    /// permutation of each half's coordinates (so that which attribute goes with which
    /// identity survives the sum), and its query is that input's — not linear in the two
    /// changes', so "plank + 1" and "plank + 1, wood − 1" can part in one state. Needs the
    /// frozen text identities.
    Joint,
}

impl PairQuery {
    /// Whether this is the default (left out of a written config).
    pub fn is_sum(&self) -> bool {
        *self == Self::Sum
    }
}

/// Hyper-parameters of the discriminative attention model and of its fitting loop.
///
/// `Default` gives the paper's values (App. "Model Architecture", "Model Fitting" and the
/// hyper-parameter table); the fields the paper does not state are marked as ours. A config
/// read from TOML or JSON refuses unknown keys, and [`validate`](Self::validate) names the
/// first out-of-range field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttentionConfig {
    /// Width d_iden of an identity embedding; the attribute one-hot is repeated to the same
    /// width, so an item vector has `2 * identity_dim` components (paper: 300, i.e. 600).
    pub identity_dim: usize,
    /// Frozen text-derived identity embeddings (paper default) or trainable N(0, 1) ones.
    pub identity_embedding: IdentityEmbeddingKind,
    /// The text embedding (ours; the paper averages GloVe vectors) averages the words of an
    /// identity's description, its last word (the head noun: "oak wand", "jungle boots")
    /// counting this many times, so that unseen appearances of a known kind of object land
    /// near the seen ones, as GloVe's semantic neighbours do; 1 is a plain mean (ours: 3).
    pub identity_head_weight: f64,
    /// Width of both layers of the shared ReLU MLP, d_emb (paper: 128).
    pub d_hidden: usize,
    /// Width d_k of the keys, queries and values (paper: 256).
    pub d_k: usize,
    /// Adam learning rate (paper: 1e-4).
    pub learning_rate: f64,
    /// Adam (β₁, β₂) (paper: (0.9, 0.999)).
    pub adam_betas: (f64, f64),
    /// Adam ε (paper: 1e-8; burn's own default is 1e-5).
    pub adam_eps: f64,
    /// Largest number of unique (X, b) pairs per optimizer step; all pairs are used when
    /// there are fewer (paper: 2048).
    pub max_batch: usize,
    /// Smoothing ε of the target ρ(X, b) (paper: 1e-3).
    pub rho_epsilon: f64,
    /// Fewest optimizer steps per fit, counted over all resets of the fit (paper: 2500).
    pub min_steps: usize,
    /// Most optimizer steps per fit, counted over all resets of the fit; the fit stops here
    /// even if the target accuracy was not reached (ours: 20000, eight times `min_steps`).
    pub max_steps: usize,
    /// Running accuracy that ends a fit once `min_steps` are done (paper: 0.95).
    pub target_accuracy: f64,
    /// Whether every fit starts from fresh random weights and a fresh optimizer (the paper's
    /// Algorithm 1: true); false continues from the last fit's weights and Adam moments, the
    /// paper's weight-reset ablation. A local minimum resets the weights either way.
    pub reset_before_fit: bool,
    /// Running accuracy a ← s·a + (1 − s)·(batch accuracy); this field is s (ours: 0.99, a
    /// horizon of ⌈1/(1 − s)⌉ = 100 steps). The first weights' a starts at their first
    /// batch's accuracy. After a reset a starts from no evidence: it is the bias-corrected
    /// m / (1 − sⁿ), m ← s·m + (1 − s)·(batch accuracy) from m = 0 over the n steps since the
    /// reset, and the fit may stop only once a has seen a horizon of steps of the new weights,
    /// so one lucky batch of fresh weights cannot end it. Before the first reset `min_steps`
    /// alone holds the fit back, as in the paper's Algorithm 1.
    pub accuracy_smoothing: f64,
    /// The local-minimum test smooths the per-step change of the running accuracy,
    /// d ← s·d + (1 − s)·Δa (bias-corrected); this field is s (ours: 0.999, about 1000 steps).
    pub plateau_smoothing: f64,
    /// Steps after a reset before a local minimum may be declared (ours: 1000).
    pub plateau_patience: usize,
    /// A local minimum is |d| < tolerance while the running accuracy is below target: the
    /// accuracy moves by less than this per step (ours: 1e-6, i.e. 0.1 % per 1000 steps).
    pub plateau_tolerance: f64,
    /// A local minimum whose running accuracy is within this of an earlier local minimum's in
    /// the same fit ends the fit (once `min_steps` are done) instead of resetting the weights
    /// again: fresh weights met the same plateau, so the data sets it (stochastic outcomes,
    /// as of learned behaviours), and more resets only run the fit to `max_steps`. Ours: 0,
    /// off, Algorithm 1 as the paper has it; the learned-behaviour configs set 0.02.
    pub plateau_repeat_tolerance: f64,
    /// The running accuracy counts only the pairs whose side of ½ their own data decides:
    /// |ρ − ½| > z·√(ρ(1 − ρ)/N(X, b)) for this z, with ρ the smoothed target (so a pair whose
    /// outcomes all agree, even one seen once, always counts). A pair seen a few times with
    /// mixed outcomes, as of stochastic learned behaviours, may lie on either side of ½ by
    /// chance, and such pairs can hold the accuracy of every pair below the target whatever
    /// the weights, so that each fit runs to `max_steps`. Ours: 0, every pair counts, as in
    /// the paper's Algorithm 1 (docs/behaviour-learning.md has what 2 did on learned
    /// behaviours). The loss is the same either way; the generative model's fit counts every
    /// pair.
    #[serde(skip_serializing_if = "is_zero")]
    pub decided_z: f64,
    /// The burn backend that trains and runs the model (ours: Flex; NdArray in builds with
    /// the `ndarray` feature).
    pub backend: BackendKind,
    /// How a two-item behaviour queries the items ([`PairQuery`]; the default, `sum`, is left
    /// out of a written config).
    #[serde(skip_serializing_if = "PairQuery::is_sum")]
    pub pair_query: PairQuery,
}

/// Whether a setting is 0, its off value (left out of a written config).
fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

impl Default for AttentionConfig {
    fn default() -> Self {
        Self {
            identity_dim: PAPER_DIM,
            identity_embedding: IdentityEmbeddingKind::FrozenText,
            identity_head_weight: 3.0,
            d_hidden: 128,
            d_k: 256,
            learning_rate: 1e-4,
            adam_betas: (0.9, 0.999),
            adam_eps: 1e-8,
            max_batch: 2048,
            rho_epsilon: DEFAULT_RHO_EPSILON,
            min_steps: 2500,
            max_steps: 20_000,
            target_accuracy: 0.95,
            reset_before_fit: true,
            accuracy_smoothing: 0.99,
            plateau_smoothing: 0.999,
            plateau_patience: 1000,
            plateau_tolerance: 1e-6,
            plateau_repeat_tolerance: 0.0,
            decided_z: 0.0,
            backend: BackendKind::Flex,
            pair_query: PairQuery::Sum,
        }
    }
}

impl AttentionConfig {
    /// The text embedding of identities this config names: the hashed embedding of the
    /// description, `identity_dim` wide, with `identity_head_weight`.
    pub fn text_embedder(&self) -> std::sync::Arc<dyn mead_abstraction::IdentityEmbedder> {
        std::sync::Arc::new(
            mead_abstraction::HashedTextEmbedder::new(self.identity_dim)
                .with_head_weight(self.identity_head_weight),
        )
    }

    /// The width of one item (or behaviour) input vector: identity plus attribute block.
    pub fn d_in(&self) -> usize {
        2 * self.identity_dim
    }

    /// The widest identity embedding, MLP or projection a config may ask for.
    pub const MAX_WIDTH: usize = 8192;
    /// The largest batch a config may ask for.
    pub const MAX_BATCH: usize = 1 << 20;
    /// The most optimizer steps per fit a config may ask for.
    pub const MAX_STEPS: usize = 100_000_000;

    /// Checks every field's range; the error names the first offending field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let width = Self::MAX_WIDTH as u64;
        check_count("identity_dim", self.identity_dim as u64, 1, width)?;
        check_positive("identity_head_weight", self.identity_head_weight, 1e6)?;
        check_count("d_hidden", self.d_hidden as u64, 1, width)?;
        check_count("d_k", self.d_k as u64, 1, width)?;
        check_positive("learning_rate", self.learning_rate, 1.0)?;
        let (b1, b2) = self.adam_betas;
        if !((0.0..1.0).contains(&b1) && (0.0..1.0).contains(&b2)) {
            return Err(ConfigError::new(
                "adam_betas",
                format!("must both lie in [0, 1), got [{b1}, {b2}]"),
            ));
        }
        check_positive("adam_eps", self.adam_eps, 1.0)?;
        check_count(
            "max_batch",
            self.max_batch as u64,
            1,
            Self::MAX_BATCH as u64,
        )?;
        check_positive("rho_epsilon", self.rho_epsilon, 1.0)?;
        let max_steps = Self::MAX_STEPS as u64;
        check_count("max_steps", self.max_steps as u64, 1, max_steps)?;
        check_count("min_steps", self.min_steps as u64, 0, self.max_steps as u64).map_err(
            |_| {
                ConfigError::new(
                    "min_steps",
                    format!(
                        "({}) must not exceed max_steps ({})",
                        self.min_steps, self.max_steps
                    ),
                )
            },
        )?;
        check_positive("target_accuracy", self.target_accuracy, 1.0)?;
        for (key, s) in [
            ("accuracy_smoothing", self.accuracy_smoothing),
            ("plateau_smoothing", self.plateau_smoothing),
        ] {
            if !(0.0..1.0).contains(&s) {
                return Err(ConfigError::new(
                    key,
                    format!("must lie in [0, 1), got {s}"),
                ));
            }
        }
        check_count(
            "plateau_patience",
            self.plateau_patience as u64,
            0,
            max_steps,
        )?;
        check_number("plateau_tolerance", self.plateau_tolerance, 0.0, 1.0)?;
        check_number(
            "plateau_repeat_tolerance",
            self.plateau_repeat_tolerance,
            0.0,
            1.0,
        )?;
        check_number("decided_z", self.decided_z, 0.0, 100.0)?;
        if self.pair_query == PairQuery::Joint
            && self.identity_embedding != IdentityEmbeddingKind::FrozenText
        {
            return Err(ConfigError::new(
                "pair_query",
                "\"joint\" needs identity_embedding = \"frozen_text\"".to_owned(),
            ));
        }
        if !self.backend.is_built() {
            return Err(ConfigError::new(
                "backend",
                format!(
                    "{:?} is not in this build: rebuild with `--features ndarray` (e.g. `cargo run --release -p xtask --features ndarray -- ...`), or use \"flex\"",
                    self.backend.name()
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_joint_pair_query_needs_text_identities() {
        let c = AttentionConfig {
            pair_query: PairQuery::Joint,
            identity_embedding: IdentityEmbeddingKind::TrainableRandom,
            ..AttentionConfig::default()
        };
        let e = c.validate().unwrap_err();
        assert!(e.to_string().contains("pair_query"), "{e}");
        let text = AttentionConfig {
            pair_query: PairQuery::Joint,
            ..AttentionConfig::default()
        };
        assert!(text.validate().is_ok());
    }

    #[test]
    fn a_backend_missing_from_the_build_is_refused_by_name() {
        let c = AttentionConfig {
            backend: BackendKind::Ndarray,
            ..AttentionConfig::default()
        };
        match c.validate() {
            Ok(()) => assert!(BackendKind::Ndarray.is_built()),
            Err(e) => {
                assert!(!BackendKind::Ndarray.is_built());
                let message = e.to_string();
                assert!(
                    message.contains("backend") && message.contains("--features ndarray"),
                    "{message}"
                );
            }
        }
    }

    #[test]
    fn the_default_is_the_paper_and_is_valid() {
        let c = AttentionConfig::default();
        assert_eq!(
            (c.identity_dim, c.d_in(), c.d_hidden, c.d_k),
            (300, 600, 128, 256)
        );
        assert_eq!(
            (c.learning_rate, c.adam_betas, c.adam_eps),
            (1e-4, (0.9, 0.999), 1e-8)
        );
        assert_eq!(
            (c.max_batch, c.min_steps, c.target_accuracy),
            (2048, 2500, 0.95)
        );
        assert_eq!(c.identity_embedding, IdentityEmbeddingKind::FrozenText);
        c.validate().unwrap();
    }

    #[test]
    fn an_out_of_range_field_is_named() {
        let c = AttentionConfig {
            min_steps: 10,
            max_steps: 5,
            ..AttentionConfig::default()
        };
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("`min_steps`"), "{err}");
        let c = AttentionConfig {
            adam_betas: (0.9, 1.0),
            ..AttentionConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("`adam_betas`")
        );
    }

    #[test]
    fn unknown_keys_are_refused_and_missing_keys_default() {
        let c: AttentionConfig =
            serde_json::from_str(r#"{"d_k": 64, "identity_embedding": "trainable_random"}"#)
                .unwrap();
        assert_eq!(c.d_k, 64);
        assert_eq!(c.identity_embedding, IdentityEmbeddingKind::TrainableRandom);
        assert_eq!(c.d_hidden, 128);
        let err = serde_json::from_str::<AttentionConfig>(r#"{"dk": 64}"#).unwrap_err();
        assert!(err.to_string().contains("dk"), "{err}");
    }
}
