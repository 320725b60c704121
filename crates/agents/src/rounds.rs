//! [`RoundAgent`]: what the experiment runner drives, round by round, whatever the agent.

use std::path::Path;

use mead_abstraction::{AbstractEnv, SuccessModel, TransitionStats};

use crate::{AgentError, RoundReport, TraceStep};

/// An agent that learns in rounds, each ending with an evaluation (MEAD, the PPO baseline,
/// ...); what [`build_agent`](crate::build_agent) returns.
pub trait RoundAgent {
    /// Whether the frame budget is spent.
    fn finished(&self) -> bool;

    /// One round: learn from more frames, then evaluate.
    fn run_round(&mut self) -> Result<RoundReport, AgentError>;

    /// Plays one evaluation episode from `seed` and returns every abstract step (with the
    /// plan behind it, for a planning agent), for inspection; no counter is touched.
    fn trace_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError>;

    /// The Ab-MDP the agent is evaluated in (it names identities and attributes, and gives
    /// the candidates of any state).
    fn eval_abmdp(&self) -> &dyn AbstractEnv;

    /// The success model the agent plans with; `None` for a model-free agent.
    fn world_model(&self) -> Option<&dyn SuccessModel> {
        None
    }

    /// The abstract transitions a model-based agent has collected (its model's data); `None`
    /// for a model-free agent.
    fn transition_stats(&self) -> Option<&TransitionStats> {
        None
    }

    /// Saves the agent into the folder `dir`: what it learned and, for a
    /// [`resumable`](Self::resumable) agent, everything it needs to continue.
    fn save(&self, dir: &Path) -> Result<(), AgentError>;

    /// Takes back what an earlier [`save`](Self::save) into `dir` holds (for a resumable
    /// agent built with the same config, task and seed: its next round comes out as the
    /// uninterrupted run's).
    fn load(&mut self, dir: &Path) -> Result<(), AgentError>;

    /// Whether [`load`](Self::load) continues a run exactly where [`save`](Self::save) left
    /// it (otherwise a resumed run replays its rounds).
    fn resumable(&self) -> bool {
        false
    }

    /// Starts this freshly built agent from what a checkpoint of a pre-training run holds
    /// (another task, the same model shape): transfer.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        let _ = dir;
        Err(AgentError::NoTransfer)
    }

    /// Evaluates without learning first: round 0, the zero-shot point of a fine-tuning run.
    fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        Err(AgentError::NoTransfer)
    }
}
