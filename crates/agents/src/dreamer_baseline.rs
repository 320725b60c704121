//! The paper's model-based baseline (App. "Baseline Methods"): Dreamer-v3 on the Ab-MDP,
//! observing the abstract state as item slots through [`AbMdpLearningEnv`] (the PPO
//! baseline's observation and actions) and acting on (slot, new attribute), masked to the
//! candidate behaviours.
//!
//! [`DreamerAgent`] runs [`Dreamer`] on `num_envs` copies in MEAD's rounds
//! ([`BaselineAgent`]): collect and train for `frames_per_round` primitive steps (a round ends
//! on the policy step that crosses its budget), then play `eval_episodes` fresh episodes on a
//! separate evaluation Ab-MDP with the actor's most probable action (the evaluation of the
//! PyTorch implementation the paper ran), and report the same
//! [`RoundReport`](crate::RoundReport).

use std::path::Path;
use std::sync::Arc;

use mead_abstraction::config::{check_count, check_positive};
use mead_abstraction::embedding::IdentityEmbedder;
use mead_abstraction::rng::ComponentRng;
use mead_abstraction::{AbstractEnv, ConfigError, Goal};
use mead_low_level::{ActMode, Dreamer, DreamerConfig, DreamerSession, Filter};
use serde::{Deserialize, Serialize};

use crate::abmdp_learning_env::{baseline_embedder, baseline_seeds};
use crate::baseline_agent::{BaselineLearner, Schedule, TrainingCopies};
use crate::{AgentError, AgentKind, BaselineAgent};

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
        let schedule = Schedule::of(config, d.eval_greedy);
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

/// Dreamer on the Ab-MDP, collecting from `num_envs` copies and evaluated on a separate one.
pub type DreamerAgent<A> = BaselineAgent<DreamerLearner, A>;

impl<A: AbstractEnv> BaselineAgent<DreamerLearner, A> {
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
        let slots = (learner.encoder.slots, SLOTS_KEY);
        Self::build(
            (train, eval),
            embedder,
            slots,
            schedule,
            seed,
            |obs, actions| Ok(DreamerLearner(Dreamer::new(learner, obs, actions, seed)?)),
        )
    }

    /// The learner.
    pub fn dreamer(&self) -> &Dreamer {
        &self.learner().0
    }
}

/// [`Dreamer`] as a baseline's learner.
pub struct DreamerLearner(Dreamer);

impl BaselineLearner for DreamerLearner {
    type Session = DreamerSession;
    type Episode = Filter;
    const DIR: &'static str = DREAMER_DIR;
    const STREAMS: &'static str = "dreamer-baseline";

    fn start<A: AbstractEnv>(
        &self,
        train: &mut TrainingCopies<A>,
    ) -> Result<DreamerSession, AgentError> {
        Ok(self.0.start(train)?)
    }

    /// One policy step of every copy, with the training steps the train ratio asks.
    fn train_step<A: AbstractEnv>(
        &mut self,
        train: &mut TrainingCopies<A>,
        session: &mut DreamerSession,
    ) -> Result<u64, AgentError> {
        let stats = self.0.run(train, session, 1)?;
        if let Some(step) = stats.last {
            tracing::debug!(
                model_loss = step.model_loss,
                entropy = step.actor_entropy,
                "Dreamer training step"
            );
        }
        Ok(stats.train_steps)
    }

    fn episode(&self) -> Filter {
        self.0.filter(1)
    }

    fn act(
        &self,
        filter: &mut Filter,
        (obs, mask, first): (&[f32], &[bool], bool),
        greedy: bool,
        rng: &mut ComponentRng,
    ) -> Result<usize, AgentError> {
        let mode = if greedy {
            ActMode::Mode
        } else {
            ActMode::Sample
        };
        Ok(self.0.act(filter, obs, mask, &[first], mode, rng)?[0])
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.0.save(dir)?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        self.0 = Dreamer::load(dir, self.0.seed())?;
        Ok(())
    }

    /// The seed paper's Dreamer transfer: the world model is carried over; the actor and
    /// critic start fresh.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.0.load_world_model(dir)?)
    }
}
