//! PPO on the probe environments: each test trains briefly and checks what the probe isolates.
//!
//! The probes are one-step or two-step, so a few thousand environment steps are plenty; the
//! tolerances are loose enough for any seed and tight enough that a broken part fails.

use mead_low_level::probes::{
    ActionReward, ConstantReward, DiscountedReward, MaskedReward, ObsActionReward,
    ObsDependentReward, TruncatedReward,
};
use mead_low_level::{LearningEnv, Ppo, PpoConfig, SyncVecEnv, UpdateStats};

/// A small, fast config for probes: 8 copies × 16 steps per rollout, one hidden layer.
fn probe_config() -> PpoConfig {
    PpoConfig {
        n_steps: 16,
        learning_rate: 5e-3,
        hidden_sizes: vec![32],
        ..PpoConfig::default()
    }
}

fn train<E: LearningEnv>(
    config: PpoConfig,
    make: impl Fn() -> E,
    steps: u64,
    seed: u64,
) -> (Ppo, SyncVecEnv<E>, Vec<UpdateStats>) {
    let probe = make();
    let mut ppo = Ppo::new(config, probe.obs_dim(), probe.num_actions(), seed).unwrap();
    let mut env = SyncVecEnv::from_fn(8, seed, |_| make());
    let stats = ppo.train(&mut env, steps, |_| {}).unwrap();
    (ppo, env, stats)
}

fn value(ppo: &Ppo, obs: f32) -> f32 {
    let masks = vec![true; ppo.num_actions()];
    ppo.evaluate(&[obs], &masks).unwrap().values[0]
}

fn probs(ppo: &Ppo, obs: f32, mask: &[bool]) -> Vec<f32> {
    ppo.evaluate(&[obs], mask).unwrap().probs
}

#[test]
fn probe_1_the_value_of_a_constant_reward_is_learned() {
    let (ppo, _, stats) = train(probe_config(), ConstantReward::default, 3000, 1);
    let v = value(&ppo, 0.0);
    eprintln!("probe 1: V(0) = {v}");
    assert!((v - 1.0).abs() < 0.05, "V(0) = {v}");
    assert_eq!(stats.last().unwrap().mean_episode_return, Some(1.0));
}

#[test]
fn probe_2_the_value_depends_on_the_observation() {
    let (ppo, _, _) = train(probe_config(), ObsDependentReward::default, 3000, 2);
    let (plus, minus) = (value(&ppo, 1.0), value(&ppo, -1.0));
    eprintln!("probe 2: V(+1) = {plus}, V(-1) = {minus}");
    assert!((plus - 1.0).abs() < 0.1, "V(+1) = {plus}");
    assert!((minus + 1.0).abs() < 0.1, "V(-1) = {minus}");
}

#[test]
fn probe_3_the_value_discounts_a_delayed_reward() {
    let config = PpoConfig {
        gamma: 0.9,
        ..probe_config()
    };
    let (ppo, _, _) = train(config, DiscountedReward::default, 4000, 3);
    let (first, second) = (value(&ppo, 0.0), value(&ppo, 1.0));
    eprintln!("probe 3: V(0) = {first} (γ = 0.9), V(1) = {second}");
    assert!((second - 1.0).abs() < 0.05, "V(1) = {second}");
    assert!(
        (first - 0.9).abs() < 0.05,
        "V(0) = {first}, expected γ = 0.9"
    );
}

#[test]
fn probe_4_the_policy_prefers_the_rewarded_action() {
    let (ppo, _, stats) = train(probe_config(), ActionReward::default, 3000, 4);
    let p = probs(&ppo, 0.0, &[true, true]);
    eprintln!("probe 4: π(0) = {}, V = {}", p[0], value(&ppo, 0.0));
    assert!(p[0] > 0.95, "π(0) = {}", p[0]);
    assert!(stats.last().unwrap().mean_episode_return.unwrap() > 0.8);
}

#[test]
fn probe_5_the_policy_conditions_on_the_observation() {
    let (ppo, _, _) = train(probe_config(), ObsActionReward::default, 4000, 5);
    for obs in [-1.0f32, 1.0] {
        let best = ObsActionReward::best_action(obs);
        let p = probs(&ppo, obs, &[true, true]);
        let v = value(&ppo, obs);
        eprintln!("probe 5: obs {obs}: π = {p:?}, V = {v}");
        assert!(p[best] > 0.95, "obs {obs}: π = {p:?}");
        assert!((v - 1.0).abs() < 0.2, "obs {obs}: V = {v}");
    }
}

#[test]
fn probe_6_masked_actions_are_never_taken() {
    let (ppo, env, _) = train(probe_config(), MaskedReward::default, 3000, 6);
    let violations: u64 = env.envs().iter().map(MaskedReward::violations).sum();
    let open = probs(&ppo, 1.0, &[true, true]);
    let masked = probs(&ppo, -1.0, &[true, false]);
    eprintln!("probe 6: obs +1: π = {open:?}; obs −1 (action 1 masked): π = {masked:?}");
    assert_eq!(violations, 0, "masked actions were taken");
    assert_eq!(masked, [1.0, 0.0]);
    assert!(open[1] > 0.95, "π(1 | +1) = {}", open[1]);
}

#[test]
fn probe_7_a_truncated_episode_bootstraps_from_its_final_observation() {
    let config = PpoConfig {
        gamma: 0.5,
        ..probe_config()
    };
    let (ppo, _, _) = train(config, TruncatedReward::default, 3000, 7);
    let v = value(&ppo, 0.0);
    eprintln!("probe 7: V(0) = {v} (1/(1 − γ) = 2)");
    assert!((v - 2.0).abs() < 0.1, "V(0) = {v}, expected 1/(1 − γ) = 2");
}

#[test]
fn the_update_starts_from_the_rollout_policy_on_masked_states() {
    // With a negligible step, every ratio π/π_old is 1: the update's masked log-probabilities
    // are the rollout's. A loss over the unmasked distribution would give ratios of 1/π(legal)
    // on the states where action 1 is masked.
    let config = PpoConfig {
        learning_rate: 1e-12,
        n_epochs: 1,
        n_minibatches: 1,
        ..probe_config()
    };
    let (_, _, stats) = train(config, MaskedReward::default, 256, 8);
    for s in &stats {
        assert!(s.approx_kl.abs() < 1e-6, "{s:?}");
        assert_eq!(s.clip_fraction, 0.0, "{s:?}");
    }
}

#[test]
fn the_same_seed_gives_identical_statistics() {
    let run = |seed| train(probe_config(), ObsActionReward::default, 512, seed).2;
    let (a, b, c) = (run(9), run(9), run(10));
    assert_eq!(a.len(), 4);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn training_speed_on_a_probe() {
    // Not a benchmark gate: it prints env steps/s and updates/s for the record.
    let start = std::time::Instant::now();
    let (_, _, stats) = train(probe_config(), ObsActionReward::default, 4096, 11);
    let seconds = start.elapsed().as_secs_f64();
    eprintln!(
        "speed: {} updates, {} env steps in {seconds:.2} s: {:.0} env steps/s, {:.1} updates/s",
        stats.len(),
        stats.last().unwrap().env_steps,
        stats.last().unwrap().env_steps as f64 / seconds,
        stats.len() as f64 / seconds
    );
    eprintln!("first update: {:?}", stats[0]);
    eprintln!("last update: {:?}", stats.last().unwrap());
    assert_eq!(stats.len(), 32);
}

/// A set probe for the set-attention network: two or three items in three slots, each
/// `[x, presence]`; one action per slot (padding slots masked out); +1 for choosing the item
/// with the largest x, −1 otherwise, in one-step episodes. Solving it needs the items to be
/// compared with each other, which is what the attention does.
struct SetArgmax {
    obs: [f32; 6],
    count: usize,
}

impl SetArgmax {
    fn new() -> Self {
        Self {
            obs: [0.0; 6],
            count: 0,
        }
    }

    fn draw(seed: u64) -> ([f32; 6], usize) {
        let mut rng = mead_abstraction::rng::component_rng(seed, "set-probe");
        let count = 2 + mead_abstraction::rng::below(&mut rng, 2) as usize;
        let mut obs = [0.0; 6];
        for slot in 0..count {
            obs[2 * slot] = (2.0 * mead_abstraction::rng::unit(&mut rng) - 1.0) as f32;
            obs[2 * slot + 1] = 1.0;
        }
        (obs, count)
    }

    fn best(obs: &[f32], count: usize) -> usize {
        (0..count)
            .max_by(|&a, &b| obs[2 * a].total_cmp(&obs[2 * b]))
            .unwrap()
    }
}

impl LearningEnv for SetArgmax {
    fn obs_dim(&self) -> usize {
        6
    }
    fn num_actions(&self) -> usize {
        3
    }
    fn reset(
        &mut self,
        seed: u64,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<(), mead_abstraction::EnvError> {
        (self.obs, self.count) = Self::draw(seed);
        obs.copy_from_slice(&self.obs);
        for (i, m) in mask.iter_mut().enumerate() {
            *m = i < self.count;
        }
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<mead_low_level::Outcome, mead_abstraction::EnvError> {
        obs.copy_from_slice(&self.obs);
        mask.fill(true);
        let reward = if action == Self::best(&self.obs, self.count) {
            1.0
        } else {
            -1.0
        };
        Ok(mead_low_level::Outcome {
            reward,
            terminated: true,
            truncated: false,
        })
    }
}

#[test]
fn the_set_attention_network_learns_to_compare_items() {
    let config = PpoConfig {
        n_steps: 16,
        learning_rate: 3e-3,
        network: mead_low_level::Network::SetAttention(mead_low_level::SetAttentionConfig {
            slots: 3,
            d_model: 16,
            heads: 2,
            layers: 1,
            ff_dim: 32,
        }),
        ..PpoConfig::default()
    };
    let (ppo, _, _) = train(config, SetArgmax::new, 16_000, 8);
    let mut right = 0;
    for seed in 0..200 {
        let (obs, count) = SetArgmax::draw(1_000_000 + seed);
        let mask: Vec<bool> = (0..3).map(|i| i < count).collect();
        let action = ppo.greedy_actions(&obs, &mask).unwrap()[0];
        right += usize::from(action == SetArgmax::best(&obs, count));
    }
    eprintln!("set probe: {right}/200 right");
    // Chance is about 0.42 (half the states have two items, half three).
    assert!(right >= 170, "{right}/200");
}
