//! Behaviour learning is reward-free: its only signals come from the abstract transitions
//! (X, X′, b, and whether the low-level episode ended), never from the environment's reward.
//! The test learns on the task's own observed environment and on the same environment with
//! its reward replaced by random noise, with the ending penalty on from the first frame, and
//! gets bit-identical learning: every update's statistics and every attempt's outcome.

use std::path::Path;

use mead_abstraction::rng::{ComponentRng, component_rng, unit};
use mead_abstraction::{AbstractState, Behaviour, EnvError, Identity, ObservedEnv, ObservedStep};
use mead_experiments::ExperimentConfig;
use mead_low_level::learn_behaviours;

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
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke-learned.toml");
    let sets = [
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
        "{attempts} attempts, {successes} successes"
    );
    assert_eq!(plain.all, noisy.all, "the attempts' outcomes differ");
    assert_eq!(plain.curve, noisy.curve, "the updates differ");
}
