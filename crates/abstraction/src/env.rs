//! The gymnasium-style low-level environment trait.

use thiserror::Error;

/// What [`Env::step`] returns: gymnasium's `(obs, reward, terminated, truncated, info)`.
///
/// The observation is borrowed from the environment, which keeps one observation buffer
/// and updates it in place; copy what you need before the next step.
#[derive(Debug)]
pub struct Step<'a, O, I> {
    /// The observation after the action.
    pub obs: &'a O,
    /// The environment's reward for this step.
    pub reward: f64,
    /// The episode ended inside the MDP (success, death, or a time limit the environment
    /// treats as terminal, as MiniHack does).
    pub terminated: bool,
    /// The episode was cut short from outside the MDP.
    pub truncated: bool,
    /// Extra per-step information (for MiniHack: the end status).
    pub info: I,
}

impl<O, I> Step<'_, O, I> {
    /// Whether the episode is over (`terminated || truncated`).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A low-level environment with discrete actions, in the gymnasium style.
///
/// Implementations are deterministic given the seed of [`Env::reset`]: the same seed and the
/// same actions give the same observations.
pub trait Env {
    /// The observation type.
    type Obs;
    /// The per-step info type.
    type Info: Clone + std::fmt::Debug;

    /// The number of primitive actions; valid actions are `0..num_actions()`.
    fn num_actions(&self) -> usize;

    /// Starts a new episode from `seed` and returns its first observation.
    fn reset(&mut self, seed: u64) -> Result<(&Self::Obs, Self::Info), EnvError>;

    /// Takes one primitive action.
    fn step(&mut self, action: usize) -> Result<Step<'_, Self::Obs, Self::Info>, EnvError>;

    /// The observation of the last `reset` or `step`.
    fn observation(&self) -> &Self::Obs;
}

/// Why an environment refused a call.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EnvError {
    /// The action index is not in `0..num_actions`.
    #[error("action {action} is out of range: this environment has actions 0..{num_actions}")]
    ActionOutOfRange {
        /// The refused action.
        action: usize,
        /// The number of actions.
        num_actions: usize,
    },
    /// `step` was called after the episode ended; call `reset` first.
    #[error("the episode is over (step {steps} ended it); call reset before stepping again")]
    EpisodeFinished {
        /// The number of steps the finished episode took.
        steps: u32,
    },
    /// `step` was called before the first `reset`.
    #[error("the environment has not been reset; call reset before step")]
    NotReset,
    /// The episode was lost (e.g. the process running the real game died) and the environment
    /// is usable again after a `reset`; agents discard the episode and go on.
    #[error("the episode was interrupted ({reason}); reset to start a new one")]
    Interrupted {
        /// What happened.
        reason: String,
    },
    /// An environment-specific failure (a bridge that cannot start, a protocol error, ...).
    #[error("{context}: {source}")]
    Backend {
        /// What the environment was doing.
        context: String,
        /// The underlying error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}
