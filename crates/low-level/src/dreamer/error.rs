//! Dreamer's error type.

use std::path::PathBuf;

use mead_abstraction::{ConfigError, EnvError};

/// Everything that can go wrong building or running a Dreamer learner.
#[derive(Debug, thiserror::Error)]
pub enum DreamerError {
    /// A value of [`DreamerConfig`](crate::DreamerConfig) is out of range (the error names the key).
    #[error("invalid Dreamer config: {0}")]
    InvalidConfig(#[from] ConfigError),
    /// The observation does not split into the encoder's slots, or there is no action.
    #[error(
        "Dreamer needs obs_dim a positive multiple of encoder.slots ({slots}) and num_actions ≥ 1, got obs_dim {obs_dim} and {num_actions} actions"
    )]
    Shape {
        /// The observation length.
        obs_dim: usize,
        /// The action count.
        num_actions: usize,
        /// The encoder's item slots.
        slots: usize,
    },
    /// The environment's shape differs from the learner's.
    #[error("the environment has {what} {found}, but the learner was built for {expected}")]
    ShapeMismatch {
        /// "obs_dim", "num_actions" or "copies".
        what: &'static str,
        /// The learner's value.
        expected: usize,
        /// The environment's value.
        found: usize,
    },
    /// An observation came with a mask that allows no action.
    #[error("copy {env} offered an observation with no legal action")]
    NoLegalAction {
        /// The copy (or the row of the batch).
        env: usize,
    },
    /// The environment refused a call.
    #[error("the environment failed: {0}")]
    Env(#[from] EnvError),
    /// A file or folder could not be read or written.
    #[error("cannot {action} `{}`: {source}", path.display())]
    Io {
        /// What was attempted.
        action: &'static str,
        /// The path concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// burn could not save or load a weights file.
    #[error("cannot {action} the weights `{}`: {message}", path.display())]
    Weights {
        /// "save" or "load".
        action: &'static str,
        /// The weights file.
        path: PathBuf,
        /// burn's message.
        message: String,
    },
    /// A saved learner is unreadable or does not fit (format, version, shapes).
    #[error("`{}`: {reason}", path.display())]
    Format {
        /// The saved learner's description file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
