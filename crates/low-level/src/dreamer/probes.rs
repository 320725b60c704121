//! Probes that catch a broken Dreamer: the world model predicts a deterministic toy
//! environment open-loop, imagined returns on a known terminating chain match its true
//! value, and the actor solves a two-step masked bandit. Each can run with a planted bug
//! ([`Sabotage`]) that one of them must catch.

use mead_abstraction::EnvError;
use mead_abstraction::rng::component_rng;

use crate::dreamer::dist::{mixed_log_probs, read, sample_one_hot, symlog};
use crate::dreamer::train::Sabotage;
use crate::dreamer::{ActMode, Dreamer, DreamerConfig, DreamerSize};
use crate::{LearningEnv, Outcome, SetAttentionConfig, SyncVecEnv, VecEnv};
use burn::module::Module;
use burn::tensor::{Tensor, TensorData};

/// Two slots of 5: a one-hot of a state in 0..4, then the presence flag; the second slot is
/// padding.
const OBS: usize = 10;

fn write_state(state: usize, obs: &mut [f32]) {
    obs.fill(0.0);
    obs[state] = 1.0;
    obs[4] = 1.0;
}

/// A small, fast config for the probes.
fn probe_config() -> DreamerConfig {
    DreamerConfig {
        size: DreamerSize::Tiny,
        stoch: 8,
        classes: 8,
        bins: 63,
        batch_size: 16,
        batch_length: 8,
        train_ratio: 64.0,
        prefill: 128,
        model_lr: 1e-3,
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        horizon: 6,
        gamma: 0.9,
        encoder: SetAttentionConfig {
            slots: 2,
            d_model: 16,
            heads: 2,
            layers: 1,
            ff_dim: 32,
        },
        ..DreamerConfig::default()
    }
}

/// A ring of 4 states: action 0 moves on, action 1 stays (both always legal); +1 for
/// moving into state 0; 12 steps an episode (truncated).
#[derive(Default)]
struct Ring {
    state: usize,
    t: usize,
}

impl LearningEnv for Ring {
    fn obs_dim(&self) -> usize {
        OBS
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        (self.state, self.t) = ((seed % 4) as usize, 0);
        write_state(self.state, obs);
        mask.fill(true);
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        self.t += 1;
        let before = self.state;
        if action == 0 {
            self.state = (self.state + 1) % 4;
        }
        write_state(self.state, obs);
        mask.fill(true);
        Ok(Outcome {
            reward: if before == 3 && self.state == 0 {
                1.0
            } else {
                0.0
            },
            terminated: false,
            truncated: self.t >= 12,
        })
    }
}

/// One action; +1 on each of three steps, then the episode ends: the start's true value
/// is 1 + γ + γ².
#[derive(Default)]
struct Chain {
    state: usize,
}

impl LearningEnv for Chain {
    fn obs_dim(&self) -> usize {
        OBS
    }
    fn num_actions(&self) -> usize {
        1
    }
    fn reset(&mut self, _: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.state = 0;
        write_state(0, obs);
        mask.fill(true);
        Ok(())
    }
    fn step(&mut self, _: usize, obs: &mut [f32], mask: &mut [bool]) -> Result<Outcome, EnvError> {
        self.state += 1;
        write_state(self.state, obs);
        mask.fill(true);
        Ok(Outcome {
            reward: 1.0,
            terminated: self.state == 3,
            truncated: false,
        })
    }
}

/// Four actions. At the start only 0 and 2 are legal: 0 leads to state 1, 2 to state 2. In
/// state 1 only 1 and 3 are legal: 1 pays +1, 3 pays 0; in state 2 every action pays 0.3.
/// The episode then ends. The best return is 1 (actions 0, then 1).
#[derive(Default)]
struct MaskedBandit {
    state: usize,
}

impl MaskedBandit {
    fn mask(&self, mask: &mut [bool]) {
        let legal: &[usize] = match self.state {
            0 => &[0, 2],
            1 => &[1, 3],
            _ => &[0, 1, 2, 3],
        };
        mask.fill(false);
        for &a in legal {
            mask[a] = true;
        }
    }
}

impl LearningEnv for MaskedBandit {
    fn obs_dim(&self) -> usize {
        OBS
    }
    fn num_actions(&self) -> usize {
        4
    }
    fn reset(&mut self, _: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.state = 0;
        write_state(0, obs);
        self.mask(mask);
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let reward = match (self.state, action) {
            (0, 0) => {
                self.state = 1;
                0.0
            }
            (0, _) => {
                self.state = 2;
                0.0
            }
            (1, 1) => 1.0,
            (1, _) => 0.0,
            _ => 0.3,
        };
        let ended = reward != 0.0 || self.state == 1 && action == 3;
        if ended {
            self.state = 3;
        }
        write_state(self.state, obs);
        self.mask(mask);
        Ok(Outcome {
            reward,
            terminated: ended,
            truncated: false,
        })
    }
}

/// Trains a learner on 4 copies of `make`'s env for `steps` policy steps.
fn trained<E: LearningEnv>(
    config: DreamerConfig,
    steps: usize,
    sabotage: Option<Sabotage>,
    make: impl FnMut(usize) -> E,
) -> (Dreamer, SyncVecEnv<E>, crate::DreamerSession) {
    let mut env = SyncVecEnv::from_fn(4, 5, make);
    let mut dreamer = Dreamer::new(config, env.obs_dim(), env.num_actions(), 11).unwrap();
    dreamer.sabotage = sabotage;
    let mut session = dreamer.start(&mut env).unwrap();
    let started = std::time::Instant::now();
    let stats = dreamer.run(&mut env, &mut session, steps).unwrap();
    eprintln!(
        "{} training steps in {:.1} s",
        stats.train_steps,
        started.elapsed().as_secs_f64()
    );
    assert!(stats.train_steps > 100, "{stats:?}");
    (dreamer, env, session)
}

/// The world model's open-loop error on the ring: from the posterior after 4 observed
/// steps, 4 steps with the prior and the true actions; (mean squared error of the decoded
/// symlog observation, mean absolute error of the predicted reward).
fn open_loop_error(dreamer: &Dreamer) -> (f64, f64) {
    let (wm, _) = dreamer.inference();
    let device = dreamer.device.clone().inner();
    let dims = dreamer.dims;
    let (s, c) = (dims.stoch, dims.classes);
    let mut rng = component_rng(0, "probe");
    let (mut obs_err, mut rew_err, mut count) = (0.0, 0.0, 0);
    for start in 0..4 {
        for pattern in [[0, 0, 1, 0, 0, 0, 1, 0], [0, 1, 0, 0, 0, 0, 0, 1]] {
            let mut env = Ring::default();
            let (mut o, mut m) = (vec![0.0; OBS], vec![false; 2]);
            env.reset(start, &mut o, &mut m).unwrap();
            let mut h = Tensor::<2>::zeros([1, dims.deter], &device);
            let mut z = Tensor::<2>::zeros([1, dims.latent()], &device);
            let mut prev = vec![0.0f32; 2];
            for (t, &action) in pattern.iter().enumerate() {
                let a = Tensor::<2>::from_data(TensorData::new(prev.clone(), [1, 2]), &device);
                h = wm.step(h, z, a);
                if t < 4 {
                    let e = wm.encode(Tensor::from_data(
                        TensorData::new(o.clone(), [1, OBS]),
                        &device,
                    ));
                    let post = mixed_log_probs(wm.posterior(h.clone(), e).reshape([1, s, c]), 0.01);
                    z = Tensor::from_data(
                        TensorData::new(sample_one_hot(&read(post.exp()), c, &mut rng), [1, s * c]),
                        &device,
                    );
                } else {
                    let prior = mixed_log_probs(wm.prior(h.clone()).reshape([1, s, c]), 0.01);
                    z = Tensor::from_data(
                        TensorData::new(
                            sample_one_hot(&read(prior.exp()), c, &mut rng),
                            [1, s * c],
                        ),
                        &device,
                    );
                    let feat = Tensor::cat(vec![h.clone(), z.clone()], 1);
                    let decoded = read(wm.decode(feat.clone()).narrow(1, 0, OBS));
                    obs_err += decoded
                        .iter()
                        .zip(&o)
                        .map(|(p, &x)| f64::from((p - symlog(x)).powi(2)))
                        .sum::<f64>()
                        / OBS as f64;
                    let reward = dreamer.twohot.decode(wm.reward(feat))[0];
                    rew_err += f64::from((reward - last_reward(&env, &pattern, t)).abs());
                    count += 1;
                }
                env.step(action, &mut o, &mut m).unwrap();
                prev = vec![0.0; 2];
                prev[action] = 1.0;
            }
        }
    }
    (obs_err / count as f64, rew_err / count as f64)
}

/// The reward the ring paid on arriving at step `t` of `pattern` (0 at the first step).
fn last_reward(env: &Ring, pattern: &[usize], t: usize) -> f32 {
    // The state now is env.state; it was reached by pattern[t − 1] from the state before.
    let moved = t > 0 && pattern[t - 1] == 0;
    if moved && env.state == 0 { 1.0 } else { 0.0 }
}

#[test]
fn the_world_model_predicts_a_deterministic_ring_open_loop() {
    let (dreamer, _, _) = trained(probe_config(), 332, None, |_| Ring::default());
    let (obs, reward) = open_loop_error(&dreamer);
    eprintln!("ring open loop: observation error {obs:.4}, reward error {reward:.4}");
    assert!(obs < 0.02, "open-loop observation error {obs}");
    assert!(reward < 0.15, "open-loop reward error {reward}");
}

/// The critic's value of the chain's first state, and the true one.
fn chain_value(sabotage: Option<Sabotage>) -> (f32, f32) {
    let config = probe_config();
    let gamma = config.gamma as f32;
    let (dreamer, _, _) = trained(config, 332, sabotage, |_| Chain::default());
    let mut filter = dreamer.filter(1);
    let mut obs = vec![0.0; OBS];
    write_state(0, &mut obs);
    let mut rng = component_rng(0, "probe");
    dreamer
        .act(&mut filter, &obs, &[true], &[true], ActMode::Mode, &mut rng)
        .unwrap();
    let feat = Tensor::cat(vec![filter.h.clone(), filter.z.clone()], 1);
    let value = dreamer.twohot.decode(dreamer.critic.valid().forward(feat))[0];
    (value, 1.0 + gamma + gamma * gamma)
}

#[test]
fn imagined_returns_on_a_terminating_chain_match_its_true_value() {
    let (value, truth) = chain_value(None);
    eprintln!("chain: critic {value:.3}, true {truth:.3}");
    assert!(
        (value - truth).abs() < 0.3,
        "critic {value} vs true {truth}"
    );
}

#[test]
fn the_value_probe_catches_returns_that_ignore_the_continue_flag() {
    let (value, truth) = chain_value(Some(Sabotage::IgnoreContinue));
    eprintln!("chain, continue ignored: critic {value:.3}, true {truth:.3}");
    assert!(
        (value - truth).abs() >= 0.3,
        "critic {value} vs true {truth}"
    );
}

/// The greedy return of the masked bandit over 20 episodes.
fn bandit_return(sabotage: Option<Sabotage>) -> f64 {
    let (dreamer, _, _) = trained(probe_config(), 332, sabotage, |_| MaskedBandit::default());
    let mut rng = component_rng(1, "probe");
    let mut total = 0.0;
    for _ in 0..20 {
        let mut env = MaskedBandit::default();
        let (mut obs, mut mask) = (vec![0.0; OBS], vec![false; 4]);
        env.reset(0, &mut obs, &mut mask).unwrap();
        let mut filter = dreamer.filter(1);
        let mut first = true;
        loop {
            let a = dreamer
                .act(&mut filter, &obs, &mask, &[first], ActMode::Mode, &mut rng)
                .unwrap()[0];
            assert!(mask[a], "a masked action");
            first = false;
            let out = env.step(a, &mut obs, &mut mask).unwrap();
            total += f64::from(out.reward);
            if out.done() {
                break;
            }
        }
    }
    total / 20.0
}

#[test]
fn the_actor_solves_a_two_step_masked_bandit() {
    let ret = bandit_return(None);
    eprintln!("bandit: greedy return {ret:.3}");
    assert!(ret > 0.95, "greedy return {ret}");
}

#[test]
fn the_bandit_probe_catches_advantages_of_the_wrong_sign() {
    let ret = bandit_return(Some(Sabotage::FlipAdvantage));
    eprintln!("bandit, advantages flipped: greedy return {ret:.3}");
    assert!(ret < 0.95, "greedy return {ret}");
}
