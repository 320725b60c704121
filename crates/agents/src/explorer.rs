//! Exploration strategies: count-based MCTS in the model's imagination (MEAD), or uniformly
//! random behaviours (the paper's ablation).

use mead_abstraction::rng::{ComponentRng, below, component_rng};
use mead_abstraction::{AbstractState, Behaviour, SuccessModel, TransitionStats};
use mead_planners::{Candidates, Mcts, MctsConfig};

/// Which exploration strategy an agent uses.
#[derive(Clone, Debug)]
pub enum ExplorerKind {
    /// Count-based MCTS (paper §3.2).
    Mcts(MctsConfig),
    /// A uniformly random candidate behaviour.
    Random,
}

/// A running exploration strategy.
#[derive(Debug)]
pub enum Explorer {
    /// Count-based MCTS.
    Mcts(Mcts),
    /// Uniformly random behaviours.
    Random(ComponentRng),
}

impl Explorer {
    /// The strategy of `kind`, seeded from `seed`.
    pub fn new(kind: &ExplorerKind, seed: u64) -> Self {
        match kind {
            ExplorerKind::Mcts(config) => Explorer::Mcts(Mcts::new(config.clone(), seed)),
            ExplorerKind::Random => Explorer::Random(component_rng(seed, "random-explorer")),
        }
    }

    /// The behaviour to explore from `state`; `None` when there are no candidates.
    pub fn choose(
        &mut self,
        model: &dyn SuccessModel,
        candidates: &impl Candidates,
        counts: &TransitionStats,
        state: &AbstractState,
    ) -> Option<Behaviour> {
        match self {
            Explorer::Mcts(mcts) => mcts.choose(&model, candidates, counts, state),
            Explorer::Random(rng) => {
                let all = candidates.candidates(state);
                (!all.is_empty()).then(|| all[below(rng, all.len() as u32) as usize])
            }
        }
    }
}
