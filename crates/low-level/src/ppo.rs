//! [`Ppo`]: the learner, and its training loop in the order it runs.

use std::sync::OnceLock;

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use mead_abstraction::rng::{ComponentRng, component_rng};

use crate::network::ActorCritic;
use crate::rollout::{Collector, EpisodeTracker, RolloutBuffer};
use crate::{PpoConfig, PpoError, UpdateStats, VecEnv, VecStep};

/// Proximal policy optimisation (Schulman et al., 2017) for discrete actions with per-state
/// action masks, on burn's Flex CPU backend.
///
/// The policy is a categorical distribution over the legal actions: masked logits are set to
/// −1e9 before the softmax, so masked actions are never sampled and log-probabilities and
/// entropy are those of the masked distribution. [`train`](Self::train) alternates rollouts of
/// `n_steps` steps of every copy of a [`VecEnv`] with `n_epochs` passes of shuffled
/// minibatches over the clipped surrogate objective, the (optionally clipped) value loss and
/// the entropy bonus, with GAE(γ, λ) advantages normalised per minibatch, global gradient-norm
/// clipping and Adam.
///
/// Every random choice comes from ChaCha streams of the learner's seed: the initial weights
/// (drawn on the host, not from burn's process-global seed), the sampled actions and the
/// minibatch shuffles. With a deterministic environment, the same seeds give the same run.
pub struct Ppo {
    config: PpoConfig,
    obs_dim: usize,
    num_actions: usize,
    seed: u64,
    /// The training device: Flex with autodiff.
    device: Device,
    net: ActorCritic,
    optimizer: ModuleOptimizer,
    action_rng: ComponentRng,
    minibatch_rng: ComponentRng,
    updates: usize,
    env_steps: u64,
    /// The inference copy (`valid()`, plain device), made once per change of the weights.
    inference: OnceLock<ActorCritic>,
}

impl Ppo {
    /// An untrained learner for observations of `obs_dim` floats and `num_actions` actions,
    /// with every random stream derived from `seed`.
    pub fn new(
        config: PpoConfig,
        obs_dim: usize,
        num_actions: usize,
        seed: u64,
    ) -> Result<Self, PpoError> {
        config.validate()?;
        if obs_dim == 0 || num_actions == 0 {
            return Err(PpoError::EmptySpace {
                obs_dim,
                num_actions,
            });
        }
        let device = Device::flex().autodiff();
        let mut init_rng = component_rng(seed, "low-level/ppo/init");
        config.network.validate_shape(obs_dim, num_actions)?;
        let net = ActorCritic::init(&config, obs_dim, num_actions, &mut init_rng, &device);
        let optimizer = adam(&config);
        Ok(Self {
            config,
            obs_dim,
            num_actions,
            seed,
            device,
            net,
            optimizer,
            action_rng: component_rng(seed, "low-level/ppo/actions"),
            minibatch_rng: component_rng(seed, "low-level/ppo/minibatches"),
            updates: 0,
            env_steps: 0,
            inference: OnceLock::new(),
        })
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// The observation length the network takes.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The number of actions.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }

    /// The seed the learner's random streams derive from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Updates done so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Environment steps taken in training so far (all copies).
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// The number of trainable scalars (actor and critic).
    pub fn num_params(&self) -> usize {
        self.net.num_params()
    }

    /// Trains for at least `total_steps` environment steps (counted over all copies, rounded
    /// up to whole rollouts of `n_steps × num_envs`), calling `progress` after every update,
    /// and returns every update's statistics.
    ///
    /// Each call resets `env` first, so episodes in progress when an earlier call returned
    /// are not continued (use [`start_training`](Self::start_training) and
    /// [`update`](Self::update) to continue them). Adam's moments and the random streams
    /// carry over between calls.
    pub fn train<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        total_steps: u64,
        mut progress: impl FnMut(&UpdateStats),
    ) -> Result<Vec<UpdateStats>, PpoError> {
        let mut session = self.start_training(env)?;
        let batch = self.config.batch_size(env.num_envs()) as u64;
        let num_updates = total_steps.div_ceil(batch);
        let mut history = Vec::with_capacity(num_updates as usize);
        for u in 0..num_updates {
            let learning_rate = if self.config.anneal_lr {
                self.config.learning_rate * (1.0 - u as f64 / num_updates as f64)
            } else {
                self.config.learning_rate
            };
            let stats = self.update_at(env, &mut session, learning_rate)?;
            progress(&stats);
            history.push(stats);
        }
        Ok(history)
    }

    /// Starts training on `env`: checks its shape against the network and the config, and
    /// resets every copy. The session keeps the copies' live episodes between
    /// [`update`](Self::update)s, so training can stop after any update (to evaluate, say)
    /// and go on where it was.
    pub fn start_training<E: VecEnv + ?Sized>(
        &self,
        env: &mut E,
    ) -> Result<TrainingSession, PpoError> {
        self.check_env(env)?;
        let n = env.num_envs();
        let mut collector = Collector {
            current: VecStep::for_env(&*env),
            episodes: EpisodeTracker::new(n),
        };
        env.reset(&mut collector.current)?;
        Ok(TrainingSession {
            collector,
            buffer: RolloutBuffer::new(self.config.n_steps, n, self.obs_dim, self.num_actions),
        })
    }

    /// One update at the configured learning rate (never annealed): a rollout of `n_steps`
    /// steps of every copy of `env`, continuing the session's episodes, then the
    /// optimisation. `env` must be the environment the session was started on.
    pub fn update<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        session: &mut TrainingSession,
    ) -> Result<UpdateStats, PpoError> {
        self.check_env(env)?;
        if session.buffer.num_envs != env.num_envs() {
            return Err(PpoError::ShapeMismatch {
                what: "num_envs",
                expected: session.buffer.num_envs,
                found: env.num_envs(),
            });
        }
        let learning_rate = self.config.learning_rate;
        self.update_at(env, session, learning_rate)
    }

    fn update_at<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        session: &mut TrainingSession,
        learning_rate: f64,
    ) -> Result<UpdateStats, PpoError> {
        let TrainingSession { collector, buffer } = session;
        // 1. Rollout under the current policy.
        let net = self.inference().clone();
        collector.collect(env, &net, buffer, &mut self.action_rng)?;
        self.env_steps += buffer.len() as u64;
        // 2. Advantages and value targets.
        buffer.compute_advantages(self.config.gamma, self.config.gae_lambda);
        // 3. Optimisation.
        let losses = self.optimise(buffer, learning_rate);
        self.updates += 1;
        let episodes = collector.episodes.take();
        let stats = UpdateStats {
            update: self.updates,
            env_steps: self.env_steps,
            learning_rate,
            episodes: episodes.len(),
            mean_episode_return: mean(episodes.iter().map(|e| e.0)),
            mean_episode_length: mean(episodes.iter().map(|e| e.1 as f64)),
            policy_loss: losses.policy_loss,
            value_loss: losses.value_loss,
            entropy: losses.entropy,
            approx_kl: losses.approx_kl,
            clip_fraction: losses.clip_fraction,
            explained_variance: explained_variance(&buffer.values, &buffer.returns),
            grad_norm: losses.grad_norm,
            epochs: losses.epochs,
        };
        tracing::debug!(?stats, "PPO update");
        Ok(stats)
    }

    fn check_env<E: VecEnv + ?Sized>(&self, env: &E) -> Result<(), PpoError> {
        self.config.validate_for(env.num_envs())?;
        for (what, expected, found) in [
            ("obs_dim", self.obs_dim, env.obs_dim()),
            ("num_actions", self.num_actions, env.num_actions()),
        ] {
            if expected != found {
                return Err(PpoError::ShapeMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        Ok(())
    }

    /// The inference copy, made on first use after a change of the weights.
    pub(crate) fn inference(&self) -> &ActorCritic {
        self.inference.get_or_init(|| self.net.valid())
    }

    pub(crate) fn parts_mut(
        &mut self,
    ) -> (
        &PpoConfig,
        &Device,
        &mut ActorCritic,
        &mut ModuleOptimizer,
        &mut ComponentRng,
    ) {
        self.inference = OnceLock::new();
        (
            &self.config,
            &self.device,
            &mut self.net,
            &mut self.optimizer,
            &mut self.minibatch_rng,
        )
    }

    /// The autodiff network (for saving).
    pub(crate) fn net(&self) -> &ActorCritic {
        &self.net
    }

    /// Sets the update and step counters (after loading).
    pub(crate) fn set_counters(&mut self, updates: usize, env_steps: u64) {
        (self.updates, self.env_steps) = (updates, env_steps);
    }

    /// Replaces the network (after loading).
    pub(crate) fn set_net(&mut self, net: ActorCritic) {
        self.net = net;
        self.inference = OnceLock::new();
    }
}

/// Training in progress on one [`VecEnv`]: the copies' live episodes and the rollout buffer,
/// kept between [`Ppo::update`]s (made by [`Ppo::start_training`]).
#[derive(Clone, Debug)]
pub struct TrainingSession {
    collector: Collector,
    buffer: RolloutBuffer,
}

impl std::fmt::Debug for Ppo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ppo")
            .field("config", &self.config)
            .field("obs_dim", &self.obs_dim)
            .field("num_actions", &self.num_actions)
            .field("seed", &self.seed)
            .field("updates", &self.updates)
            .field("env_steps", &self.env_steps)
            .finish_non_exhaustive()
    }
}

/// Adam with the config's learning-rate-independent settings (the rate is given per step).
pub(crate) fn adam(config: &PpoConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(config.adam_eps as f32)
        .init()
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    (count > 0).then(|| sum / count as f64)
}

/// 1 − Var(returns − values) / Var(returns); `None` when the returns have no variance.
fn explained_variance(values: &[f32], returns: &[f32]) -> Option<f64> {
    let variance = |xs: &mut dyn Iterator<Item = f64>| {
        let xs: Vec<f64> = xs.collect();
        let m = xs.iter().sum::<f64>() / xs.len() as f64;
        xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len() as f64
    };
    let var_returns = variance(&mut returns.iter().map(|&r| f64::from(r)));
    if var_returns == 0.0 {
        return None;
    }
    let var_residual = variance(
        &mut returns
            .iter()
            .zip(values)
            .map(|(&r, &v)| f64::from(r) - f64::from(v)),
    );
    Some(1.0 - var_residual / var_returns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SyncVecEnv;
    use crate::probes::{ActionReward, ConstantReward};

    fn small() -> PpoConfig {
        PpoConfig {
            n_steps: 4,
            hidden_sizes: vec![8],
            ..PpoConfig::default()
        }
    }

    #[test]
    fn a_learner_can_move_to_another_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<Ppo>();
    }

    #[test]
    fn bad_shapes_and_configs_are_refused_before_any_work() {
        let bad = PpoConfig {
            gamma: 2.0,
            ..small()
        };
        assert!(matches!(
            Ppo::new(bad, 1, 2, 0),
            Err(PpoError::InvalidConfig(e)) if e.key == "gamma"
        ));
        assert!(matches!(
            Ppo::new(small(), 0, 2, 0),
            Err(PpoError::EmptySpace { .. })
        ));
        let mut ppo = Ppo::new(small(), 1, 3, 0).unwrap();
        let mut env = SyncVecEnv::from_fn(2, 0, |_| ActionReward::default());
        let err = ppo.train(&mut env, 8, |_| {}).unwrap_err();
        assert!(
            matches!(
                err,
                PpoError::ShapeMismatch {
                    what: "num_actions",
                    expected: 3,
                    found: 2
                }
            ),
            "{err}"
        );
        assert_eq!(ppo.updates(), 0);
        assert!(matches!(
            ppo.evaluate(&[0.0, 1.0], &[true; 3]),
            Err(PpoError::BatchShape(_))
        ));
        assert!(matches!(
            ppo.evaluate(&[0.0], &[false; 3]),
            Err(PpoError::NoLegalAction { env: 0 })
        ));
        assert_eq!(ppo.evaluate(&[], &[]).unwrap().values, Vec::<f32>::new());
    }

    #[test]
    fn training_counts_whole_rollouts_and_reports_every_update() {
        let mut ppo = Ppo::new(small(), 1, 1, 0).unwrap();
        let mut env = SyncVecEnv::from_fn(2, 0, |_| ConstantReward::default());
        let mut seen = Vec::new();
        // 2 copies × 4 steps = 8 per rollout: 20 steps round up to 3 updates.
        let stats = ppo.train(&mut env, 20, |s| seen.push(s.update)).unwrap();
        assert_eq!(seen, [1, 2, 3]);
        assert_eq!((ppo.updates(), ppo.env_steps()), (3, 24));
        assert_eq!(stats[2].episodes, 8);
        assert_eq!(stats[2].mean_episode_length, Some(1.0));
    }

    #[test]
    fn a_session_continues_its_episodes_across_updates() {
        use crate::probes::DiscountedReward;
        // Two-step episodes and one-step rollouts: every episode spans two updates, so a
        // session that reset between updates would never finish one.
        let config = PpoConfig {
            n_steps: 1,
            n_minibatches: 1,
            ..small()
        };
        let mut ppo = Ppo::new(config, 1, 1, 0).unwrap();
        let mut env = SyncVecEnv::from_fn(2, 0, |_| DiscountedReward::default());
        let mut session = ppo.start_training(&mut env).unwrap();
        let first = ppo.update(&mut env, &mut session).unwrap();
        let second = ppo.update(&mut env, &mut session).unwrap();
        assert_eq!((first.episodes, second.episodes), (0, 2));
        assert_eq!(second.mean_episode_length, Some(2.0));
        let mut other = SyncVecEnv::from_fn(3, 0, |_| DiscountedReward::default());
        assert!(matches!(
            ppo.update(&mut other, &mut session),
            Err(PpoError::ShapeMismatch { .. }) | Err(PpoError::InvalidConfig(_))
        ));
    }
}
