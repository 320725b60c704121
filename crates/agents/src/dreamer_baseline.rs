//! The paper's model-based baseline (App. "Baseline Methods"): Dreamer-v3 on the Ab-MDP,
//! observing the abstract state as item slots through [`AbMdpLearningEnv`] (the PPO
//! baseline's observation and actions) and acting on (slot, new attribute), masked to the
//! candidate behaviours.
//!
//! [`DreamerAgent`] runs [`Dreamer`] on `num_envs` copies in rounds, as MEAD and PPO run:
//! collect and train for `frames_per_round` primitive steps (a round ends on the policy step
//! that crosses its budget), then play `eval_episodes` fresh episodes on a separate
//! evaluation Ab-MDP with the actor's most probable action (the evaluation of the PyTorch
//! implementation the paper ran), and report the same [`RoundReport`].

use std::path::Path;
use std::sync::Arc;

use mead_abstraction::config::{check_count, check_positive};
use mead_abstraction::embedding::IdentityEmbedder;
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{AbstractEnv, ConfigError, Goal};
use mead_low_level::{ActMode, Dreamer, DreamerConfig, DreamerSession, LearningEnv, SyncVecEnv};
use rand_chacha::rand_core::Rng as _;
use serde::{Deserialize, Serialize};

use crate::abmdp_learning_env::{
    baseline_embedder, baseline_seeds, learning_report, play_episode, training_copies,
};
use crate::{
    AbMdpLearningEnv, AgentError, AgentKind, EvalEpisode, RoundAgent, RoundReport, TraceStep,
    TrainingReward,
};

/// The folder of a run that holds the Dreamer baseline's learner.
pub const DREAMER_DIR: &str = "dreamer";

/// The key of the observation's item slots, named when a state has more items.
const SLOTS_KEY: &str = "dreamer.learner.encoder.slots";

/// The Dreamer baseline's settings (`[dreamer]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DreamerBaselineConfig {
    /// Environment copies collected from together, each its own Ab-MDP (1, as the PyTorch
    /// implementation's default).
    pub num_envs: usize,
    /// Width of the identity embedding: the hashed text embedding of the item's description
    /// (32, as the PPO baseline's).
    pub identity_dim: usize,
    /// Weight of a description's last word in that embedding (3).
    pub identity_head_weight: f64,
    /// Evaluate with the actor's most probable action (true, the default) or by sampling it.
    pub eval_greedy: bool,
    /// The learner; its encoder's `slots` are the observation's item slots (16).
    pub learner: DreamerConfig,
}

impl Default for DreamerBaselineConfig {
    fn default() -> Self {
        Self {
            num_envs: 1,
            identity_dim: 32,
            identity_head_weight: 3.0,
            eval_greedy: true,
            learner: DreamerConfig::default(),
        }
    }
}

impl DreamerBaselineConfig {
    /// Whether every setting is the default.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field's range, and the learner's (keys under `learner.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("num_envs", self.num_envs as u64, 1, 1024)?;
        check_count("identity_dim", self.identity_dim as u64, 1, 8192)?;
        check_positive("identity_head_weight", self.identity_head_weight, 1e6)?;
        self.learner.validate().map_err(|e| e.within("learner"))
    }
}

/// The Dreamer baseline on the Ab-MDP.
pub(crate) const DREAMER: AgentKind = AgentKind {
    name: "dreamer",
    about: "the paper's model-based baseline, Dreamer-v3 on the Ab-MDP, `[dreamer]`",
    behaviour_seeds: |config, seed| {
        baseline_seeds(
            seed,
            "dreamer-baseline/behaviour-seeds",
            config.dreamer.num_envs,
        )
    },
    learns_from_reward: true,
    check: |_| Ok(()),
    build: |config, mut abmdps, _goal: &Goal, seed| {
        let eval = abmdps.remove(0);
        let d = &config.dreamer;
        let schedule = Schedule {
            total_frames: config.agent.total_frames,
            frames_per_round: config.agent.frames_per_round,
            eval_episodes: config.agent.eval_episodes,
            eval_greedy: d.eval_greedy,
            reward: config.agent.reward,
            count_epsilon: config.mcts.epsilon,
        };
        let embedder = baseline_embedder(d.identity_dim, d.identity_head_weight);
        Ok(Box::new(DreamerAgent::new(
            abmdps,
            eval,
            embedder,
            d.learner.clone(),
            schedule,
            seed,
        )?))
    },
};

/// A learning baseline's rounds and training reward.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    /// Training frames in all.
    pub total_frames: u64,
    /// Training frames between two evaluations.
    pub frames_per_round: u64,
    /// Evaluation episodes per round.
    pub eval_episodes: usize,
    /// Evaluate with the most probable action (true) or by sampling the policy.
    pub eval_greedy: bool,
    /// The training reward: the environment's, or the count-based exploration reward alone.
    pub reward: TrainingReward,
    /// ε of the count-based reward.
    pub count_epsilon: f64,
}

/// Dreamer on the Ab-MDP, collecting from `num_envs` copies and evaluated on a separate one.
pub struct DreamerAgent<A> {
    dreamer: Dreamer,
    train: SyncVecEnv<AbMdpLearningEnv<A>>,
    session: DreamerSession,
    eval: AbMdpLearningEnv<A>,
    schedule: Schedule,
    eval_seeds: ComponentRng,
    eval_actions: ComponentRng,
    eval_frames: u64,
    round: u32,
}

impl<A: AbstractEnv> DreamerAgent<A> {
    /// An agent collecting from `train` (one Ab-MDP per copy, at least one) and evaluating
    /// on `eval`, embedding identities with `embedder`; every random stream derives from
    /// `seed`.
    pub fn new(
        train: Vec<A>,
        eval: A,
        embedder: Arc<dyn IdentityEmbedder>,
        learner: DreamerConfig,
        schedule: Schedule,
        seed: u64,
    ) -> Result<Self, AgentError> {
        if train.is_empty() {
            return Err(AgentError::Config(
                "the Dreamer baseline needs at least one training environment".into(),
            ));
        }
        let slots = learner.encoder.slots;
        let envs = training_copies(
            train,
            &embedder,
            (slots, SLOTS_KEY),
            schedule.reward,
            schedule.count_epsilon,
        )?;
        let eval = AbMdpLearningEnv::new(eval, embedder, slots, SLOTS_KEY)?;
        let mut train = SyncVecEnv::new(envs, seed);
        let dreamer = Dreamer::new(learner, eval.obs_dim(), eval.num_actions(), seed)?;
        let session = dreamer.start(&mut train)?;
        Ok(Self {
            dreamer,
            train,
            session,
            eval,
            schedule,
            eval_seeds: component_rng(seed, "dreamer-baseline/eval-episodes"),
            eval_actions: component_rng(seed, "dreamer-baseline/eval-actions"),
            eval_frames: 0,
            round: 0,
        })
    }

    /// Training frames so far (all copies).
    pub fn frames(&self) -> u64 {
        self.train.envs().iter().map(AbMdpLearningEnv::frames).sum()
    }

    /// The learner.
    pub fn dreamer(&self) -> &Dreamer {
        &self.dreamer
    }

    /// One evaluation episode from `seed`, every abstract step recorded into `trace` if
    /// given.
    fn eval_episode(
        &mut self,
        seed: u64,
        trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<EvalEpisode, AgentError> {
        let mode = if self.schedule.eval_greedy {
            ActMode::Mode
        } else {
            ActMode::Sample
        };
        let (dreamer, rng) = (&self.dreamer, &mut self.eval_actions);
        let mut filter = dreamer.filter(1);
        play_episode(&mut self.eval, seed, trace, |obs, mask, first| {
            Ok(dreamer.act(&mut filter, obs, mask, &[first], mode, rng)?[0])
        })
    }

    /// The evaluation episodes of a round.
    fn evaluate(&mut self) -> Result<Vec<EvalEpisode>, AgentError> {
        let mut episodes = Vec::with_capacity(self.schedule.eval_episodes);
        for _ in 0..self.schedule.eval_episodes {
            let seed = self.eval_seeds.next_u64();
            let ep = self.eval_episode(seed, None)?;
            self.eval_frames += u64::from(ep.frames);
            episodes.push(ep);
        }
        Ok(episodes)
    }
}

impl<A: AbstractEnv> RoundAgent for DreamerAgent<A> {
    fn finished(&self) -> bool {
        self.frames() >= self.schedule.total_frames
    }

    /// One round: policy steps of every copy (training as the train ratio asks) until
    /// `frames_per_round` more frames (or the total) are collected, then `eval_episodes`
    /// evaluation episodes. `fit_steps` counts the round's training steps.
    fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        self.round += 1;
        let target =
            (self.frames() + self.schedule.frames_per_round).min(self.schedule.total_frames);
        let started = std::time::Instant::now();
        let mut fit_steps = 0;
        while self.frames() < target {
            let stats = self.dreamer.run(&mut self.train, &mut self.session, 1)?;
            fit_steps += stats.train_steps;
            if let Some(step) = stats.last {
                tracing::debug!(
                    model_loss = step.model_loss,
                    entropy = step.actor_entropy,
                    "Dreamer training step"
                );
            }
        }
        let trained = std::time::Instant::now();
        let episodes = self.evaluate()?;
        Ok(learning_report(
            self.round,
            self.train.envs(),
            self.eval_frames,
            fit_steps,
            episodes,
            (started, trained),
        ))
    }

    fn trace_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError> {
        let mut steps = Vec::new();
        self.eval_episode(seed, Some(&mut steps))?;
        Ok(steps)
    }

    fn eval_abmdp(&self) -> &dyn AbstractEnv {
        self.eval.abmdp()
    }

    /// Saves the learner (world model, actor, critic) into `dir/dreamer/`.
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.dreamer.save(dir.join(DREAMER_DIR))?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        let seed = self.dreamer_seed();
        self.dreamer = Dreamer::load(dir.join(DREAMER_DIR), seed)?;
        Ok(())
    }

    /// Starts from the world model of a pre-training run's checkpoint (the seed paper's
    /// Dreamer transfer): the actor and critic start fresh.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        if self.round > 0 {
            return Err(AgentError::Checkpoint(
                "a pre-trained checkpoint loads into a freshly built agent only".into(),
            ));
        }
        Ok(self.dreamer.load_world_model(dir.join(DREAMER_DIR))?)
    }

    fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        let started = std::time::Instant::now();
        let episodes = self.evaluate()?;
        Ok(learning_report(
            0,
            self.train.envs(),
            self.eval_frames,
            0,
            episodes,
            (started, started),
        ))
    }
}

impl<A> DreamerAgent<A> {
    fn dreamer_seed(&self) -> u64 {
        self.dreamer.seed()
    }
}
