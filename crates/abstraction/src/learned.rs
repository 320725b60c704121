//! Behaviours whose low-level policies are one learned, goal-conditioned π(s, b) (paper
//! §4.4), over any environment family: [`BehaviourPolicy`] is the policy (a learning
//! library implements it), [`LearnedBehaviours`] the [`Behaviours`] set that acts with it.

use std::sync::Arc;

use thiserror::Error;

use crate::rng::{ComponentRng, component_rng};
use crate::{AbstractState, Behaviour, Behaviours, PolicyInput, single_item_behaviours};

/// A trained goal-conditioned policy π(s, b) over encoded observations: every action is
/// legal, and an action is chosen from the encoding of (s, b) alone.
pub trait BehaviourPolicy {
    /// The length of the encodings it reads.
    fn input_dim(&self) -> usize;

    /// The number of primitive actions it chooses among.
    fn num_actions(&self) -> usize;

    /// The action for `input` (`input_dim()` long): the most probable one when `greedy`,
    /// else one sampled with `rng`.
    fn act(&self, input: &[f32], greedy: bool, rng: &mut ComponentRng) -> usize;
}

/// A policy that does not fit the input or the environment it is asked to act in.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("the behaviour policy reads {expected} {what} but this task has {found}")]
pub struct PolicyShapeError {
    /// What does not match ("inputs" or "actions").
    pub what: &'static str,
    /// The policy's value.
    pub expected: usize,
    /// The task's value.
    pub found: usize,
}

/// Behaviours acting with one learned π(s, b): they implement [`Behaviours`], so an Ab-MDP,
/// and MEAD on it, runs on them as on scripted ones.
///
/// The candidates are the paper's single-item set. [`act`](Behaviours::act) encodes the
/// observation and the behaviour with the [`PolicyInput`] and takes the policy's most
/// probable action (`greedy`), or samples one from its own ChaCha stream.
pub struct LearnedBehaviours<P> {
    policy: Arc<dyn BehaviourPolicy>,
    input: Arc<P>,
    num_attributes: usize,
    greedy: bool,
    rng: ComponentRng,
    obs: Vec<f32>,
}

impl<P> LearnedBehaviours<P> {
    /// Behaviours acting with `policy` on `input`'s encoding; `num_attributes` sizes the
    /// candidate set, `greedy` picks the most probable action (else one is sampled with a
    /// stream seeded from `seed`). The policy's shape must match the input and `num_actions`.
    pub fn new<O>(
        policy: Arc<dyn BehaviourPolicy>,
        input: Arc<P>,
        num_actions: usize,
        num_attributes: usize,
        greedy: bool,
        seed: u64,
    ) -> Result<Self, PolicyShapeError>
    where
        P: PolicyInput<O>,
    {
        let check = |what, expected, found| {
            if expected == found {
                Ok(())
            } else {
                Err(PolicyShapeError {
                    what,
                    expected,
                    found,
                })
            }
        };
        check("inputs", policy.input_dim(), input.dim())?;
        check("actions", policy.num_actions(), num_actions)?;
        Ok(Self {
            obs: vec![0.0; input.dim()],
            policy,
            input,
            num_attributes,
            greedy,
            rng: component_rng(seed, "low-level/learned-behaviours"),
        })
    }
}

impl<O, P: PolicyInput<O>> Behaviours<O> for LearnedBehaviours<P> {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        single_item_behaviours(state, self.num_attributes)
    }

    fn act(&mut self, behaviour: &Behaviour, _state: &AbstractState, obs: &O) -> usize {
        self.input.encode(obs, behaviour, &mut self.obs);
        self.policy.act(&self.obs, self.greedy, &mut self.rng)
    }
}
