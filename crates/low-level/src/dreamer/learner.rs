//! [`Dreamer`]: the learner, acting through its filter, and the collect-and-train loop.

use std::sync::OnceLock;

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::rng::{ComponentRng, below, component_rng};

use crate::dreamer::dist::{TwoHot, mixed_log_probs, read, sample_index, sample_one_hot};
use crate::dreamer::nets::{Dims, Mlp, WorldModel};
use crate::dreamer::replay::{Replay, ReplayStep};
use crate::dreamer::train::{Sabotage, TrainStep};
use crate::dreamer::{DreamerConfig, DreamerError};
use crate::{VecEnv, VecStep};

/// How [`Dreamer::act`] picks actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActMode {
    /// Sample the actor's distribution (training).
    Sample,
    /// The actor's most probable legal action (evaluation).
    Mode,
}

/// The running posterior of each acting copy: h, z and the last action, reset at an
/// episode's first step.
#[derive(Clone, Debug)]
pub struct Filter {
    pub(crate) h: Tensor<2>,
    pub(crate) z: Tensor<2>,
    prev: Vec<Option<usize>>,
}

/// What a stretch of [`Dreamer::run`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainStats {
    /// Policy steps taken (every copy's).
    pub policy_steps: u64,
    /// Training steps taken.
    pub train_steps: u64,
    /// Episodes that ended.
    pub episodes: u64,
    /// The mean return of those episodes.
    pub mean_return: Option<f64>,
    /// The last training step's losses and timings.
    pub last: Option<TrainStep>,
}

/// Training in progress on one [`VecEnv`]: the replay, the copies' current observations and
/// filters (made by [`Dreamer::start`]).
#[derive(Clone, Debug)]
pub struct DreamerSession {
    pub(crate) replay: Replay,
    step: VecStep,
    firsts: Vec<bool>,
    filter: Filter,
    returns: Vec<f64>,
    credit: f64,
}

impl DreamerSession {
    /// Steps the replay holds.
    pub fn replay_len(&self) -> usize {
        self.replay.len()
    }
}

/// The moving 5th and 95th percentiles of imagined returns.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ReturnScale {
    low: f64,
    high: f64,
    seen: bool,
}

impl ReturnScale {
    /// Folds in a batch of returns and gives max(1, P95 − P5).
    pub fn update(&mut self, returns: &[f32], decay: f64) -> f64 {
        let mut sorted: Vec<f32> = returns.to_vec();
        sorted.sort_by(f32::total_cmp);
        let at = |q: f64| f64::from(sorted[((sorted.len() - 1) as f64 * q).round() as usize]);
        let (low, high) = (at(0.05), at(0.95));
        if self.seen {
            self.low = decay * self.low + (1.0 - decay) * low;
            self.high = decay * self.high + (1.0 - decay) * high;
        } else {
            (self.low, self.high, self.seen) = (low, high, true);
        }
        (self.high - self.low).max(1.0)
    }
}

/// Dreamer-v3 on burn's Flex CPU backend (see the [module](crate::dreamer) docs).
pub struct Dreamer {
    pub(crate) config: DreamerConfig,
    pub(crate) dims: Dims,
    seed: u64,
    /// Flex with autodiff.
    pub(crate) device: Device,
    pub(crate) wm: WorldModel,
    pub(crate) actor: Mlp,
    pub(crate) critic: Mlp,
    /// The slow critic, on the plain device.
    pub(crate) slow: Mlp,
    pub(crate) wm_opt: ModuleOptimizer,
    pub(crate) actor_opt: ModuleOptimizer,
    pub(crate) critic_opt: ModuleOptimizer,
    pub(crate) twohot: TwoHot,
    pub(crate) scale: ReturnScale,
    pub(crate) latent_rng: ComponentRng,
    pub(crate) replay_rng: ComponentRng,
    pub(crate) imagine_rng: ComponentRng,
    act_rng: ComponentRng,
    train_steps: u64,
    policy_steps: u64,
    /// The acting copies of the world model and actor (`valid()`), made once per change.
    inference: OnceLock<(WorldModel, Mlp)>,
    /// A planted bug (the probes' check that they catch one); `None` outside them.
    pub(crate) sabotage: Option<Sabotage>,
}

impl std::fmt::Debug for Dreamer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dreamer")
            .field("config", &self.config)
            .field("seed", &self.seed)
            .field("train_steps", &self.train_steps)
            .field("policy_steps", &self.policy_steps)
            .finish_non_exhaustive()
    }
}

fn adam(eps: f64) -> ModuleOptimizer {
    AdamConfig::new().with_epsilon(eps as f32).init()
}

impl Dreamer {
    /// An untrained learner for observations of `obs_dim` floats (`config.encoder.slots`
    /// item vectors, each ending in a presence flag) and `num_actions` actions, every random
    /// stream from `seed`.
    pub fn new(
        config: DreamerConfig,
        obs_dim: usize,
        num_actions: usize,
        seed: u64,
    ) -> Result<Self, DreamerError> {
        config.validate()?;
        let slots = config.encoder.slots;
        if obs_dim == 0 || !obs_dim.is_multiple_of(slots) || obs_dim / slots < 2 || num_actions == 0
        {
            return Err(DreamerError::Shape {
                obs_dim,
                num_actions,
                slots,
            });
        }
        let (deter, units, depth) = config.size.units();
        let dims = Dims {
            obs: obs_dim,
            actions: num_actions,
            deter,
            stoch: config.stoch,
            classes: config.classes,
            embed: slots * config.encoder.d_model,
        };
        let device = Device::flex().autodiff();
        let mut init = component_rng(seed, "low-level/dreamer/init");
        let wm = WorldModel::init(&config, dims, &mut init, &device);
        let feat = dims.feat();
        let actor = Mlp::init(&mut init, feat, (units, depth), num_actions, 0.01, &device);
        let critic = Mlp::init(&mut init, feat, (units, depth), config.bins, 0.0, &device);
        let slow = critic.valid();
        Ok(Self {
            twohot: TwoHot::new(config.bins),
            wm_opt: adam(config.model_eps),
            actor_opt: adam(config.actor_critic_eps),
            critic_opt: adam(config.actor_critic_eps),
            config,
            dims,
            seed,
            device,
            wm,
            actor,
            critic,
            slow,
            scale: ReturnScale::default(),
            latent_rng: component_rng(seed, "low-level/dreamer/latents"),
            replay_rng: component_rng(seed, "low-level/dreamer/replay"),
            imagine_rng: component_rng(seed, "low-level/dreamer/imagination"),
            act_rng: component_rng(seed, "low-level/dreamer/actions"),
            train_steps: 0,
            policy_steps: 0,
            inference: OnceLock::new(),
            sabotage: None,
        })
    }

    /// The seed every random stream derives from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The settings.
    pub fn config(&self) -> &DreamerConfig {
        &self.config
    }

    /// Training steps taken so far.
    pub fn train_steps(&self) -> u64 {
        self.train_steps
    }

    /// Policy steps taken so far (every copy's).
    pub fn policy_steps(&self) -> u64 {
        self.policy_steps
    }

    /// The plain-device copies of the world model and actor.
    pub(crate) fn inference(&self) -> &(WorldModel, Mlp) {
        self.inference
            .get_or_init(|| (self.wm.valid(), self.actor.valid()))
    }

    /// Forgets the acting copies (the weights changed).
    pub(crate) fn weights_changed(&mut self) {
        self.inference = OnceLock::new();
    }

    /// Counts a finished training step.
    pub(crate) fn count_train_step(&mut self) {
        self.train_steps += 1;
    }

    /// Sets the counters (after loading).
    pub(crate) fn set_counters(&mut self, train_steps: u64, policy_steps: u64) {
        (self.train_steps, self.policy_steps) = (train_steps, policy_steps);
    }

    /// A filter for `rows` acting copies, every one at an episode's start.
    pub fn filter(&self, rows: usize) -> Filter {
        let device = self.device.clone().inner();
        Filter {
            h: Tensor::zeros([rows, self.dims.deter], &device),
            z: Tensor::zeros([rows, self.dims.latent()], &device),
            prev: vec![None; rows],
        }
    }

    /// The actions of `rows` copies on observations `[rows × obs_dim]` with masks `[rows ×
    /// num_actions]`; `firsts[i]` says copy i's observation starts an episode. Moves the
    /// filter on by one step.
    pub fn act(
        &self,
        filter: &mut Filter,
        obs: &[f32],
        masks: &[bool],
        firsts: &[bool],
        mode: ActMode,
        rng: &mut ComponentRng,
    ) -> Result<Vec<usize>, DreamerError> {
        let (d, a, rows) = (self.dims.obs, self.dims.actions, firsts.len());
        if obs.len() != rows * d || masks.len() != rows * a || filter.prev.len() != rows {
            return Err(DreamerError::ShapeMismatch {
                what: "copies",
                expected: filter.prev.len(),
                found: rows,
            });
        }
        if let Some(env) = (0..rows).find(|&i| !masks[i * a..(i + 1) * a].contains(&true)) {
            return Err(DreamerError::NoLegalAction { env });
        }
        let (wm, actor) = self.inference();
        let device = filter.h.device();
        let keep: Vec<f32> = firsts.iter().map(|&f| if f { 0.0 } else { 1.0 }).collect();
        let keep = Tensor::<2>::from_data(TensorData::new(keep, [rows, 1]), &device);
        let mut prev = vec![0.0f32; rows * a];
        for (i, p) in filter.prev.iter().enumerate() {
            if let (Some(p), false) = (p, firsts[i]) {
                prev[i * a + p] = 1.0;
            }
        }
        let prev = Tensor::<2>::from_data(TensorData::new(prev, [rows, a]), &device);
        let h = wm.step(
            filter.h.clone() * keep.clone(),
            filter.z.clone() * keep,
            prev,
        );
        let embed = wm.encode(Tensor::from_data(
            TensorData::new(obs.to_vec(), [rows, d]),
            &device,
        ));
        let (s, c) = (self.dims.stoch, self.dims.classes);
        let post = mixed_log_probs(
            wm.posterior(h.clone(), embed).reshape([rows, s, c]),
            self.config.unimix,
        );
        let z = sample_one_hot(&read(post.exp()), c, rng);
        let z = Tensor::<2>::from_data(TensorData::new(z, [rows, s * c]), &device);
        let logits = read(actor.forward(Tensor::cat(vec![h.clone(), z.clone()], 1)));
        let actions: Vec<usize> = (0..rows)
            .map(|i| {
                let probs = policy_probs(
                    &logits[i * a..(i + 1) * a],
                    &masks[i * a..(i + 1) * a],
                    self.config.unimix,
                );
                match mode {
                    ActMode::Sample => sample_index(&probs, rng),
                    ActMode::Mode => argmax(&probs),
                }
            })
            .collect();
        filter.h = h;
        filter.z = z;
        filter.prev = actions.iter().map(|&x| Some(x)).collect();
        Ok(actions)
    }

    /// One training step on the replay of `session` (which must hold a sequence of
    /// `batch_length` steps: `None` otherwise), outside the collect loop of [`run`](Self::run).
    pub fn train(&mut self, session: &DreamerSession) -> Option<TrainStep> {
        session
            .replay
            .ready(self.config.batch_length)
            .then(|| self.train_step(&session.replay))
    }

    /// Resets every copy of `env` and starts training on it.
    pub fn start<V: VecEnv>(&self, env: &mut V) -> Result<DreamerSession, DreamerError> {
        self.check_env(env)?;
        let n = env.num_envs();
        let mut step = VecStep::for_env(env);
        env.reset(&mut step)?;
        let mut replay = Replay::new(
            n,
            self.dims.obs,
            self.dims.actions,
            self.config.replay_capacity,
        );
        let (d, a) = (self.dims.obs, self.dims.actions);
        for i in 0..n {
            replay.push_first(
                i,
                &step.obs[i * d..(i + 1) * d],
                &step.masks[i * a..(i + 1) * a],
            );
        }
        Ok(DreamerSession {
            replay,
            step,
            firsts: vec![true; n],
            filter: self.filter(n),
            returns: vec![0.0; n],
            credit: 0.0,
        })
    }

    fn check_env<V: VecEnv>(&self, env: &V) -> Result<(), DreamerError> {
        let checks = [
            ("obs_dim", self.dims.obs, env.obs_dim()),
            ("num_actions", self.dims.actions, env.num_actions()),
        ];
        for (what, expected, found) in checks {
            if expected != found {
                return Err(DreamerError::ShapeMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        Ok(())
    }

    /// Steps every copy of `env` `steps` times: uniformly random legal actions for the first
    /// `prefill` policy steps, then the actor's samples, every step into the replay, and a
    /// training step whenever the train ratio has earned one.
    pub fn run<V: VecEnv>(
        &mut self,
        env: &mut V,
        session: &mut DreamerSession,
        steps: usize,
    ) -> Result<TrainStats, DreamerError> {
        self.check_env(env)?;
        let (n, d, a) = (env.num_envs(), self.dims.obs, self.dims.actions);
        let (batch, length) = (self.config.batch_size, self.config.batch_length);
        let per_step = n as f64 * self.config.train_ratio / (batch * length) as f64;
        let mut stats = TrainStats::default();
        let mut finished = Vec::new();
        // An episode's last observation allows no action.
        let no_action = vec![false; a];
        for _ in 0..steps {
            let actions = if self.policy_steps < self.config.prefill as u64 {
                (0..n)
                    .map(|i| {
                        random_legal(&session.step.masks[i * a..(i + 1) * a], &mut self.act_rng)
                            .ok_or(DreamerError::NoLegalAction { env: i })
                    })
                    .collect::<Result<Vec<_>, _>>()?
            } else {
                let mut rng = self.act_rng.clone();
                let actions = self.act(
                    &mut session.filter,
                    &session.step.obs,
                    &session.step.masks,
                    &session.firsts,
                    ActMode::Sample,
                    &mut rng,
                )?;
                self.act_rng = rng;
                actions
            };
            env.step(&actions, &mut session.step)?;
            let s = &session.step;
            for (i, &action) in actions.iter().enumerate() {
                let reward = s.rewards[i];
                session.returns[i] += f64::from(reward);
                let done = s.done(i);
                let obs = if done { &s.final_obs } else { &s.obs };
                session.replay.push(
                    i,
                    ReplayStep {
                        obs: &obs[i * d..(i + 1) * d],
                        mask: if done {
                            &no_action
                        } else {
                            &s.masks[i * a..(i + 1) * a]
                        },
                        prev_action: Some(action),
                        reward,
                        terminated: s.terminated[i],
                        first: false,
                    },
                );
                if done {
                    finished.push(std::mem::take(&mut session.returns[i]));
                    let (obs, mask) = (&s.obs[i * d..(i + 1) * d], &s.masks[i * a..(i + 1) * a]);
                    session.replay.push_first(i, obs, mask);
                }
                session.firsts[i] = done;
            }
            self.policy_steps += n as u64;
            stats.policy_steps += n as u64;
            if self.policy_steps >= self.config.prefill as u64 && session.replay.ready(length) {
                session.credit += per_step;
                while session.credit >= 1.0 {
                    session.credit -= 1.0;
                    stats.last = Some(self.train_step(&session.replay));
                    stats.train_steps += 1;
                }
            }
        }
        stats.episodes = finished.len() as u64;
        stats.mean_return =
            (!finished.is_empty()).then(|| finished.iter().sum::<f64>() / finished.len() as f64);
        Ok(stats)
    }
}

/// The actor's distribution over one row's legal actions: softmax of the legal logits,
/// mixed with `unimix` of the uniform over them; illegal actions get 0.
pub(crate) fn policy_probs(logits: &[f32], legal: &[bool], unimix: f64) -> Vec<f32> {
    let count = legal.iter().filter(|&&l| l).count().max(1) as f32;
    let max = logits
        .iter()
        .zip(legal)
        .filter(|(_, l)| **l)
        .map(|(x, _)| *x)
        .fold(f32::NEG_INFINITY, f32::max);
    let exps: Vec<f32> = logits
        .iter()
        .zip(legal)
        .map(|(x, &l)| if l { (x - max).exp() } else { 0.0 })
        .collect();
    let total: f32 = exps.iter().sum();
    let u = unimix as f32;
    exps.iter()
        .zip(legal)
        .map(|(e, &l)| {
            if l {
                (1.0 - u) * e / total + u / count
            } else {
                0.0
            }
        })
        .collect()
}

/// The index of the first largest value.
pub(crate) fn argmax(xs: &[f32]) -> usize {
    xs.iter()
        .enumerate()
        .fold((0, f32::NEG_INFINITY), |best, (i, &x)| {
            if x > best.1 { (i, x) } else { best }
        })
        .0
}

/// A uniformly drawn legal action; `None` when there is none.
fn random_legal(mask: &[bool], rng: &mut ComponentRng) -> Option<usize> {
    let legal: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    if legal.is_empty() {
        return None;
    }
    Some(legal[below(rng, legal.len() as u32) as usize])
}
