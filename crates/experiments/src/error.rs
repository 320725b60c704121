//! The experiments' error type: the lower crates' errors keep their type.

use std::path::PathBuf;

use thiserror::Error;

/// Why an experiment could not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A config value is out of range (the error names the key).
    #[error("{origin}: {error}")]
    Config {
        /// Where the config came from (its file, and the `--set` overrides).
        origin: String,
        /// The key and what is wrong with it.
        error: mead_abstraction::ConfigError,
    },
    /// A config file or override is not TOML of the config's shape (unknown key, wrong type).
    #[error("{origin}: {message}")]
    Parse {
        /// The file or the `--set` override at fault.
        origin: String,
        /// What is wrong, with the key's path.
        message: String,
    },
    /// The run folder exists and may not be touched as asked.
    #[error("{0}")]
    Exists(String),
    /// A matrix cell that does not exist or does not resolve, or a cell folder the matrix
    /// cannot continue.
    #[error("{0}")]
    Matrix(String),
    /// A resumed run did not reproduce what it had written.
    #[error("resume: {0}")]
    Resume(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A results file is not what this crate writes.
    #[error("{}: {message}", path.display())]
    Results {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The task could not be resolved or built (an unknown id, a bad world file, a real game
    /// that did not start).
    #[error("task: {0}")]
    Task(#[from] mead_envs::RegistryError),
    /// The agent failed.
    #[error("agent: {0}")]
    Agent(#[from] mead_agents::AgentError),
    /// Behaviour learning failed.
    #[error("behaviour learning: {0}")]
    Behaviours(#[from] mead_low_level::PpoError),
    /// Learning, saving or loading the object map failed.
    #[error("object map: {0}")]
    Map(#[from] mead_low_level::MapLearningError),
}

impl ExperimentError {
    /// The error of an i/o failure on `path`.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
