//! [`RoundAgent`]: what the experiment runner drives, round by round, whatever the agent.

use mead_abstraction::{Behaviours, Env, ObjectMap};

use crate::{AgentError, Learner, MeadAgent, RoundReport};

/// An agent that learns in rounds, each ending with an evaluation (MEAD, the PPO baseline).
pub trait RoundAgent {
    /// Whether the frame budget is spent.
    fn finished(&self) -> bool;

    /// One round: learn from more frames, then evaluate.
    fn run_round(&mut self) -> Result<RoundReport, AgentError>;
}

impl<E, M, B, L> RoundAgent for MeadAgent<E, M, B, L>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
    L: Learner,
{
    fn finished(&self) -> bool {
        MeadAgent::finished(self)
    }

    fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        MeadAgent::run_round(self)
    }
}
