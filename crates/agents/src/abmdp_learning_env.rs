//! [`AbMdpLearningEnv`]: the Ab-MDP as a [`LearningEnv`] for the baselines that learn on it
//! directly (PPO, Dreamer), with the counts of their count-based training reward. It wraps an
//! Ab-MDP ([`AbstractEnv`]) as a [`LearningEnv`]:
//!
//! - **observation**: the items of [`AbstractEnv::state`] in its (sorted) order, as `max_items`
//!   slots of `identity embedding ‖ attribute one-hot ‖ presence flag`; slots past the state's
//!   items are zeros (presence 0). A state with more than `max_items` items is an error naming
//!   the limit.
//! - **action**: `slot × num_attributes + attribute`, the behaviour "give the slot's item this
//!   attribute", legal exactly when `Behaviour::new(item, attribute)` is one of
//!   [`AbstractEnv::candidates`] (candidates that change more than one item have no action).
//! - **reward**: the environment's extrinsic reward ([`AbstractStep::reward`]); the episode
//!   ends when the low-level episode does (terminated or truncated, as the low level says).

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex, MutexGuard};

use mead_abstraction::embedding::{HashedTextEmbedder, IdentityEmbedder};
use mead_abstraction::rng::component_rng;
use mead_abstraction::{
    AbMdpError, AbstractEnv, AbstractState, AbstractStep, Attribute, Behaviour, EnvError, Identity,
    Item,
};
use mead_low_level::{LearningEnv, Outcome};
use mead_planners::intrinsic_reward;
use rand_chacha::rand_core::Rng as _;

use crate::AgentError;

/// An Ab-MDP ([`AbstractEnv`]) as a [`LearningEnv`], counting the frames, transitions and
/// episodes it runs: the observation is the state's items as `max_items` slots of identity
/// embedding ‖ attribute one-hot ‖ presence flag, an action is (slot, new attribute), legal
/// exactly when it names a candidate behaviour, and the reward is the environment's.
pub struct AbMdpLearningEnv<A> {
    abmdp: A,
    embedder: Arc<dyn IdentityEmbedder>,
    /// Identity embeddings, computed once per identity from the map's description.
    embeddings: BTreeMap<Identity, Vec<f32>>,
    max_items: usize,
    /// The config key that sets `max_items`, for the error when a state has more items.
    slots_key: &'static str,
    num_attributes: usize,
    frames: u64,
    transitions: u64,
    episodes: u64,
    /// (identity, attribute, new attribute) of every behaviour seen to succeed.
    discovered: BTreeSet<(Identity, Attribute, Attribute)>,
    last: Option<AbstractStep>,
    /// The count-based exploration reward's counts, when the training reward is that alone.
    counts: Option<Arc<Mutex<ExplorationCounts>>>,
}

fn env_error(e: AbMdpError) -> EnvError {
    match e {
        AbMdpError::Env(e) => e,
        other => EnvError::Backend {
            context: "the Ab-MDP refused the baseline's call".into(),
            source: Box::new(other),
        },
    }
}

fn baseline_error(context: String, reason: String) -> EnvError {
    EnvError::Backend {
        context,
        source: reason.into(),
    }
}

/// The counts of the count-based exploration reward (paper Eq. 4), shared by a baseline's
/// training copies: N(X, b) and T over every abstract step they took.
#[derive(Clone, Debug)]
pub struct ExplorationCounts {
    visits: BTreeMap<(AbstractState, Behaviour), u64>,
    total: u64,
    epsilon: f64,
}

impl ExplorationCounts {
    /// No steps yet; ε as in r(X, b) = √(T / (N(X, b) + εT)).
    pub fn new(epsilon: f64) -> Self {
        Self {
            visits: BTreeMap::new(),
            total: 0,
            epsilon,
        }
    }

    /// The reward of executing `behaviour` from `state` on the counts so far, then counts
    /// the step.
    pub fn reward(&mut self, state: &AbstractState, behaviour: &Behaviour) -> f64 {
        let n = self.visits.entry((state.clone(), *behaviour)).or_insert(0);
        let r = intrinsic_reward(*n, self.total, self.epsilon);
        *n += 1;
        self.total += 1;
        r
    }

    /// T: the abstract steps counted.
    pub fn total(&self) -> u64 {
        self.total
    }
}

/// The counts, even if another copy panicked while holding them (they stay consistent: a
/// step is counted in one call).
fn lock(counts: &Mutex<ExplorationCounts>) -> MutexGuard<'_, ExplorationCounts> {
    counts
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl<A: AbstractEnv> AbMdpLearningEnv<A> {
    /// Wraps `abmdp`, embedding identities with `embedder`, for states of at most `max_items`
    /// items (the config key `slots_key` sets it; a larger state's error names it).
    pub fn new(
        abmdp: A,
        embedder: Arc<dyn IdentityEmbedder>,
        max_items: usize,
        slots_key: &'static str,
    ) -> Result<Self, AgentError> {
        let num_attributes = abmdp.attributes().len();
        if max_items == 0 || num_attributes == 0 || embedder.dim() == 0 {
            return Err(AgentError::Config(format!(
                "a baseline on the Ab-MDP needs max_items, attributes and an embedding width ≥ 1 (got {max_items}, {num_attributes}, {})",
                embedder.dim()
            )));
        }
        Ok(Self {
            abmdp,
            embedder,
            embeddings: BTreeMap::new(),
            max_items,
            slots_key,
            num_attributes,
            frames: 0,
            transitions: 0,
            episodes: 0,
            discovered: BTreeSet::new(),
            last: None,
            counts: None,
        })
    }

    /// Rewards each step with the count-based exploration reward on `counts` (shared with
    /// the other training copies) instead of the environment's, which is then never read.
    pub fn with_count_reward(mut self, counts: Arc<Mutex<ExplorationCounts>>) -> Self {
        self.counts = Some(counts);
        self
    }

    /// The width of one item slot: identity embedding, attribute one-hot, presence flag.
    pub fn item_dim(&self) -> usize {
        self.embedder.dim() + self.num_attributes + 1
    }

    /// The attributes of the object map (the choices per slot).
    pub fn num_attributes(&self) -> usize {
        self.num_attributes
    }

    /// Primitive steps taken so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Abstract transitions taken so far.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// Episodes started so far.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// The valid transitions (identity, attribute, new attribute) seen to succeed.
    pub fn discovered(&self) -> &BTreeSet<(Identity, Attribute, Attribute)> {
        &self.discovered
    }

    /// The abstract step of the last [`step`](LearningEnv::step), if any since the last reset.
    pub fn last_step(&self) -> Option<&AbstractStep> {
        self.last.as_ref()
    }

    /// The wrapped Ab-MDP.
    pub fn abmdp(&self) -> &A {
        &self.abmdp
    }

    /// The behaviour an action names in the current state, if it is legal.
    pub(crate) fn behaviour(&self, action: usize) -> Option<Behaviour> {
        let (slot, attribute) = (action / self.num_attributes, action % self.num_attributes);
        let item = *self.abmdp.state().items().get(slot)?;
        let b = Behaviour::new(item, Attribute(u8::try_from(attribute).ok()?));
        self.abmdp.candidates().contains(&b).then_some(b)
    }

    /// Writes the current state's observation and action mask; with `need_action`, refuses a
    /// state that allows no action.
    fn observe(
        &mut self,
        obs: &mut [f32],
        mask: &mut [bool],
        need_action: bool,
    ) -> Result<(), EnvError> {
        let items: Vec<Item> = self.abmdp.state().items().to_vec();
        if items.len() > self.max_items {
            return Err(baseline_error(
                format!(
                    "the baseline's observation holds at most {} items (`{}`)",
                    self.max_items, self.slots_key
                ),
                format!(
                    "the state {} has {} items; raise {}",
                    self.abmdp.state(),
                    items.len(),
                    self.slots_key
                ),
            ));
        }
        let candidates: BTreeSet<Behaviour> = self.abmdp.candidates().into_iter().collect();
        let (width, emb, a) = (self.item_dim(), self.embedder.dim(), self.num_attributes);
        obs.fill(0.0);
        mask.fill(false);
        for (slot, item) in items.iter().enumerate() {
            if !self.embeddings.contains_key(&item.identity) {
                let description = self.abmdp.describe(item.identity);
                self.embeddings
                    .insert(item.identity, self.embedder.embed(&description));
            }
            let row = &mut obs[slot * width..(slot + 1) * width];
            row[..emb].copy_from_slice(&self.embeddings[&item.identity]);
            row[emb + usize::from(item.attribute.0)] = 1.0;
            row[width - 1] = 1.0;
            for (choice, legal) in mask[slot * a..(slot + 1) * a].iter_mut().enumerate() {
                let to = Attribute(u8::try_from(choice).expect("at most 256 attributes"));
                *legal = candidates.contains(&Behaviour::new(*item, to));
            }
        }
        if need_action && !mask.contains(&true) {
            return Err(baseline_error(
                "a baseline on the Ab-MDP needs a single-item candidate behaviour".into(),
                format!("the state {} offers none", self.abmdp.state()),
            ));
        }
        Ok(())
    }
}

impl<A: AbstractEnv> LearningEnv for AbMdpLearningEnv<A> {
    fn obs_dim(&self) -> usize {
        self.max_items * self.item_dim()
    }

    fn num_actions(&self) -> usize {
        self.max_items * self.num_attributes
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.abmdp.reset(seed).map_err(env_error)?;
        self.episodes += 1;
        self.last = None;
        self.observe(obs, mask, true)
    }

    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let Some(b) = self.behaviour(action) else {
            return Err(baseline_error(
                "the baseline chose a masked action".into(),
                format!(
                    "action {action} is not a candidate in {}",
                    self.abmdp.state()
                ),
            ));
        };
        let reward = self
            .counts
            .as_ref()
            .map(|c| lock(c).reward(self.abmdp.state(), &b));
        let out = self.abmdp.step(&b).map_err(env_error)?;
        self.frames += u64::from(out.frames);
        self.transitions += 1;
        if out.success {
            self.discovered
                .insert((b.item.identity, b.item.attribute, b.to));
        }
        let outcome = Outcome {
            reward: reward.unwrap_or(out.reward) as f32,
            terminated: out.terminated,
            truncated: out.truncated,
        };
        self.last = Some(out);
        self.observe(obs, mask, !outcome.done())?;
        Ok(outcome)
    }
}

/// The behaviour seeds of a learning baseline's Ab-MDPs, from the stream `component` of
/// `seed`: the evaluation Ab-MDP's, then one per training copy.
pub(crate) fn baseline_seeds(seed: u64, component: &str, copies: usize) -> Vec<u64> {
    let mut seeds = component_rng(seed, component);
    (0..=copies).map(|_| seeds.next_u64()).collect()
}

/// The identity embedding of the baselines: the hashed text embedding of the item's
/// description, `dim` wide, its last word weighted `head_weight`.
pub(crate) fn baseline_embedder(dim: usize, head_weight: f64) -> Arc<dyn IdentityEmbedder> {
    Arc::new(HashedTextEmbedder::new(dim).with_head_weight(head_weight))
}
