//! The crate's error type.

use std::path::PathBuf;

use mead_abstraction::EnvError;

/// Everything that can go wrong building, training, saving or loading a PPO learner.
#[derive(Debug, thiserror::Error)]
pub enum PpoError {
    /// A configuration value of [`PpoConfig`](crate::PpoConfig) is out of range (the error
    /// names the key).
    #[error("invalid PPO config: {0}")]
    InvalidConfig(#[from] mead_abstraction::ConfigError),
    /// The network needs at least one observation component and one action.
    #[error("a PPO network needs obs_dim ≥ 1 and num_actions ≥ 1, got {obs_dim} and {num_actions}")]
    EmptySpace {
        /// The observation length asked for.
        obs_dim: usize,
        /// The action count asked for.
        num_actions: usize,
    },
    /// A vectorised environment with no copies.
    #[error("the vectorised environment has no copies")]
    NoEnvs,
    /// The environment's shape differs from the network's.
    #[error("the environment has {what} {found}, but the network was built for {expected}")]
    ShapeMismatch {
        /// "obs_dim" or "num_actions".
        what: &'static str,
        /// The network's value.
        expected: usize,
        /// The environment's value.
        found: usize,
    },
    /// A batch given to [`Ppo::evaluate`](crate::Ppo::evaluate) or its kin is malformed.
    #[error("malformed batch: {0}")]
    BatchShape(String),
    /// An observation came with a mask that allows no action.
    #[error("copy {env} offered an observation with no legal action")]
    NoLegalAction {
        /// The index of the copy (or the row of the batch).
        env: usize,
    },
    /// The environment refused a call.
    #[error("the environment failed: {0}")]
    Env(#[from] EnvError),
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
    /// A saved learner's description is not valid JSON of the expected shape.
    #[error("`{}` is not a valid saved PPO learner: {source}", path.display())]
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
    /// A saved learner is readable but inconsistent (wrong format or version, bad config).
    #[error("`{}`: {reason}", path.display())]
    Format {
        /// The path of the saved learner.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
