//! One PPO update: `n_epochs` passes of shuffled minibatches over the rollout.

use burn::optim::GradientsParams;
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};
use mead_abstraction::rng::{ComponentRng, below};

use crate::clip::{clip_global_norm, global_norm};
use crate::network::ActorCritic;
use crate::rollout::{RolloutBuffer, illegal_tensor, obs_tensor};
use crate::{Ppo, PpoConfig};

/// An update's losses and diagnostics, means over its minibatches.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Losses {
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    pub grad_norm: f64,
    pub epochs: usize,
}

/// One minibatch of the rollout as tensors on the training device.
struct Minibatch {
    obs: Tensor<2>,
    illegal: Tensor<2, Bool>,
    /// `[B, 1]`: a_t, for the gather.
    actions: Tensor<2, Int>,
    old_log_probs: Tensor<1>,
    advantages: Tensor<1>,
    returns: Tensor<1>,
    old_values: Tensor<1>,
}

impl Minibatch {
    /// The transitions `rows` of `buffer`, with the advantages normalised over these rows if
    /// `normalize`.
    fn gather(buffer: &RolloutBuffer, rows: &[usize], normalize: bool, device: &Device) -> Self {
        let (d, a, n) = (buffer.obs_dim, buffer.num_actions, rows.len());
        let mut obs = Vec::with_capacity(n * d);
        let mut masks = Vec::with_capacity(n * a);
        for &r in rows {
            obs.extend_from_slice(&buffer.obs[r * d..(r + 1) * d]);
            masks.extend_from_slice(&buffer.masks[r * a..(r + 1) * a]);
        }
        let pick = |xs: &[f32]| -> Vec<f32> { rows.iter().map(|&r| xs[r]).collect() };
        let mut advantages = pick(&buffer.advantages);
        if normalize {
            normalise(&mut advantages);
        }
        let vector = |xs: Vec<f32>| Tensor::<1>::from_data(TensorData::new(xs, [n]), device);
        let actions: Vec<i64> = rows.iter().map(|&r| buffer.actions[r] as i64).collect();
        Self {
            obs: obs_tensor(&obs, d, device),
            illegal: illegal_tensor(&masks, a, device),
            actions: Tensor::from_data(TensorData::new(actions, [n, 1]), device),
            old_log_probs: vector(pick(&buffer.log_probs)),
            advantages: vector(advantages),
            returns: vector(pick(&buffer.returns)),
            old_values: vector(pick(&buffer.values)),
        }
    }
}

/// (x − mean) / (std + 1e-8), with the unbiased std (as `torch.std`).
fn normalise(xs: &mut [f32]) {
    let n = xs.len() as f64;
    let mean = xs.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0)
    } else {
        0.0
    };
    let std = var.sqrt();
    for x in xs {
        *x = ((f64::from(*x) - mean) / (std + 1e-8)) as f32;
    }
}

/// The PPO loss of one minibatch, and its diagnostics `[policy loss, value loss, entropy,
/// approx KL, clip fraction]` (detached).
fn ppo_loss(net: &ActorCritic, batch: &Minibatch, config: &PpoConfig) -> (Tensor<1>, Tensor<1>) {
    let rows = batch.old_log_probs.dims()[0];
    let clip = config.clip_coef;
    // The masked policy's log-probabilities, the chosen actions' and the entropy.
    let (log_probs, values) = net.log_probs_and_values(batch.obs.clone(), batch.illegal.clone());
    let new_log_probs = log_probs
        .clone()
        .gather(1, batch.actions.clone())
        .reshape([rows]);
    let entropy = (log_probs.clone().exp() * log_probs)
        .sum_dim(1)
        .neg()
        .mean();
    // The clipped surrogate objective.
    let log_ratio = new_log_probs - batch.old_log_probs.clone();
    let ratio = log_ratio.clone().exp();
    let surrogate = batch.advantages.clone().neg() * ratio.clone();
    let clipped_surrogate =
        batch.advantages.clone().neg() * ratio.clone().clamp(1.0 - clip, 1.0 + clip);
    let policy_loss = surrogate.max_pair(clipped_surrogate).mean();
    // The value loss, clipped around the rollout's values if asked.
    let value_loss = if config.clip_value_loss {
        let unclipped = (values.clone() - batch.returns.clone()).square();
        let clipped_values =
            batch.old_values.clone() + (values - batch.old_values.clone()).clamp(-clip, clip);
        let clipped = (clipped_values - batch.returns.clone()).square();
        unclipped.max_pair(clipped).mean().mul_scalar(0.5)
    } else {
        (values - batch.returns.clone())
            .square()
            .mean()
            .mul_scalar(0.5)
    };
    let loss = policy_loss.clone() - entropy.clone().mul_scalar(config.ent_coef)
        + value_loss.clone().mul_scalar(config.vf_coef);
    // Diagnostics.
    let (ratio, log_ratio) = (ratio.detach(), log_ratio.detach());
    let approx_kl = (ratio.clone().sub_scalar(1.0) - log_ratio).mean();
    let clip_fraction = ratio
        .sub_scalar(1.0)
        .abs()
        .greater_elem(clip)
        .float()
        .mean();
    let diagnostics = Tensor::cat(
        vec![
            policy_loss.detach(),
            value_loss.detach(),
            entropy.detach(),
            approx_kl,
            clip_fraction,
        ],
        0,
    );
    (loss, diagnostics)
}

/// Fisher–Yates with unbiased draws.
pub(crate) fn shuffle(order: &mut [usize], rng: &mut ComponentRng) {
    for i in (1..order.len()).rev() {
        let j = below(rng, (i + 1) as u32) as usize;
        order.swap(i, j);
    }
}

impl Ppo {
    /// Optimises the PPO objective on `buffer` (advantages computed) at `learning_rate`.
    pub(crate) fn optimise(&mut self, buffer: &RolloutBuffer, learning_rate: f64) -> Losses {
        let (config, device, net, optimizer, rng) = self.parts_mut();
        let minibatch = buffer.len() / config.n_minibatches;
        let mut order: Vec<usize> = (0..buffer.len()).collect();
        let mut sums = [0.0f64; 6];
        let mut count = 0usize;
        let mut epochs = 0;
        for _ in 0..config.n_epochs {
            shuffle(&mut order, rng);
            let mut epoch_kl = 0.0;
            for rows in order.chunks_exact(minibatch) {
                let batch = Minibatch::gather(buffer, rows, config.normalize_advantages, device);
                let (loss, diagnostics) = ppo_loss(net, &batch, config);
                let mut grads = GradientsParams::from_grads(loss.backward(), &*net);
                let grad_norm = match config.max_grad_norm {
                    Some(max_norm) => clip_global_norm(&*net, &mut grads, max_norm),
                    None => global_norm(&*net, &grads),
                };
                *net = optimizer.step(learning_rate, net.clone(), grads);
                let d = diagnostics
                    .into_data()
                    .try_into_vec::<f32>()
                    .expect("the diagnostics are f32");
                for (sum, value) in sums.iter_mut().zip(d.iter().map(|&x| f64::from(x))) {
                    *sum += value;
                }
                sums[5] += grad_norm;
                epoch_kl += f64::from(d[3]);
                count += 1;
            }
            epochs += 1;
            let epoch_kl = epoch_kl / config.n_minibatches as f64;
            if config.target_kl.is_some_and(|target| epoch_kl > target) {
                break;
            }
        }
        let mean = |i: usize| sums[i] / count.max(1) as f64;
        Losses {
            policy_loss: mean(0),
            value_loss: mean(1),
            entropy: mean(2),
            approx_kl: mean(3),
            clip_fraction: mean(4),
            grad_norm: mean(5),
            epochs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    #[test]
    fn normalised_advantages_have_zero_mean_and_unit_std() {
        let mut xs = [1.0f32, 2.0, 3.0, 10.0];
        normalise(&mut xs);
        let mean: f32 = xs.iter().sum::<f32>() / 4.0;
        let var: f32 = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 3.0;
        assert!(mean.abs() < 1e-6 && (var - 1.0).abs() < 1e-5, "{xs:?}");
    }

    #[test]
    fn a_shuffle_is_a_permutation() {
        let mut order: Vec<usize> = (0..50).collect();
        shuffle(&mut order, &mut component_rng(1, "t"));
        assert_ne!(order, (0..50).collect::<Vec<_>>());
        order.sort_unstable();
        assert_eq!(order, (0..50).collect::<Vec<_>>());
    }
}
