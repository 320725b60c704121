//! The paper's model-free baseline (App. "Baseline Methods"): PPO on the Ab-MDP, with a
//! set-attention actor-critic over the abstract state.
//!
//! [`AbMdpLearningEnv`] wraps an Ab-MDP ([`AbstractEnv`]) as a [`LearningEnv`]:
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
//!
//! [`PpoAgent`] trains [`Ppo`] with [`Network::SetAttention`](mead_low_level::Network) on
//! `num_envs` such copies in rounds, as MEAD runs: train for `frames_per_round` primitive
//! steps (whole PPO updates, so a round ends on the update that crosses its budget), then play
//! `eval_episodes` fresh episodes on a separate evaluation Ab-MDP and report the same
//! [`RoundReport`] as MEAD.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::Arc;

use mead_abstraction::config::{check_count, check_positive};
use mead_abstraction::embedding::{HashedTextEmbedder, IdentityEmbedder};
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{
    AbMdpError, AbstractEnv, AbstractStep, Attribute, Behaviour, ConfigError, EnvError, Goal,
    Identity, Item,
};
use mead_low_level::{
    LearningEnv, Network, Outcome, Ppo, PpoConfig, PpoError, SetAttentionConfig, SyncVecEnv,
    TrainingSession,
};
use rand_chacha::rand_core::Rng as _;
use serde::{Deserialize, Serialize};

use crate::{
    AgentError, AgentKind, EvalEpisode, RoundAgent, RoundMetrics, RoundReport, RoundSeconds,
    TraceStep,
};

/// The folder of a run that holds the PPO baseline's trained learner.
pub const PPO_DIR: &str = "ppo";

/// The PPO baseline's settings (`[ppo]`); `Default` is this project's (the paper used
/// Sample Factory's APPO: 2 workers × 10 envs, rollout 128, Adam lr 1e-4, batch 4096).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoBaselineConfig {
    /// Environment copies trained on together, each its own Ab-MDP (16).
    pub num_envs: usize,
    /// Width of the identity embedding: the hashed text embedding of the item's description
    /// (32).
    pub identity_dim: usize,
    /// Weight of a description's last word in that embedding (3, as `[model]`'s).
    pub identity_head_weight: f64,
    /// Evaluate greedily (true) or by sampling the policy (false, the default: what PPO
    /// optimises and what the paper's training curves show).
    pub eval_greedy: bool,
    /// The learner; its network must be the set-attention encoder, whose `slots` are the
    /// observation's item slots (16: a state with more items stops the run with an error).
    pub learner: PpoConfig,
}

impl Default for PpoBaselineConfig {
    fn default() -> Self {
        Self {
            num_envs: 16,
            identity_dim: 32,
            identity_head_weight: 3.0,
            eval_greedy: false,
            learner: PpoConfig {
                learning_rate: 5e-4,
                network: Network::SetAttention(SetAttentionConfig::default()),
                ..PpoConfig::default()
            },
        }
    }
}

impl PpoBaselineConfig {
    /// Checks every field's range, and the learner's (keys under `learner.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("num_envs", self.num_envs as u64, 1, 1024)?;
        check_count("identity_dim", self.identity_dim as u64, 1, 8192)?;
        check_positive("identity_head_weight", self.identity_head_weight, 1e6)?;
        if !matches!(self.learner.network, Network::SetAttention(_)) {
            return Err(ConfigError::new(
                "learner.network",
                "must be `set_attention`: the baseline observes the state as a set of item slots",
            ));
        }
        match self.learner.validate_for(self.num_envs) {
            Ok(()) => Ok(()),
            Err(PpoError::InvalidConfig(e)) => Err(e.within("learner")),
            Err(e) => Err(ConfigError::new("num_envs", e.to_string())),
        }
    }

    /// The item slots of the observation.
    pub fn max_items(&self) -> usize {
        match &self.learner.network {
            Network::SetAttention(set) => set.slots,
            Network::Mlp => 0,
        }
    }
}

/// The PPO baseline on the Ab-MDP.
pub(crate) const PPO: AgentKind = AgentKind {
    name: "ppo",
    about: "the paper's model-free baseline, PPO on the Ab-MDP, `[ppo]`",
    behaviour_seeds: |config, seed| {
        // The evaluation Ab-MDP, then one per training copy.
        let mut seeds = component_rng(seed, "ppo-baseline/behaviour-seeds");
        (0..=config.ppo.num_envs)
            .map(|_| seeds.next_u64())
            .collect()
    },
    check: |_| Ok(()),
    build: |config, mut abmdps, _goal: &Goal, seed| {
        let eval = abmdps.remove(0);
        let p = &config.ppo;
        let agent_config = PpoAgentConfig {
            total_frames: config.agent.total_frames,
            frames_per_round: config.agent.frames_per_round,
            eval_episodes: config.agent.eval_episodes,
            eval_greedy: p.eval_greedy,
            max_items: p.max_items(),
            ppo: p.learner.clone(),
        };
        let embedder = Arc::new(
            HashedTextEmbedder::new(p.identity_dim).with_head_weight(p.identity_head_weight),
        );
        Ok(Box::new(PpoAgent::new(
            abmdps,
            eval,
            embedder,
            agent_config,
            seed,
        )?))
    },
};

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
    num_attributes: usize,
    frames: u64,
    transitions: u64,
    episodes: u64,
    /// (identity, attribute, new attribute) of every behaviour seen to succeed.
    discovered: BTreeSet<(Identity, Attribute, Attribute)>,
    last: Option<AbstractStep>,
}

fn env_error(e: AbMdpError) -> EnvError {
    match e {
        AbMdpError::Env(e) => e,
        other => EnvError::Backend {
            context: "the Ab-MDP refused the PPO baseline's call".into(),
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

impl<A: AbstractEnv> AbMdpLearningEnv<A> {
    /// Wraps `abmdp`, embedding identities with `embedder`, for states of at most `max_items`
    /// items.
    pub fn new(
        abmdp: A,
        embedder: Arc<dyn IdentityEmbedder>,
        max_items: usize,
    ) -> Result<Self, AgentError> {
        let num_attributes = abmdp.attributes().len();
        if max_items == 0 || num_attributes == 0 || embedder.dim() == 0 {
            return Err(AgentError::Config(format!(
                "the PPO baseline needs max_items, attributes and an embedding width ≥ 1 (got {max_items}, {num_attributes}, {})",
                embedder.dim()
            )));
        }
        Ok(Self {
            abmdp,
            embedder,
            embeddings: BTreeMap::new(),
            max_items,
            num_attributes,
            frames: 0,
            transitions: 0,
            episodes: 0,
            discovered: BTreeSet::new(),
            last: None,
        })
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
    fn behaviour(&self, action: usize) -> Option<Behaviour> {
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
                    "the PPO baseline's observation holds at most {} items (`ppo.learner.network.set_attention.slots`)",
                    self.max_items
                ),
                format!(
                    "the state {} has {} items; raise ppo.learner.network.set_attention.slots",
                    self.abmdp.state(),
                    items.len()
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
                "the PPO baseline needs a single-item candidate behaviour".into(),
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
                "the PPO baseline chose a masked action".into(),
                format!(
                    "action {action} is not a candidate in {}",
                    self.abmdp.state()
                ),
            ));
        };
        let out = self.abmdp.step(&b).map_err(env_error)?;
        self.frames += u64::from(out.frames);
        self.transitions += 1;
        if out.success {
            self.discovered
                .insert((b.item.identity, b.item.attribute, b.to));
        }
        let outcome = Outcome {
            reward: out.reward as f32,
            terminated: out.terminated,
            truncated: out.truncated,
        };
        self.last = Some(out);
        self.observe(obs, mask, !outcome.done())?;
        Ok(outcome)
    }
}

/// The PPO baseline's schedule and learner.
#[derive(Clone, Debug)]
pub struct PpoAgentConfig {
    /// Training frames in all (the x-axis of the paper's plots).
    pub total_frames: u64,
    /// Training frames between two evaluations (rounded up to whole PPO updates).
    pub frames_per_round: u64,
    /// Evaluation episodes per round.
    pub eval_episodes: usize,
    /// Evaluate with the most probable action (true) or by sampling the policy (false).
    pub eval_greedy: bool,
    /// Item slots of the observation; a state with more items is an error.
    pub max_items: usize,
    /// PPO's hyper-parameters; a set-attention network must have `slots == max_items`.
    pub ppo: PpoConfig,
}

/// PPO on the Ab-MDP, trained on `num_envs` copies and evaluated on a separate one.
pub struct PpoAgent<A> {
    ppo: Ppo,
    train: SyncVecEnv<AbMdpLearningEnv<A>>,
    session: TrainingSession,
    eval: AbMdpLearningEnv<A>,
    config: PpoAgentConfig,
    eval_seeds: ComponentRng,
    eval_actions: ComponentRng,
    eval_frames: u64,
    round: u32,
}

impl<A: AbstractEnv> PpoAgent<A> {
    /// An agent training on `train` (one Ab-MDP per PPO copy, at least one) and evaluating
    /// on `eval`, embedding identities with `embedder`; every random stream derives from
    /// `seed`.
    pub fn new(
        train: Vec<A>,
        eval: A,
        embedder: Arc<dyn IdentityEmbedder>,
        config: PpoAgentConfig,
        seed: u64,
    ) -> Result<Self, AgentError> {
        if config.frames_per_round == 0 || config.total_frames == 0 {
            return Err(AgentError::Config(
                "total_frames and frames_per_round must be positive".into(),
            ));
        }
        if train.is_empty() {
            return Err(AgentError::Config(
                "the PPO baseline needs at least one training environment".into(),
            ));
        }
        if let Network::SetAttention(set) = &config.ppo.network
            && set.slots != config.max_items
        {
            return Err(AgentError::Config(format!(
                "the set-attention network has {} slots but the observation {} items",
                set.slots, config.max_items
            )));
        }
        let wrap = |abmdp| AbMdpLearningEnv::new(abmdp, embedder.clone(), config.max_items);
        let envs = train.into_iter().map(wrap).collect::<Result<Vec<_>, _>>()?;
        let eval = wrap(eval)?;
        let mut train = SyncVecEnv::new(envs, seed);
        let ppo = Ppo::new(config.ppo.clone(), eval.obs_dim(), eval.num_actions(), seed)?;
        let session = ppo.start_training(&mut train)?;
        Ok(Self {
            ppo,
            train,
            session,
            eval,
            config,
            eval_seeds: component_rng(seed, "ppo-baseline/eval-episodes"),
            eval_actions: component_rng(seed, "ppo-baseline/eval-actions"),
            eval_frames: 0,
            round: 0,
        })
    }

    /// Training frames so far (all copies).
    pub fn frames(&self) -> u64 {
        self.train.envs().iter().map(AbMdpLearningEnv::frames).sum()
    }

    /// The learner.
    pub fn ppo(&self) -> &Ppo {
        &self.ppo
    }

    /// The evaluation environment (its object map names identities and attributes).
    pub fn eval_env(&self) -> &AbMdpLearningEnv<A> {
        &self.eval
    }

    /// One evaluation episode from `seed`, every abstract step recorded into `trace` if
    /// given.
    fn eval_episode(
        &mut self,
        seed: u64,
        mut trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<EvalEpisode, AgentError> {
        let (d, a) = (self.eval.obs_dim(), self.eval.num_actions());
        let (mut obs, mut mask) = (vec![0.0; d], vec![false; a]);
        self.eval
            .reset(seed, &mut obs, &mut mask)
            .map_err(AbMdpError::from)?;
        let mut ep = EvalEpisode::new(seed);
        loop {
            let action = if self.config.eval_greedy {
                self.ppo.greedy_actions(&obs, &mask)?[0]
            } else {
                self.ppo
                    .sample_actions(&obs, &mask, &mut self.eval_actions)?[0]
            };
            let state = self.eval.abmdp().state().clone();
            let behaviour = self.eval.behaviour(action);
            self.eval
                .step(action, &mut obs, &mut mask)
                .map_err(AbMdpError::from)?;
            let out = self.eval.last_step().expect("a step was taken");
            if let (Some(trace), Some(behaviour)) = (trace.as_deref_mut(), behaviour) {
                trace.push(TraceStep {
                    state,
                    plan: None,
                    behaviour,
                    outcome: out.clone(),
                });
            }
            ep.ret += out.reward;
            ep.frames += out.frames;
            ep.abstract_steps += 1;
            if out.done() {
                // As MEAD's evaluation: the environment paid its reward at the end.
                ep.success = out.reward > 0.5;
                return Ok(ep);
            }
        }
    }
}

impl<A: AbstractEnv> RoundAgent for PpoAgent<A> {
    fn finished(&self) -> bool {
        self.frames() >= self.config.total_frames
    }

    fn trace_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError> {
        let mut steps = Vec::new();
        self.eval_episode(seed, Some(&mut steps))?;
        Ok(steps)
    }

    fn eval_abmdp(&self) -> &dyn AbstractEnv {
        self.eval.abmdp()
    }

    /// Saves the trained learner into `dir/ppo/`.
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.ppo.save(dir.join(PPO_DIR))?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        let seed = self.ppo.seed();
        self.ppo = Ppo::load(dir.join(PPO_DIR), seed)?;
        Ok(())
    }

    /// Starts from the policy and value of a pre-training run's checkpoint (the paper's PPO
    /// transfer): the network is carried over; the optimizer, counters and environments stay
    /// fresh.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        if self.round > 0 {
            return Err(AgentError::Checkpoint(
                "a pre-trained checkpoint loads into a freshly built agent only".into(),
            ));
        }
        Ok(self.ppo.load_network(dir.join(PPO_DIR))?)
    }

    fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        let started = std::time::Instant::now();
        let episodes = self.evaluate()?;
        Ok(self.report(0, episodes, started, started))
    }

    /// One round: PPO updates until `frames_per_round` more frames (or the total) are
    /// trained on, then `eval_episodes` evaluation episodes.
    ///
    /// The metrics MEAD has and PPO has not are zero: `model_accuracy` (no world model),
    /// `fit_resets` and `pairs`; `fit_steps` counts the round's gradient steps (minibatches),
    /// `unique_transitions` the (identity, attribute, new attribute) triples seen to succeed
    /// in training, `transitions` the training abstract steps and `explore_episodes` the
    /// training episodes started. A lost episode is not recovered: `interrupted_episodes`
    /// stays 0 and an interruption ends the run.
    fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        self.round += 1;
        let target = (self.frames() + self.config.frames_per_round).min(self.config.total_frames);
        let mut fit_steps = 0u64;
        let started = std::time::Instant::now();
        while self.frames() < target {
            let stats = self.ppo.update(&mut self.train, &mut self.session)?;
            fit_steps += (stats.epochs * self.config.ppo.n_minibatches) as u64;
            tracing::debug!(
                update = stats.update,
                return_ = stats.mean_episode_return,
                entropy = stats.entropy,
                "PPO baseline update"
            );
        }
        let trained = std::time::Instant::now();
        let episodes = self.evaluate()?;
        Ok(self.report(fit_steps, episodes, started, trained))
    }
}

impl<A: AbstractEnv> PpoAgent<A> {
    /// The evaluation episodes of a round.
    fn evaluate(&mut self) -> Result<Vec<EvalEpisode>, AgentError> {
        let mut episodes = Vec::with_capacity(self.config.eval_episodes);
        for _ in 0..self.config.eval_episodes {
            let seed = self.eval_seeds.next_u64();
            let ep = self.eval_episode(seed, None)?;
            self.eval_frames += u64::from(ep.frames);
            episodes.push(ep);
        }
        Ok(episodes)
    }

    /// The report of the round now ending: `fit_steps` gradient steps, training from
    /// `started` to `trained`, then `episodes`.
    fn report(
        &self,
        fit_steps: u64,
        episodes: Vec<EvalEpisode>,
        started: std::time::Instant,
        trained: std::time::Instant,
    ) -> RoundReport {
        let n = episodes.len().max(1) as f64;
        let envs = self.train.envs();
        let discovered: BTreeSet<_> = envs.iter().flat_map(|e| e.discovered().iter()).collect();
        let metrics = RoundMetrics {
            round: self.round,
            frames: self.frames(),
            eval_frames: self.eval_frames,
            eval_success: episodes.iter().filter(|e| e.success).count() as f64 / n,
            eval_return: episodes.iter().map(|e| e.ret).sum::<f64>() / n,
            model_accuracy: 0.0,
            fit_steps,
            fit_resets: 0,
            unique_transitions: discovered.len(),
            pairs: 0,
            transitions: envs.iter().map(AbMdpLearningEnv::transitions).sum(),
            explore_episodes: envs.iter().map(AbMdpLearningEnv::episodes).sum(),
            interrupted_episodes: 0,
        };
        // PPO's rollouts and gradient steps interleave: the whole training counts as fitting.
        let seconds = RoundSeconds {
            explore: 0.0,
            fit: (trained - started).as_secs_f64(),
            evaluate: trained.elapsed().as_secs_f64(),
        };
        RoundReport {
            metrics,
            episodes,
            seconds,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EMB: usize = 4;

    fn wrap<A: AbstractEnv>(abmdp: A, max_items: usize) -> AbMdpLearningEnv<A> {
        AbMdpLearningEnv::new(abmdp, Arc::new(HashedTextEmbedder::new(EMB)), max_items).unwrap()
    }

    fn freeze_wand() -> Box<dyn AbstractEnv> {
        let task = mead_envs::lookup("minihack/freeze-wand").unwrap();
        task.build(&mead_envs::TaskOptions::new(1, 8)).unwrap()
    }

    #[test]
    fn the_observation_and_mask_encode_the_state_and_its_candidates() {
        let mut env = wrap(freeze_wand(), 16);
        let (w, a) = (env.item_dim(), env.num_attributes());
        assert_eq!((env.obs_dim(), env.num_actions()), (16 * w, 16 * a));
        let (mut obs, mut mask) = (vec![0.0; env.obs_dim()], vec![false; env.num_actions()]);
        env.reset(3, &mut obs, &mut mask).unwrap();
        let state = env.abmdp().state().clone();
        let candidates = env.abmdp().candidates();
        assert!(state.len() >= 2, "{state}");
        for slot in 0..16 {
            let row = &obs[slot * w..(slot + 1) * w];
            match state.items().get(slot) {
                Some(item) => {
                    assert_eq!(row[w - 1], 1.0);
                    let one_hot: Vec<f32> = row[EMB..EMB + a].to_vec();
                    let hot = usize::from(item.attribute.0);
                    assert!(
                        one_hot
                            .iter()
                            .enumerate()
                            .all(|(i, &x)| x == f32::from(i == hot))
                    );
                }
                None => assert!(row.iter().all(|&x| x == 0.0), "padding slot {slot}"),
            }
        }
        // The legal actions are exactly the candidates.
        let legal: BTreeSet<Behaviour> = (0..env.num_actions())
            .filter(|&i| mask[i])
            .map(|i| env.behaviour(i).expect("a legal action names a candidate"))
            .collect();
        assert_eq!(legal, candidates.iter().copied().collect());
        let masked = mask.iter().position(|&l| !l).unwrap();
        assert!(env.step(masked, &mut obs, &mut mask).is_err());
        let action = mask.iter().position(|&l| l).unwrap();
        let out = env.step(action, &mut obs, &mut mask).unwrap();
        let last = env.last_step().unwrap();
        assert_eq!(out.reward, last.reward as f32);
        assert_eq!(
            (env.frames(), env.transitions()),
            (u64::from(last.frames), 1)
        );
    }

    #[test]
    fn a_state_with_more_items_than_slots_is_an_error_naming_the_limit() {
        let mut env = wrap(freeze_wand(), 1);
        let (mut obs, mut mask) = (vec![0.0; env.obs_dim()], vec![false; env.num_actions()]);
        let err = env.reset(3, &mut obs, &mut mask).unwrap_err().to_string();
        assert!(err.contains("set_attention.slots"), "{err}");
    }
}
