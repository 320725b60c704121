//! The rollout buffer and the collection of one rollout: `n_steps` steps of every copy under
//! the current policy.

use burn::tensor::{Bool, Device, Tensor, TensorData};
use mead_abstraction::rng::{ComponentRng, unit};

use crate::gae::{GaeInputs, gae};
use crate::network::ActorCritic;
use crate::{PpoError, VecEnv, VecStep};

/// Everything one rollout saw, step-major: slot `t * num_envs + i` is copy `i` at step `t`.
#[derive(Clone, Debug)]
pub(crate) struct RolloutBuffer {
    pub n_steps: usize,
    pub num_envs: usize,
    pub obs_dim: usize,
    pub num_actions: usize,
    /// `[T·N × obs_dim]`: s_t.
    pub obs: Vec<f32>,
    /// `[T·N × num_actions]`: true where the action was legal in s_t.
    pub masks: Vec<bool>,
    /// a_t.
    pub actions: Vec<usize>,
    /// log π_old(a_t | s_t) over the masked distribution.
    pub log_probs: Vec<f32>,
    /// V_old(s_t).
    pub values: Vec<f32>,
    /// r_t.
    pub rewards: Vec<f32>,
    /// The step ended the episode inside the MDP.
    pub terminated: Vec<bool>,
    /// The step cut the episode short.
    pub truncated: Vec<bool>,
    /// V_old(final observation) where `truncated`, 0 elsewhere.
    pub final_values: Vec<f32>,
    /// `[N]`: V_old(s_T), the values of the observations after the rollout.
    pub last_values: Vec<f32>,
    /// Â_t, after [`compute_advantages`](Self::compute_advantages).
    pub advantages: Vec<f32>,
    /// R_t = Â_t + V_old(s_t), the value targets.
    pub returns: Vec<f32>,
}

impl RolloutBuffer {
    /// An empty buffer for `n_steps` steps of `num_envs` copies.
    pub fn new(n_steps: usize, num_envs: usize, obs_dim: usize, num_actions: usize) -> Self {
        let len = n_steps * num_envs;
        Self {
            n_steps,
            num_envs,
            obs_dim,
            num_actions,
            obs: vec![0.0; len * obs_dim],
            masks: vec![false; len * num_actions],
            actions: vec![0; len],
            log_probs: vec![0.0; len],
            values: vec![0.0; len],
            rewards: vec![0.0; len],
            terminated: vec![false; len],
            truncated: vec![false; len],
            final_values: vec![0.0; len],
            last_values: vec![0.0; num_envs],
            advantages: vec![0.0; len],
            returns: vec![0.0; len],
        }
    }

    /// The number of transitions, `n_steps × num_envs`.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Fills `advantages` and `returns` by GAE(γ, λ).
    pub fn compute_advantages(&mut self, gamma: f64, lambda: f64) {
        let inputs = GaeInputs {
            num_envs: self.num_envs,
            rewards: &self.rewards,
            values: &self.values,
            terminated: &self.terminated,
            truncated: &self.truncated,
            final_values: &self.final_values,
            last_values: &self.last_values,
        };
        (self.advantages, self.returns) = gae(&inputs, gamma, lambda);
    }
}

/// Undiscounted returns and lengths of the episodes in progress, and of those finished.
#[derive(Clone, Debug)]
pub(crate) struct EpisodeTracker {
    running_return: Vec<f64>,
    running_length: Vec<u64>,
    /// (return, length) of the episodes finished since the last [`take`](Self::take).
    finished: Vec<(f64, u64)>,
}

impl EpisodeTracker {
    pub fn new(num_envs: usize) -> Self {
        Self {
            running_return: vec![0.0; num_envs],
            running_length: vec![0; num_envs],
            finished: Vec::new(),
        }
    }

    fn record(&mut self, i: usize, reward: f32, done: bool) {
        self.running_return[i] += f64::from(reward);
        self.running_length[i] += 1;
        if done {
            self.finished
                .push((self.running_return[i], self.running_length[i]));
            self.running_return[i] = 0.0;
            self.running_length[i] = 0;
        }
    }

    /// The finished episodes, emptied.
    pub fn take(&mut self) -> Vec<(f64, u64)> {
        std::mem::take(&mut self.finished)
    }
}

/// `[rows, obs_dim]` observations on `device`.
pub(crate) fn obs_tensor(obs: &[f32], obs_dim: usize, device: &Device) -> Tensor<2> {
    let rows = obs.len() / obs_dim;
    Tensor::from_data(TensorData::new(obs.to_vec(), [rows, obs_dim]), device)
}

/// `[rows, num_actions]` "illegal" flags (the negated masks) on `device`.
pub(crate) fn illegal_tensor(
    masks: &[bool],
    num_actions: usize,
    device: &Device,
) -> Tensor<2, Bool> {
    let rows = masks.len() / num_actions;
    let illegal: Vec<bool> = masks.iter().map(|&legal| !legal).collect();
    Tensor::from_data(TensorData::new(illegal, [rows, num_actions]), device)
}

/// The masked log-probabilities `[rows × num_actions]` and values `[rows]` of a batch, read
/// back in one transfer.
pub(crate) fn policy_and_values(
    net: &ActorCritic,
    obs: &[f32],
    masks: &[bool],
    obs_dim: usize,
    num_actions: usize,
) -> (Vec<f32>, Vec<f32>) {
    let device = Device::flex();
    let rows = obs.len() / obs_dim;
    let x = obs_tensor(obs, obs_dim, &device);
    let (log_probs, values) =
        net.log_probs_and_values(x, illegal_tensor(masks, num_actions, &device));
    let values = values.reshape([rows, 1]);
    let both = Tensor::cat(vec![log_probs, values], 1)
        .into_data()
        .try_into_vec::<f32>()
        .expect("the network computes in f32");
    let width = num_actions + 1;
    let mut log_probs = Vec::with_capacity(rows * num_actions);
    let mut values = Vec::with_capacity(rows);
    for row in both.chunks_exact(width) {
        log_probs.extend_from_slice(&row[..num_actions]);
        values.push(row[num_actions]);
    }
    (log_probs, values)
}

/// V(s) of a batch of observations.
pub(crate) fn values_of(net: &ActorCritic, obs: &[f32], obs_dim: usize) -> Vec<f32> {
    net.values(obs_tensor(obs, obs_dim, &Device::flex()))
        .into_data()
        .try_into_vec::<f32>()
        .expect("the network computes in f32")
}

/// Draws one action from a row of masked log-probabilities by inverse transform sampling,
/// never returning a masked action. `None` if the mask allows nothing.
pub(crate) fn sample_action(
    log_probs: &[f32],
    mask: &[bool],
    rng: &mut ComponentRng,
) -> Option<usize> {
    let last_legal = mask.iter().rposition(|&legal| legal)?;
    let u = unit(rng);
    let mut cumulative = 0.0;
    for (action, (&log_prob, &legal)) in log_probs.iter().zip(mask).enumerate() {
        if legal {
            cumulative += f64::from(log_prob).exp();
            if u < cumulative {
                return Some(action);
            }
        }
    }
    // Rounding left the cumulative sum just under u.
    Some(last_legal)
}

/// The live state of the environment between rollouts.
#[derive(Clone, Debug)]
pub(crate) struct Collector {
    /// The observations and masks the next actions are chosen from.
    pub current: VecStep,
    pub episodes: EpisodeTracker,
}

impl Collector {
    /// Runs `buffer.n_steps` steps of every copy of `env` under `net` (an inference copy),
    /// sampling with `rng`, and fills `buffer` up to (not including) the advantages.
    pub fn collect<E: VecEnv + ?Sized>(
        &mut self,
        env: &mut E,
        net: &ActorCritic,
        buffer: &mut RolloutBuffer,
        rng: &mut ComponentRng,
    ) -> Result<(), PpoError> {
        let (n, d, a) = (buffer.num_envs, buffer.obs_dim, buffer.num_actions);
        let mut actions = vec![0usize; n];
        for t in 0..buffer.n_steps {
            let row = t * n;
            let (log_probs, values) =
                policy_and_values(net, &self.current.obs, &self.current.masks, d, a);
            for i in 0..n {
                let mask = &self.current.masks[i * a..(i + 1) * a];
                let lp = &log_probs[i * a..(i + 1) * a];
                let action =
                    sample_action(lp, mask, rng).ok_or(PpoError::NoLegalAction { env: i })?;
                actions[i] = action;
                buffer.actions[row + i] = action;
                buffer.log_probs[row + i] = lp[action];
            }
            buffer.obs[row * d..(row + n) * d].copy_from_slice(&self.current.obs);
            buffer.masks[row * a..(row + n) * a].copy_from_slice(&self.current.masks);
            buffer.values[row..row + n].copy_from_slice(&values);

            env.step(&actions, &mut self.current)?;

            buffer.rewards[row..row + n].copy_from_slice(&self.current.rewards);
            buffer.terminated[row..row + n].copy_from_slice(&self.current.terminated);
            buffer.truncated[row..row + n].copy_from_slice(&self.current.truncated);
            buffer.final_values[row..row + n].fill(0.0);
            let cut: Vec<usize> = (0..n).filter(|&i| self.current.truncated[i]).collect();
            if !cut.is_empty() {
                let final_obs: Vec<f32> = cut
                    .iter()
                    .flat_map(|&i| self.current.final_obs[i * d..(i + 1) * d].iter().copied())
                    .collect();
                for (&i, v) in cut.iter().zip(values_of(net, &final_obs, d)) {
                    buffer.final_values[row + i] = v;
                }
            }
            for i in 0..n {
                self.episodes
                    .record(i, self.current.rewards[i], self.current.done(i));
            }
        }
        buffer.last_values = values_of(net, &self.current.obs, d);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    #[test]
    fn sampling_follows_the_probabilities_and_never_picks_a_masked_action() {
        let mut rng = component_rng(3, "t");
        let log_probs = [0.2f32.ln(), -1.0e9, 0.8f32.ln()];
        let mask = [true, false, true];
        let mut counts = [0u32; 3];
        for _ in 0..10_000 {
            counts[sample_action(&log_probs, &mask, &mut rng).unwrap()] += 1;
        }
        assert_eq!(counts[1], 0);
        // 2000 expected, sd 40.
        assert!((counts[0] as i32 - 2000).abs() < 200, "{counts:?}");
        assert_eq!(sample_action(&log_probs, &[false; 3], &mut rng), None);
    }

    #[test]
    fn finished_episodes_are_reported_once() {
        let mut tracker = EpisodeTracker::new(2);
        tracker.record(0, 1.0, false);
        tracker.record(1, 5.0, true);
        tracker.record(0, 2.0, true);
        assert_eq!(tracker.take(), [(5.0, 1), (3.0, 2)]);
        assert!(tracker.take().is_empty());
    }
}
