//! The agents' error type.

use thiserror::Error;

/// Why an agent stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AgentError {
    /// The Ab-MDP (or its environment) failed.
    #[error(transparent)]
    AbMdp(#[from] mead_abstraction::AbMdpError),
    /// A setting is out of range.
    #[error("bad agent configuration: {0}")]
    Config(String),
    /// A config section holds a value out of range (the error names the key).
    #[error("bad agent configuration: {0}")]
    InvalidConfig(#[from] mead_abstraction::ConfigError),
    /// A state offered no behaviour at all.
    #[error("no candidate behaviour in state {0}")]
    NoCandidates(String),
    /// The environment lost this many episodes in a row: it is failing, not flaking.
    #[error("the environment lost {episodes} episodes in a row; giving up (last: {last})")]
    Interrupted {
        /// Episodes lost in a row.
        episodes: u32,
        /// The last loss.
        last: String,
    },
    /// The PPO learner failed (or refused its config).
    #[error("PPO: {0}")]
    Ppo(#[from] mead_low_level::PpoError),
    /// The Dreamer learner failed (or refused its config).
    #[error("Dreamer: {0}")]
    Dreamer(#[from] mead_low_level::DreamerError),
    /// The world model failed.
    #[error("world model: {0}")]
    Model(#[from] mead_world_model::WorldModelError),
    /// The agent keeps nothing it could save or load.
    #[error("the {0} agent keeps no checkpoint")]
    NoCheckpoint(&'static str),
    /// A checkpoint could not be written or read, or does not fit this agent.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The agent cannot start from another run's checkpoint (only MEAD-family agents can).
    #[error("this agent cannot start from a pre-trained checkpoint (transfer is MEAD's)")]
    NoTransfer,
}

impl AgentError {
    /// Whether the environment lost the episode ([`EnvError::Interrupted`]) and is usable
    /// again after a reset.
    ///
    /// [`EnvError::Interrupted`]: mead_abstraction::EnvError::Interrupted
    pub fn is_interrupted(&self) -> bool {
        matches!(
            self,
            AgentError::AbMdp(mead_abstraction::AbMdpError::Env(
                mead_abstraction::EnvError::Interrupted { .. }
            ))
        )
    }
}
