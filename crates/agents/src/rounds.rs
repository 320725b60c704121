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

    /// Saves what the agent learned into sub-folders of the run folder `dir`.
    fn save(&self, dir: &Path) -> Result<(), AgentError>;

    /// Takes back what an earlier [`save`](Self::save) into `dir` holds.
    fn load(&mut self, dir: &Path) -> Result<(), AgentError>;
}
