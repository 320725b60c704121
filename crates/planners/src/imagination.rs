//! The model's imagination for one MCTS decision: each state's valid moves, computed once.

use std::collections::HashMap;

use mead_abstraction::{AbstractState, Behaviour, SuccessModel};

use crate::{Candidates, VisitCounts, intrinsic_reward};

/// A valid edge of the imagined graph: f(X, b) > valid_edge, and Δ(X, b) ≠ X.
#[derive(Clone, Debug)]
pub(crate) struct Move {
    /// b.
    pub behaviour: Behaviour,
    /// Δ(X, b): the state b leads to when it succeeds.
    pub next: AbstractState,
    /// f(X, b).
    pub prob: f64,
    /// r_intr(X, b) from the real counts (constant during the search).
    pub reward: f64,
}

/// The valid moves of every state met during one decision, one model call per state.
pub(crate) struct Imagination<'a, M, C, N> {
    model: &'a M,
    candidates: &'a C,
    counts: &'a N,
    valid_edge: f64,
    epsilon: f64,
    total: u64,
    /// Lookup only: ids are handed out in first-met order, nothing iterates the map.
    ids: HashMap<AbstractState, usize>,
    moves: Vec<Vec<Move>>,
    probs: Vec<f64>,
}

impl<'a, M, C, N> Imagination<'a, M, C, N>
where
    M: SuccessModel,
    C: Candidates,
    N: VisitCounts,
{
    /// An empty imagination over `model`, reading rewards from `counts`.
    pub fn new(
        model: &'a M,
        candidates: &'a C,
        counts: &'a N,
        valid_edge: f64,
        epsilon: f64,
    ) -> Self {
        Self {
            model,
            candidates,
            counts,
            valid_edge,
            epsilon,
            total: counts.total(),
            ids: HashMap::new(),
            moves: Vec::new(),
            probs: Vec::new(),
        }
    }

    /// The id of `state`'s moves, asking the candidates and the model on first sight only.
    pub fn expand(&mut self, state: &AbstractState) -> usize {
        match self.ids.get(state) {
            Some(&id) => id,
            None => {
                let behaviours = self.candidates.candidates(state);
                self.expand_with(state, &behaviours)
            }
        }
    }

    /// As [`Self::expand`], with `state`'s candidates already at hand.
    pub fn expand_with(&mut self, state: &AbstractState, behaviours: &[Behaviour]) -> usize {
        if let Some(&id) = self.ids.get(state) {
            return id;
        }
        self.model.success_probs(state, behaviours, &mut self.probs);
        let mut moves = Vec::new();
        let valid = behaviours
            .iter()
            .zip(&self.probs)
            .filter(|&(_, &prob)| prob > self.valid_edge);
        for (behaviour, &prob) in valid {
            let Some(next) = state.apply(behaviour).filter(|next| next != state) else {
                continue;
            };
            let visits = self.counts.visits(state, behaviour);
            moves.push(Move {
                behaviour: *behaviour,
                next,
                prob,
                reward: intrinsic_reward(visits, self.total, self.epsilon),
            });
        }
        let id = self.moves.len();
        self.moves.push(moves);
        self.ids.insert(state.clone(), id);
        id
    }

    /// The moves with this id, in candidate order.
    pub fn moves(&self, id: usize) -> &[Move] {
        &self.moves[id]
    }
}
