//! The `[model]` section as the world model's config.

use std::sync::Arc;

use mead_abstraction::embedding::{HashedTextEmbedder, IdentityEmbedder};
use mead_world_model::{AttentionConfig, IdentityEmbeddingKind};

use crate::config::{IdentityChoice, ModelSection};

/// The attention model's config from `[model]` (the fields `[model]` does not name keep the
/// world model's defaults).
pub fn attention_config(m: &ModelSection) -> AttentionConfig {
    AttentionConfig {
        identity_dim: m.identity_dim,
        identity_embedding: match m.identity {
            IdentityChoice::Text => IdentityEmbeddingKind::FrozenText,
            IdentityChoice::Random => IdentityEmbeddingKind::TrainableRandom,
        },
        d_hidden: m.hidden,
        d_k: m.key_dim,
        learning_rate: m.learning_rate,
        adam_eps: m.adam_eps as f32,
        max_batch: m.max_batch,
        rho_epsilon: m.rho_epsilon,
        min_steps: m.min_steps as usize,
        max_steps: m.max_steps as usize,
        target_accuracy: m.target_accuracy,
        ..AttentionConfig::default()
    }
}

/// The text embedder of `[model]`: the hashed text embedding with its head-word weight.
pub fn identity_embedder(m: &ModelSection) -> Arc<dyn IdentityEmbedder> {
    Arc::new(HashedTextEmbedder::new(m.identity_dim).with_head_weight(m.identity_head_weight))
}
