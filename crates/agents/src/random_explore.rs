//! The paper's random-exploration ablation: MEAD with uniformly random candidate behaviours
//! in place of MCTS (same data, fits and evaluation).

use crate::AgentKind;
use crate::explorer::ExplorerKind;
use crate::mead::{build_mead, explore_and_eval_seeds};

/// MEAD exploring with uniformly random behaviours.
pub(crate) const RANDOM_EXPLORE: AgentKind = AgentKind {
    name: "random_explore",
    about: "MEAD exploring with uniformly random behaviours (the paper's ablation)",
    behaviour_seeds: explore_and_eval_seeds,
    learns_from_reward: false,
    check: |_| Ok(()),
    build: |config, abmdps, goal, seed| {
        let agent = build_mead(config, ExplorerKind::Random, abmdps, goal, seed)?;
        Ok(Box::new(agent))
    },
};
