//! Behaviour learning (paper §4.4, App. "Learning Low Level Policies"): one goal-conditioned
//! policy π(s, b) trained by PPO on the reward of the abstract transition, and the behaviour
//! set that acts with it.

use std::collections::{BTreeMap, BTreeSet};

use mead_abstraction::rng::{ComponentRng, below, component_rng, unit};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, EnvError, Goal, ObservedEnv, single_item_behaviours,
};

use crate::{LearningEnv, Outcome};

/// The reward of an attempt whose abstract transition succeeded.
pub const SUCCESS_REWARD: f32 = 1.0;
/// The reward of an attempt whose abstract transition failed.
pub const FAILURE_REWARD: f32 = -1.0;

/// Attempts and successes of behaviours, per (attribute, new attribute) kind.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AttemptTally {
    /// `(from, to) → (attempts, successes)`, in attribute order.
    pub kinds: BTreeMap<(Attribute, Attribute), (u64, u64)>,
}

impl AttemptTally {
    /// Counts one attempt of `behaviour`.
    pub fn record(&mut self, behaviour: &Behaviour, success: bool) {
        let entry = self
            .kinds
            .entry((behaviour.item.attribute, behaviour.to))
            .or_default();
        entry.0 += 1;
        entry.1 += u64::from(success);
    }

    /// Adds `other`'s counts to these.
    pub fn add(&mut self, other: &AttemptTally) {
        for (kind, (n, s)) in &other.kinds {
            let entry = self.kinds.entry(*kind).or_default();
            entry.0 += n;
            entry.1 += s;
        }
    }

    /// The counts gained since `earlier` (a tally this one grew from).
    pub fn since(&self, earlier: &AttemptTally) -> AttemptTally {
        let kinds = self
            .kinds
            .iter()
            .map(|(kind, &(n, s))| {
                let (n0, s0) = earlier.kinds.get(kind).copied().unwrap_or_default();
                (*kind, (n - n0, s - s0))
            })
            .filter(|(_, (n, _))| *n > 0)
            .collect();
        AttemptTally { kinds }
    }

    /// All attempts and all successes.
    pub fn total(&self) -> (u64, u64) {
        self.kinds
            .values()
            .fold((0, 0), |(n, s), &(a, b)| (n + a, s + b))
    }
}

/// The environment a behaviour policy learns in: a low-level environment seen through an
/// object map ([`ObservedEnv`], of any family), where each policy episode is one **attempt**
/// of one behaviour.
///
/// [`reset`](LearningEnv::reset) proposes a behaviour b among the single-item candidates of
/// the current abstract state X (the paper's 𝓑: every distinct item with every other
/// attribute), or, after a success and with the [follow-through](Self::with_follow_through)
/// probability, among the candidates of the item that success changed. The pick is uniform,
/// or [weighted by success so far](Self::with_success_weighting).
/// [`step`](LearningEnv::step) takes the policy's primitive action; once an abstract
/// transition happens (X changed, or `k` steps passed unchanged, or the low-level
/// episode ended: the max-k Ab-MDP's rule), the attempt ends, terminated, with reward
/// [`SUCCESS_REWARD`] if the new state holds b's item with its new attribute and
/// [`FAILURE_REWARD`] otherwise (less the [ending penalty](Self::with_ending_penalty)
/// when the failure ended the low-level episode in a state where the task's goal holds);
/// every other step pays 0. Nothing here reads the environment's reward: every signal comes
/// from the abstract states, the behaviour and whether the low-level episode ended.
///
/// The low-level episode runs on across attempts: a reset starts a new low-level episode
/// (from its seed) only once the last one ended, so later attempts start from the states that
/// earlier ones reached (the wand picked up, the hero levitating). Each reset's seed also
/// draws its proposal, so a run is deterministic.
///
/// Observations are [`ObservedEnv::encode`] of the low-level observation and b; every action
/// is legal.
pub struct BehaviourLearningEnv<O> {
    env: O,
    k: u32,
    num_attributes: usize,
    follow_through: f64,
    uniform_share: f64,
    possible_rate: f64,
    ending_penalty: f32,
    /// The abstract states whose reaching, at the end of an episode, the penalty pays for.
    ending_goal: Goal,
    /// Primitive steps before the ending penalty applies.
    penalty_after: u64,
    /// Primitive steps taken.
    steps: u64,
    /// Attempts and successes per (identity group, attribute, new attribute).
    outcomes: BTreeMap<(u32, Attribute, Attribute), (u64, u64)>,
    live: bool,
    behaviour: Option<Behaviour>,
    before: AbstractState,
    unchanged: u32,
    /// The item the last attempt changed successfully, as it is now.
    changed: Option<mead_abstraction::Item>,
}

impl<O: ObservedEnv> BehaviourLearningEnv<O> {
    /// Learns in `env`; `k` is the max-k Ab-MDP's unchanged-steps limit.
    ///
    /// # Panics
    ///
    /// If `k` is 0 (an abstract transition needs a primitive step).
    pub fn new(env: O, k: u32) -> Self {
        assert!(k > 0, "k must be at least 1");
        let num_attributes = env.attributes().len();
        Self {
            env,
            k,
            num_attributes,
            follow_through: 0.0,
            uniform_share: 1.0,
            possible_rate: 0.05,
            ending_penalty: 0.0,
            ending_goal: Goal::Any(Vec::new()),
            penalty_after: 0,
            steps: 0,
            outcomes: BTreeMap::new(),
            live: false,
            behaviour: None,
            before: AbstractState::default(),
            unchanged: 0,
            changed: None,
        }
    }

    /// With probability `p`, a reset after a successful attempt proposes a behaviour of the
    /// item that attempt changed (uniformly among its candidates), as a plan would go on with
    /// it; otherwise, and always with the default `p = 0`, the proposal is uniform over every
    /// candidate. `p` is clamped to [0, 1].
    pub fn with_follow_through(mut self, p: f64) -> Self {
        self.follow_through = p.clamp(0.0, 1.0);
        self
    }

    /// Weighs proposals by whether their kind can succeed: a share `uniform_share` of the
    /// picks stays uniform over the candidates. The rest first draw an identity group
    /// ([`ObservedEnv::identity_group`]) uniformly among the candidates' groups, so that
    /// items with many candidates (MiniHack's five starting inventory items) do not crowd
    /// out the others, and then one of the group's candidates with weight
    /// min(1, m / `possible_rate`), where m = (s + 1) / (n + 2) is the mean success,
    /// under a uniform prior, of this copy's n earlier attempts (s successes) with the same
    /// identity group, attribute and new attribute.
    ///
    /// Kinds that succeed at least `possible_rate` of the time are proposed alike, however
    /// well they are learned (weighing by the success itself starves the behaviours that
    /// start out rare, like a pickup, in favour of trivial ones, like stepping off an item),
    /// and impossible kinds, most of 𝓑, fade from the proposals as their failures mount. The
    /// default, `uniform_share = 1`, is uniform; both values are clamped to [0, 1]
    /// (`possible_rate` to at least 10⁻⁶).
    pub fn with_success_weighting(mut self, uniform_share: f64, possible_rate: f64) -> Self {
        self.uniform_share = uniform_share.clamp(0.0, 1.0);
        self.possible_rate = possible_rate.clamp(1e-6, 1.0);
        self
    }

    /// Once this environment has taken `after` primitive steps, a failed attempt whose step
    /// ended the low-level episode in an abstract state where `goal` holds (the task's goal,
    /// set off by accident) pays [`FAILURE_REWARD`] − `penalty` instead of
    /// [`FAILURE_REWARD`]; every other failure, a death or the time limit included, pays
    /// [`FAILURE_REWARD`]. The goal is the task's predicate on abstract states (the one MEAD
    /// plans to), not its reward, so behaviour learning stays reward-free.
    ///
    /// The paper's reward (the default, `penalty = 0`) pays every failure alike, so a policy
    /// asked for an impossible behaviour is free to set off a possible one that ends the
    /// episode: in MiniHack it quaffs the held potion, so the states that hold it are left
    /// after about one attempt, where the paper's world model assumes that a failed
    /// behaviour leaves X unchanged (§3.1) and exploration needs the agent to stay there to
    /// try the right behaviour. Two broader penalties failed in our runs: on every failure
    /// that changed X, the policy collapsed to doing nothing, as while successes are rare
    /// almost every attempt changes something; on every failure that ended the episode, it
    /// never learned to zap the wand, as early zaps mostly kill the hero. Where the skill
    /// that ends the episode is itself hard to find (the zap), `after` lets the policy learn
    /// it on the paper's reward first. `penalty` is clamped to at least 0.
    pub fn with_ending_penalty(mut self, penalty: f32, after: u64, goal: Goal) -> Self {
        self.ending_penalty = penalty.max(0.0);
        self.penalty_after = after;
        self.ending_goal = goal;
        self
    }

    /// Every attempt finished so far, by kind (the per-group counts, summed over groups).
    pub fn tally(&self) -> AttemptTally {
        let mut tally = AttemptTally::default();
        for (&(_, from, to), &(n, s)) in &self.outcomes {
            let entry = tally.kinds.entry((from, to)).or_default();
            entry.0 += n;
            entry.1 += s;
        }
        tally
    }

    /// The behaviour being attempted (`None` before the first reset).
    pub fn behaviour(&self) -> Option<&Behaviour> {
        self.behaviour.as_ref()
    }

    /// The pooling key of `behaviour`'s attempts.
    fn outcome_key(&self, behaviour: &Behaviour) -> (u32, Attribute, Attribute) {
        (
            self.env.identity_group(behaviour.item.identity),
            behaviour.item.attribute,
            behaviour.to,
        )
    }

    /// One of `candidates` (not empty): uniform, or weighted by success so far.
    fn pick(&self, candidates: &[Behaviour], rng: &mut ComponentRng) -> Behaviour {
        if self.uniform_share < 1.0 && unit(rng) >= self.uniform_share {
            let weight = |b: &Behaviour| {
                let (n, s) = self
                    .outcomes
                    .get(&self.outcome_key(b))
                    .copied()
                    .unwrap_or_default();
                ((s as f64 + 1.0) / (n as f64 + 2.0) / self.possible_rate).min(1.0)
            };
            // First a group, uniformly among the candidates' groups; then one of its
            // candidates by weight.
            let groups: Vec<u32> = candidates
                .iter()
                .map(|b| self.env.identity_group(b.item.identity))
                .collect();
            let distinct: BTreeSet<u32> = groups.iter().copied().collect();
            let group = *distinct
                .iter()
                .nth(below(rng, distinct.len() as u32) as usize)
                .expect("candidates are not empty");
            let own: Vec<&Behaviour> = candidates
                .iter()
                .zip(&groups)
                .filter(|&(_, &g)| g == group)
                .map(|(b, _)| b)
                .collect();
            let weights: Vec<f64> = own.iter().map(|b| weight(b)).collect();
            let mut left = unit(rng) * weights.iter().sum::<f64>();
            for (b, w) in own.iter().zip(&weights) {
                if left < *w {
                    return **b;
                }
                left -= w;
            }
            return **own.last().expect("the group has candidates");
        }
        candidates[below(rng, candidates.len() as u32) as usize]
    }

    fn write_obs(&self, obs: &mut [f32], mask: &mut [bool]) {
        let b = self.behaviour.as_ref().expect("an attempt is running");
        self.env.encode(b, obs);
        mask.fill(true);
    }
}

impl<O: ObservedEnv> LearningEnv for BehaviourLearningEnv<O> {
    fn obs_dim(&self) -> usize {
        self.env.input_dim()
    }

    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        if !self.live {
            self.env.reset(seed)?;
            self.live = true;
        }
        let state = self.env.state();
        let mut candidates = single_item_behaviours(state, self.num_attributes);
        let mut rng: ComponentRng = component_rng(seed, "low-level/behaviour-proposal");
        if let Some(item) = self.changed.take()
            && unit(&mut rng) < self.follow_through
        {
            let own: Vec<Behaviour> = candidates
                .iter()
                .filter(|b| b.item == item)
                .copied()
                .collect();
            if !own.is_empty() {
                candidates = own;
            }
        }
        self.behaviour = Some(self.pick(&candidates, &mut rng));
        self.before = state.clone();
        self.unchanged = 0;
        self.write_obs(obs, mask);
        Ok(())
    }

    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let behaviour = self.behaviour.ok_or(EnvError::NotReset)?;
        let step = self.env.step(action)?;
        self.steps += 1;
        let done = step.done();
        let changed = *self.env.state() != self.before;
        if !changed {
            self.unchanged += 1;
        }
        self.write_obs(obs, mask);
        if !(done || changed || self.unchanged >= self.k) {
            return Ok(Outcome::default());
        }
        if done {
            self.live = false;
        }
        let success = behaviour.succeeded(&self.before, self.env.state());
        let ended = !success
            && done
            && self.steps > self.penalty_after
            && self.ending_goal.is_reached(self.env.state());
        self.changed = (success && !done)
            .then(|| mead_abstraction::Item::new(behaviour.item.identity, behaviour.to));
        let outcome = self
            .outcomes
            .entry(self.outcome_key(&behaviour))
            .or_default();
        outcome.0 += 1;
        outcome.1 += u64::from(success);
        Ok(Outcome {
            reward: if success {
                SUCCESS_REWARD
            } else if ended {
                FAILURE_REWARD - self.ending_penalty
            } else {
                FAILURE_REWARD
            },
            terminated: true,
            truncated: false,
        })
    }
}
