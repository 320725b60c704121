//! Exploration strategies: count-based MCTS in the model's imagination (MEAD), uniformly
//! random behaviours (the paper's ablation), or a scripted expert with noise (data
//! collection for the generative-vs-discriminative protocol).

use mead_abstraction::rng::{ComponentRng, below, component_rng, unit};
use mead_abstraction::{AbstractExpert, AbstractState, Behaviour, SuccessModel, TransitionStats};
use mead_planners::{Candidates, Mcts, MctsConfig};

/// Which exploration strategy an agent uses.
#[derive(Clone, Debug)]
pub enum ExplorerKind {
    /// Count-based MCTS (paper §3.2).
    Mcts(MctsConfig),
    /// A uniformly random candidate behaviour.
    Random,
    /// The task's scripted abstract expert, with probability `noise` of a uniformly random
    /// candidate instead (and wherever the expert has nothing to do).
    Expert {
        /// The probability of a random candidate.
        noise: f64,
    },
}

/// A running exploration strategy.
#[derive(Debug)]
pub enum Explorer {
    /// Count-based MCTS.
    Mcts(Mcts),
    /// Uniformly random behaviours.
    Random(ComponentRng),
    /// The expert with noise.
    Expert {
        /// The random choices.
        rng: ComponentRng,
        /// The probability of a random candidate.
        noise: f64,
    },
}

impl Explorer {
    /// The strategy of `kind`, seeded from `seed`.
    pub fn new(kind: &ExplorerKind, seed: u64) -> Self {
        match kind {
            ExplorerKind::Mcts(config) => Explorer::Mcts(Mcts::new(config.clone(), seed)),
            ExplorerKind::Random => Explorer::Random(component_rng(seed, "random-explorer")),
            ExplorerKind::Expert { noise } => Explorer::Expert {
                rng: component_rng(seed, "expert-explorer"),
                noise: *noise,
            },
        }
    }

    /// The strategy's random stream (for a checkpoint).
    pub fn rng(&self) -> &ComponentRng {
        match self {
            Explorer::Mcts(mcts) => mcts.rng(),
            Explorer::Random(rng) | Explorer::Expert { rng, .. } => rng,
        }
    }

    /// Replaces the strategy's random stream (restoring a checkpoint).
    pub fn set_rng(&mut self, new: ComponentRng) {
        match self {
            Explorer::Mcts(mcts) => mcts.set_rng(new),
            Explorer::Random(rng) | Explorer::Expert { rng, .. } => *rng = new,
        }
    }

    /// The behaviour to explore from `state`; `None` when there are no candidates. `expert`
    /// is the task's abstract expert, if it has one.
    pub fn choose(
        &mut self,
        model: &dyn SuccessModel,
        candidates: &impl Candidates,
        counts: &TransitionStats,
        state: &AbstractState,
        expert: Option<AbstractExpert>,
    ) -> Option<Behaviour> {
        let random = |rng: &mut ComponentRng| {
            let all = candidates.candidates(state);
            (!all.is_empty()).then(|| all[below(rng, all.len() as u32) as usize])
        };
        match self {
            Explorer::Mcts(mcts) => mcts.choose(&model, candidates, counts, state),
            Explorer::Random(rng) => random(rng),
            Explorer::Expert { rng, noise } => {
                let explore = unit(rng) < *noise;
                match expert.and_then(|e| e(state)) {
                    Some(b) if !explore => Some(b),
                    _ => random(rng),
                }
            }
        }
    }
}
