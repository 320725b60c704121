//! Either MiniHack: the lite port or the real game, behind one `Env`.

use mead_abstraction::{Env, EnvError, Step};

use super::lite::LiteEnv;
use super::nle::NleEnv;
use super::obs::{NleInfo, NleObs};
use super::task::Task;

/// A MiniHack task on the lite port or on the real game.
#[derive(Debug)]
pub enum MiniHackEnv {
    /// The pure-Rust port.
    Lite(Box<LiteEnv>),
    /// The real game through the bridge.
    Real(NleEnv),
}

impl MiniHackEnv {
    /// The task.
    pub fn task(&self) -> Task {
        match self {
            MiniHackEnv::Lite(e) => e.task(),
            MiniHackEnv::Real(e) => e.task(),
        }
    }
}

impl Env for MiniHackEnv {
    type Obs = NleObs;
    type Info = NleInfo;

    fn num_actions(&self) -> usize {
        match self {
            MiniHackEnv::Lite(e) => e.num_actions(),
            MiniHackEnv::Real(e) => e.num_actions(),
        }
    }

    fn reset(&mut self, seed: u64) -> Result<(&NleObs, NleInfo), EnvError> {
        match self {
            MiniHackEnv::Lite(e) => e.reset(seed),
            MiniHackEnv::Real(e) => e.reset(seed),
        }
    }

    fn step(&mut self, action: usize) -> Result<Step<'_, NleObs, NleInfo>, EnvError> {
        match self {
            MiniHackEnv::Lite(e) => e.step(action),
            MiniHackEnv::Real(e) => e.step(action),
        }
    }

    fn observation(&self) -> &NleObs {
        match self {
            MiniHackEnv::Lite(e) => e.observation(),
            MiniHackEnv::Real(e) => e.observation(),
        }
    }
}
