//! The experiments' error type.

use thiserror::Error;

/// Why an experiment could not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The config is invalid (the message names the key).
    #[error("config: {0}")]
    Config(String),
    /// The run folder exists and may not be touched as asked.
    #[error("{0}")]
    Exists(String),
    /// A resumed run did not reproduce what it had written.
    #[error("resume: {0}")]
    Resume(String),
    /// Reading or writing a file failed (the message names it).
    #[error("i/o: {0}")]
    Io(String),
    /// The agent failed.
    #[error("agent: {0}")]
    Agent(String),
}
