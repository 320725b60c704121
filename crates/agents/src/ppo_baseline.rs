//! The paper's model-free baseline (App. "Baseline Methods"): PPO on the Ab-MDP, with a
//! set-attention actor-critic over the abstract state.
//!
//! The Ab-MDP is learned from through [`AbMdpLearningEnv`].
//!
//! [`PpoAgent`] trains [`Ppo`] with [`Network::SetAttention`](mead_low_level::Network) on
//! `num_envs` such copies in rounds, as MEAD runs: train for `frames_per_round` primitive
//! steps (whole PPO updates, so a round ends on the update that crosses its budget), then play
//! `eval_episodes` fresh episodes on a separate evaluation Ab-MDP and report the same
//! [`RoundReport`] as MEAD.

use std::path::Path;
use std::sync::Arc;

use mead_abstraction::config::{check_count, check_positive};
use mead_abstraction::embedding::IdentityEmbedder;
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{AbstractEnv, ConfigError, Goal};
use mead_low_level::{
    LearningEnv, Network, Ppo, PpoConfig, PpoError, SetAttentionConfig, SyncVecEnv, TrainingSession,
};
use rand_chacha::rand_core::Rng as _;
use serde::{Deserialize, Serialize};

use crate::abmdp_learning_env::{
    baseline_embedder, baseline_seeds, learning_report, play_episode, training_copies,
};
use crate::{
    AbMdpLearningEnv, AgentError, AgentKind, EvalEpisode, RoundAgent, RoundReport, TraceStep,
    TrainingReward,
};

/// The key of the observation's item slots, named when a state has more items.
const SLOTS_KEY: &str = "ppo.learner.network.set_attention.slots";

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
        baseline_seeds(seed, "ppo-baseline/behaviour-seeds", config.ppo.num_envs)
    },
    learns_from_reward: true,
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
            reward: config.agent.reward,
            count_epsilon: config.mcts.epsilon,
        };
        let embedder = baseline_embedder(p.identity_dim, p.identity_head_weight);
        Ok(Box::new(PpoAgent::new(
            abmdps,
            eval,
            embedder,
            agent_config,
            seed,
        )?))
    },
};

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
    /// The training reward: the environment's, or the count-based exploration reward alone.
    pub reward: TrainingReward,
    /// ε of the count-based reward.
    pub count_epsilon: f64,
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
        let slots = (config.max_items, SLOTS_KEY);
        let envs = training_copies(train, &embedder, slots, config.reward, config.count_epsilon)?;
        let eval = AbMdpLearningEnv::new(eval, embedder, config.max_items, SLOTS_KEY)?;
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
        trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<EvalEpisode, AgentError> {
        let (ppo, rng, greedy) = (&self.ppo, &mut self.eval_actions, self.config.eval_greedy);
        play_episode(&mut self.eval, seed, trace, |obs, mask, _| {
            Ok(if greedy {
                ppo.greedy_actions(obs, mask)?[0]
            } else {
                ppo.sample_actions(obs, mask, rng)?[0]
            })
        })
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
        learning_report(
            self.round,
            self.train.envs(),
            self.eval_frames,
            fit_steps,
            episodes,
            (started, trained),
        )
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use mead_abstraction::Behaviour;
    use mead_abstraction::embedding::HashedTextEmbedder;

    use super::*;

    const EMB: usize = 4;

    fn wrap<A: AbstractEnv>(abmdp: A, max_items: usize) -> AbMdpLearningEnv<A> {
        AbMdpLearningEnv::new(
            abmdp,
            Arc::new(HashedTextEmbedder::new(EMB)),
            max_items,
            SLOTS_KEY,
        )
        .unwrap()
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
