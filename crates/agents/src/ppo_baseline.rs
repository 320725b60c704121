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
use mead_abstraction::rng::ComponentRng;
use mead_abstraction::{AbstractEnv, ConfigError, Goal};
use mead_low_level::{Network, Ppo, PpoConfig, PpoError, SetAttentionConfig, TrainingSession};
use serde::{Deserialize, Serialize};

use crate::abmdp_learning_env::{baseline_embedder, baseline_seeds};
use crate::baseline_agent::{BaselineLearner, Schedule, TrainingCopies};
use crate::{AgentError, AgentKind, BaselineAgent};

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
            schedule: Schedule::of(config, p.eval_greedy),
            max_items: p.max_items(),
            ppo: p.learner.clone(),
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
    /// The rounds (frames rounded up to whole PPO updates) and the training reward.
    pub schedule: Schedule,
    /// Item slots of the observation; a state with more items is an error.
    pub max_items: usize,
    /// PPO's hyper-parameters; a set-attention network must have `slots == max_items`.
    pub ppo: PpoConfig,
}

/// PPO on the Ab-MDP, trained on `num_envs` copies and evaluated on a separate one.
pub type PpoAgent<A> = BaselineAgent<Ppo, A>;

impl<A: AbstractEnv> BaselineAgent<Ppo, A> {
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
        if let Network::SetAttention(set) = &config.ppo.network
            && set.slots != config.max_items
        {
            return Err(AgentError::Config(format!(
                "the set-attention network has {} slots but the observation {} items",
                set.slots, config.max_items
            )));
        }
        let schedule = config.schedule;
        let slots = (config.max_items, SLOTS_KEY);
        Self::build(
            (train, eval),
            embedder,
            slots,
            schedule,
            seed,
            |obs, actions| Ok(Ppo::new(config.ppo, obs, actions, seed)?),
        )
    }

    /// The learner.
    pub fn ppo(&self) -> &Ppo {
        self.learner()
    }
}

impl BaselineLearner for Ppo {
    type Session = TrainingSession;
    type Episode = ();
    const DIR: &'static str = PPO_DIR;
    const STREAMS: &'static str = "ppo-baseline";

    fn start<A: AbstractEnv>(
        &self,
        train: &mut TrainingCopies<A>,
    ) -> Result<TrainingSession, AgentError> {
        Ok(self.start_training(train)?)
    }

    /// One PPO update; its gradient steps are its epochs × minibatches.
    fn train_step<A: AbstractEnv>(
        &mut self,
        train: &mut TrainingCopies<A>,
        session: &mut TrainingSession,
    ) -> Result<u64, AgentError> {
        let stats = self.update(train, session)?;
        tracing::debug!(
            update = stats.update,
            return_ = stats.mean_episode_return,
            entropy = stats.entropy,
            "PPO baseline update"
        );
        Ok((stats.epochs * self.config().n_minibatches) as u64)
    }

    fn episode(&self) {}

    fn act(
        &self,
        _: &mut (),
        (obs, mask, _): (&[f32], &[bool], bool),
        greedy: bool,
        rng: &mut ComponentRng,
    ) -> Result<usize, AgentError> {
        Ok(if greedy {
            self.greedy_actions(obs, mask)?[0]
        } else {
            self.sample_actions(obs, mask, rng)?[0]
        })
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        Ok(Ppo::save(self, dir)?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        *self = Ppo::load(dir, self.seed())?;
        Ok(())
    }

    /// The paper's PPO transfer: the policy and value are carried over; the optimizer,
    /// counters and environments stay fresh.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        Ok(self.load_network(dir)?)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use mead_abstraction::Behaviour;
    use mead_abstraction::embedding::HashedTextEmbedder;
    use mead_low_level::LearningEnv;

    use super::*;
    use crate::AbMdpLearningEnv;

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
