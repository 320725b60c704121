//! What a checkpoint of an agent holds besides its model: the environments' call logs (replayed
//! to bring a fresh Ab-MDP to the same place), and JSON files with clear errors.
//!
//! An Ab-MDP's behaviours keep random streams across episodes, and an exploration episode may
//! run across a round's end, so the environments cannot be rebuilt from a seed alone. Instead
//! every `reset` and `step` the agent makes is logged; restoring replays the log on freshly
//! built Ab-MDPs of the same task, which (the environments being deterministic) brings them
//! to exactly where the checkpointed ones were. Replaying costs primitive steps only, no fit.

use std::fs;
use std::ops::Deref;
use std::path::Path;

use mead_abstraction::{AbMdpError, AbstractEnv, AbstractState, AbstractStep, Behaviour};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::AgentError;

/// One call an agent made on an Ab-MDP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum EnvCall {
    /// `reset(seed)`.
    #[serde(rename = "r")]
    Reset(u64),
    /// `step` with the behaviour at this index of the state's candidates.
    #[serde(rename = "s")]
    Candidate(u32),
    /// `step` with a behaviour that is not among the candidates.
    #[serde(rename = "b")]
    Step(Behaviour),
}

/// An Ab-MDP whose `reset` and `step` calls are logged; everything else reads through.
#[derive(Debug)]
pub struct Logged<A> {
    env: A,
    calls: Vec<EnvCall>,
}

impl<A: AbstractEnv> Logged<A> {
    /// `env`, with an empty log.
    pub fn new(env: A) -> Self {
        Self {
            env,
            calls: Vec::new(),
        }
    }

    /// The calls made so far.
    pub fn calls(&self) -> &[EnvCall] {
        &self.calls
    }

    /// `reset(seed)`, logged.
    pub fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError> {
        self.calls.push(EnvCall::Reset(seed));
        self.env.reset(seed)
    }

    /// `step(behaviour)`, logged.
    pub fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError> {
        let call = match self.env.candidates().iter().position(|c| c == behaviour) {
            Some(i) => EnvCall::Candidate(i as u32),
            None => EnvCall::Step(*behaviour),
        };
        self.calls.push(call);
        self.env.step(behaviour)
    }

    /// Replays `calls` (a log of an Ab-MDP built the same way) on this fresh one, logging
    /// them again, and checks that it ends in `state`; `what` names the Ab-MDP in errors.
    pub fn replay(
        &mut self,
        calls: &[EnvCall],
        state: &AbstractState,
        what: &str,
    ) -> Result<(), AgentError> {
        let diverged = |at: usize, why: String| {
            AgentError::Checkpoint(format!(
                "replaying the {what} environment's {} calls: call {at} {why}; the environment \
                 is not the one the checkpoint was written with, or it is not deterministic",
                calls.len()
            ))
        };
        for (at, call) in calls.iter().enumerate() {
            let behaviour = match call {
                EnvCall::Reset(seed) => {
                    self.reset(*seed).map_err(|e| diverged(at, e.to_string()))?;
                    continue;
                }
                EnvCall::Candidate(i) => {
                    let candidates = self.env.candidates();
                    *candidates.get(*i as usize).ok_or_else(|| {
                        diverged(
                            at,
                            format!("asks for candidate {i} of {}", candidates.len()),
                        )
                    })?
                }
                EnvCall::Step(b) => *b,
            };
            self.step(&behaviour)
                .map_err(|e| diverged(at, e.to_string()))?;
        }
        if !calls.is_empty() && self.env.state() != state {
            return Err(diverged(
                calls.len(),
                format!("ends in {}, the checkpoint in {state}", self.env.state()),
            ));
        }
        Ok(())
    }
}

impl<A> Deref for Logged<A> {
    type Target = A;

    fn deref(&self) -> &A {
        &self.env
    }
}

/// Writes `value` as JSON into `path`.
pub(crate) fn write_json(path: &Path, value: &impl Serialize) -> Result<(), AgentError> {
    let json = serde_json::to_string(value)
        .map_err(|e| AgentError::Checkpoint(format!("{}: {e}", path.display())))?;
    fs::write(path, json)
        .map_err(|e| AgentError::Checkpoint(format!("cannot write {}: {e}", path.display())))
}

/// Reads the JSON file `path`.
pub(crate) fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, AgentError> {
    let json = fs::read_to_string(path)
        .map_err(|e| AgentError::Checkpoint(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&json)
        .map_err(|e| AgentError::Checkpoint(format!("{} is malformed: {e}", path.display())))
}
