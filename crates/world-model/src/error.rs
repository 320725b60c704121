//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong building, fitting, saving or loading a world model.
#[derive(Debug, thiserror::Error)]
pub enum WorldModelError {
    /// A configuration value of [`AttentionConfig`](crate::AttentionConfig) is out of range
    /// (the error names the key).
    #[error("invalid world-model config: {0}")]
    InvalidConfig(#[from] mead_abstraction::ConfigError),
    /// The identity embedder's width differs from the config's `identity_dim`.
    #[error(
        "the identity embedder gives {found}-d vectors but the config's `identity_dim` is {expected}"
    )]
    EmbedderDimension {
        /// `identity_dim` of the config.
        expected: usize,
        /// [`IdentityEmbedder::dim`](mead_abstraction::IdentityEmbedder::dim) of the embedder.
        found: usize,
    },
    /// The attribute vocabulary must hold between 1 and 256 attributes.
    #[error("a world model needs between 1 and 256 attributes, got {0}")]
    NumAttributes(usize),
    /// An item or behaviour of the data uses an attribute outside the vocabulary.
    #[error("attribute {attribute} is outside the vocabulary of {num_attributes} attributes")]
    AttributeOutOfRange {
        /// The attribute index found in the data.
        attribute: u8,
        /// The size of the vocabulary the model was built for.
        num_attributes: usize,
    },
    /// There is nothing to fit: the transition statistics are empty.
    #[error("no transitions to fit: the transition statistics are empty")]
    NoData,

    /// A generative fit found no transition recorded with its next state.
    #[error(
        "no transitions with their next states to fit the generative model (record them with `TransitionStats::record_next`)"
    )]
    NoNextStates,

    /// The generative head was asked for trainable identity embeddings.
    #[error(
        "the generative head embeds identities with frozen text only (`identity_embedding = \"frozen_text\"`)"
    )]
    GenerativeEmbedding,
    /// The generative head was asked for a joint pair query, which only the discriminative
    /// model has.
    #[error(
        "the generative head queries two-item behaviours by the sum only (`pair_query = \"sum\"`); \"joint\" is the discriminative model's"
    )]
    GenerativePairQuery,
    /// A file or folder could not be read or written.
    #[error("cannot {action} `{}`: {source}", path.display())]
    Io {
        /// What was attempted ("create", "read", "write").
        action: &'static str,
        /// The path concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A saved model description is not valid JSON of the expected shape.
    #[error("`{}` is not a valid saved world model: {source}", path.display())]
    Json {
        /// The path of the JSON file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// burn could not save or load the weights file.
    #[error("cannot {action} the weights `{}`: {message}", path.display())]
    Weights {
        /// "save" or "load".
        action: &'static str,
        /// The path of the weights file.
        path: PathBuf,
        /// burn's message.
        message: String,
    },
    /// A saved model is readable but inconsistent (wrong format version, mismatched sizes).
    #[error("`{}`: {reason}", path.display())]
    Format {
        /// The path of the saved model.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
