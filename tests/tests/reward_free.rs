//! Reward-free learning never reads the environment's reward, and the tests can tell.
//!
//! - Behaviour learning: its only signals come from the abstract transitions (X, X′, b, and
//!   whether the low-level episode ended). It learns on the task's own observed environment
//!   and on the same environment with its reward replaced by random noise, with the ending
//!   penalty on from the first frame, and gets bit-identical learning: every update's
//!   statistics and every attempt's outcome — on MiniHack-lite Levitate-Potion and on
//!   crafting's 2 Steps.
//! - A learning baseline on `agent.reward = "count"`: its training reads the count-based
//!   exploration reward of the abstract transitions only. PPO trains on the Ab-MDP of
//!   MiniHack-lite Freeze-Wand and on the same Ab-MDP with its reward replaced by noise, and
//!   gets bit-identical learning (the trained policy's probabilities, every training
//!   counter); on the environment's reward the noise changes it, so the comparison can fail.

use std::path::Path;
use std::sync::Arc;

use mead_abstraction::embedding::HashedTextEmbedder;
use mead_abstraction::rng::{ComponentRng, component_rng, unit};
use mead_abstraction::{
    AbMdpError, AbstractEnv, AbstractState, AbstractStep, Behaviour, EnvError, Identity,
    ObservedEnv, ObservedStep,
};
use mead_agents::{PpoAgent, PpoAgentConfig, RoundAgent, Schedule, TrainingReward};
use mead_envs::TaskOptions;
use mead_experiments::ExperimentConfig;
use mead_low_level::{LearningEnv, Network, PpoConfig, SetAttentionConfig, learn_behaviours};

/// An observed environment whose reward is uniform noise in [−1, 1].
struct NoisyReward {
    inner: Box<dyn ObservedEnv>,
    rng: ComponentRng,
}

impl ObservedEnv for NoisyReward {
    fn num_actions(&self) -> usize {
        self.inner.num_actions()
    }
    fn attributes(&self) -> &[&'static str] {
        self.inner.attributes()
    }
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, EnvError> {
        self.inner.reset(seed)
    }
    fn step(&mut self, action: usize) -> Result<ObservedStep, EnvError> {
        let step = self.inner.step(action)?;
        Ok(ObservedStep {
            reward: 2.0 * unit(&mut self.rng) - 1.0,
            ..step
        })
    }
    fn state(&self) -> &AbstractState {
        self.inner.state()
    }
    fn encode(&self, behaviour: &Behaviour, out: &mut [f32]) {
        self.inner.encode(behaviour, out);
    }
    fn identity_group(&self, identity: Identity) -> u32 {
        self.inner.identity_group(identity)
    }
}

#[test]
fn behaviour_learning_is_bit_identical_when_the_reward_is_noise() {
    // Both families with a policy input: MiniHack-lite (the config's task) and crafting.
    for task in ["minihack/levitate-potion", "crafting/2-steps"] {
        behaviour_learning_ignores_the_reward(task);
    }
}

fn behaviour_learning_ignores_the_reward(task: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke-learned.toml");
    let sets = [
        format!("task={task:?}"),
        "behaviours.frames=16384".to_owned(),
        "behaviours.ending_penalty=1.0".to_owned(),
        "behaviours.ending_penalty_from=0.0".to_owned(),
    ];
    let config = ExperimentConfig::load(&path, &sets).unwrap();
    let b = &config.behaviours;
    let spec = mead_envs::resolve(&config.task, &config.env).unwrap();
    let k = config.agents.agent.k;
    let copies = || -> Vec<Box<dyn ObservedEnv>> {
        (0..b.num_envs)
            .map(|_| spec.observed(b.radius).unwrap())
            .collect()
    };
    let plain = learn_behaviours(b, copies(), &spec.goal, k, 5, |_| {}).unwrap();
    let noisy_envs: Vec<NoisyReward> = copies()
        .into_iter()
        .enumerate()
        .map(|(i, inner)| NoisyReward {
            inner,
            rng: component_rng(i as u64, "test/reward-noise"),
        })
        .collect();
    let noisy = learn_behaviours(b, noisy_envs, &spec.goal, k, 5, |_| {}).unwrap();
    let (attempts, successes) = plain.all.total();
    assert!(
        attempts > 100 && successes > 0,
        "{task}: {attempts} attempts, {successes} successes"
    );
    assert_eq!(
        plain.all, noisy.all,
        "{task}: the attempts' outcomes differ"
    );
    assert_eq!(plain.curve, noisy.curve, "{task}: the updates differ");
}

/// An Ab-MDP whose reward is uniform noise in [−1, 1].
struct NoisyAbMdp {
    inner: Box<dyn AbstractEnv>,
    rng: ComponentRng,
}

impl AbstractEnv for NoisyAbMdp {
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError> {
        self.inner.reset(seed)
    }
    fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError> {
        let step = self.inner.step(behaviour)?;
        Ok(AbstractStep {
            reward: 2.0 * unit(&mut self.rng) - 1.0,
            ..step
        })
    }
    fn state(&self) -> &AbstractState {
        self.inner.state()
    }
    fn candidates_of(&self, state: &AbstractState) -> Vec<Behaviour> {
        self.inner.candidates_of(state)
    }
    fn describe(&self, identity: Identity) -> String {
        self.inner.describe(identity)
    }
    fn attributes(&self) -> &[&'static str] {
        self.inner.attributes()
    }
    fn frames(&self) -> u64 {
        self.inner.frames()
    }
    fn is_done(&self) -> bool {
        self.inner.is_done()
    }
}

fn freeze_wand(seed: u64, noisy: bool) -> Box<dyn AbstractEnv> {
    let task = mead_envs::lookup("minihack/freeze-wand").unwrap();
    let inner = task.build(&TaskOptions::new(seed, 8)).unwrap();
    if noisy {
        Box::new(NoisyAbMdp {
            inner,
            rng: component_rng(seed, "test/reward-noise"),
        })
    } else {
        inner
    }
}

/// (the trained policy on the first evaluation observation, frames, transitions, training
/// episodes, unique transitions) after two rounds of PPO.
fn trained(reward: TrainingReward, noisy: bool) -> (Vec<f32>, Vec<u64>) {
    let set = SetAttentionConfig {
        slots: 16,
        d_model: 16,
        heads: 2,
        layers: 1,
        ff_dim: 32,
    };
    let schedule = Schedule {
        total_frames: 4000,
        frames_per_round: 2000,
        eval_episodes: 1,
        eval_greedy: true,
        reward,
        count_epsilon: 1e-3,
    };
    let config = PpoAgentConfig {
        schedule,
        max_items: 16,
        ppo: PpoConfig {
            n_steps: 32,
            n_minibatches: 2,
            n_epochs: 2,
            network: Network::SetAttention(set),
            ..PpoConfig::default()
        },
    };
    let train = (0..2).map(|i| freeze_wand(10 + i, noisy)).collect();
    let embedder = Arc::new(HashedTextEmbedder::new(8));
    let mut agent = PpoAgent::new(train, freeze_wand(1, noisy), embedder, config, 7).unwrap();
    let mut counters = Vec::new();
    while !agent.finished() {
        let m = agent.run_round().unwrap().metrics;
        counters.extend([
            m.frames,
            m.transitions,
            m.explore_episodes,
            m.unique_transitions as u64,
        ]);
    }
    let env = agent.eval_env();
    let (mut obs, mut mask) = (vec![0.0; env.obs_dim()], vec![false; env.num_actions()]);
    let mut probe = mead_agents::AbMdpLearningEnv::new(
        freeze_wand(3, false),
        Arc::new(HashedTextEmbedder::new(8)),
        16,
        "slots",
    )
    .unwrap();
    probe.reset(5, &mut obs, &mut mask).unwrap();
    let probs = agent.ppo().evaluate(&obs, &mask).unwrap().probs;
    (probs, counters)
}

#[test]
fn ppo_on_the_count_reward_learns_the_same_whatever_the_environment_pays() {
    let clean = trained(TrainingReward::Count, false);
    let noisy = trained(TrainingReward::Count, true);
    assert_eq!(clean, noisy);
    // On the environment's reward the noise does change the learning.
    let extrinsic = trained(TrainingReward::Extrinsic, false);
    let extrinsic_noisy = trained(TrainingReward::Extrinsic, true);
    assert_ne!(extrinsic.0, extrinsic_noisy.0);
}
