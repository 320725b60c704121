//! One Dreamer training step: the world model on a replayed batch, then the actor and the
//! critic on trajectories imagined from its posterior states.

use std::time::Instant;

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::activation::{log_sigmoid, sigmoid, softmax};
use burn::tensor::{Int, Tensor, TensorData};

use crate::clip::clip_global_norm;
use crate::dreamer::Dreamer;
use crate::dreamer::dist::{
    kl, mixed_log_probs, read, sample_index, sample_one_hot, sample_straight_through, symlog,
};
use crate::dreamer::learner::{argmax, policy_probs};
use crate::dreamer::replay::{Batch, Replay};

/// A bug planted on purpose, to show that a probe catches it (set only by the probes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) enum Sabotage {
    /// The λ-returns and loss weights ignore the continue head (as if no episode ended).
    IgnoreContinue,
    /// The actor's advantages have the wrong sign.
    FlipAdvantage,
}

/// One training step's losses and where its time went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainStep {
    /// The world model's loss.
    pub model_loss: f64,
    /// The actor's loss.
    pub actor_loss: f64,
    /// The critic's loss.
    pub critic_loss: f64,
    /// The actor's mean entropy over the imagined steps.
    pub actor_entropy: f64,
    /// Seconds in the world model's forward, backward and Adam step.
    pub world_model_seconds: f64,
    /// Seconds imagining.
    pub imagination_seconds: f64,
    /// Seconds in the actor's and critic's losses and steps.
    pub actor_critic_seconds: f64,
}

/// The posterior states imagination starts from (plain device): h, z and whether each
/// start's episode goes on.
struct Starts {
    h: Tensor<2>,
    z: Tensor<2>,
    conts: Vec<f32>,
}

/// An imagined batch of trajectories, on the host where the returns are computed.
pub(crate) struct Imagined {
    /// The features of steps 0..=H, `[(H + 1) · n, F]`, row k·n + i (plain device).
    feats: Vec<Tensor<2>>,
    /// The actions taken at steps 0..H, row k·n + i.
    actions: Vec<i64>,
    /// The legal actions (1.0) the actor was masked to at steps 0..H.
    legal: Vec<f32>,
    /// Predicted rewards and continue probabilities of steps 1..=H, row (k−1)·n + i.
    rewards: Vec<f32>,
    conts: Vec<f32>,
    /// The continue flags of the start states.
    start_conts: Vec<f32>,
}

/// −[y log σ(x) + (1 − y) log σ(−x)], summed over the columns: `[R]`.
fn bce(logits: Tensor<2>, targets: Tensor<2>) -> Tensor<1> {
    let r = logits.dims()[0];
    let pos = log_sigmoid(logits.clone()) * targets.clone();
    let neg = log_sigmoid(logits.neg()) * targets.neg().add_scalar(1.0);
    (pos + neg).sum_dim(1).neg().reshape([r])
}

/// log of the actor's masked, uniform-mixed distribution, `[R, A]` (illegal actions at
/// log 1e-30, so their entropy terms vanish).
fn masked_log_policy(logits: Tensor<2>, legal: Tensor<2>, unimix: f64) -> Tensor<2> {
    let count = legal.clone().sum_dim(1).clamp_min(1.0);
    let masked = logits + legal.clone().sub_scalar(1.0).mul_scalar(1e9);
    let uniform = legal / count;
    (softmax(masked, 1).mul_scalar(1.0 - unimix) + uniform.mul_scalar(unimix))
        .clamp_min(1e-30)
        .log()
}

/// The λ-returns `[H · n]` (row k·n + i for steps 0..H) from the values of steps 0..=H,
/// the rewards and continue probabilities of steps 1..=H: R_H = v_H, R_k = r_{k+1} +
/// γ c_{k+1} ((1 − λ) v_{k+1} + λ R_{k+1}).
pub(crate) fn lambda_returns(
    values: &[f32],
    rewards: &[f32],
    conts: &[f32],
    n: usize,
    gamma: f64,
    lambda: f64,
) -> Vec<f32> {
    let h = rewards.len() / n;
    let (gamma, lambda) = (gamma as f32, lambda as f32);
    let mut out = vec![0.0; h * n];
    for i in 0..n {
        let mut next = values[h * n + i];
        for k in (0..h).rev() {
            let (r, c, v) = (
                rewards[k * n + i],
                conts[k * n + i],
                values[(k + 1) * n + i],
            );
            next = r + gamma * c * ((1.0 - lambda) * v + lambda * next);
            out[k * n + i] = next;
        }
    }
    out
}

/// The loss weight of each imagined step: w_0 = c_0, w_k = w_{k−1} γ c_k (the probability,
/// discounted, that the trajectory is still going at step k).
fn weights(start_conts: &[f32], conts: &[f32], n: usize, horizon: usize, gamma: f64) -> Vec<f32> {
    let mut w = vec![0.0; horizon * n];
    for i in 0..n {
        let mut acc = start_conts[i];
        for k in 0..horizon {
            if k > 0 {
                acc *= gamma as f32 * conts[(k - 1) * n + i];
            }
            w[k * n + i] = acc;
        }
    }
    w
}

/// Collects a module's float parameters, in visiting order.
struct Collect(Vec<TensorData>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.push(param.val().inner().into_data());
    }
}

/// Moves every parameter a `fraction` of the way to the collected one.
struct Mix {
    values: std::vec::IntoIter<TensorData>,
    fraction: f64,
}

impl ModuleMapper for Mix {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let data = self.values.next().expect("the same module shape");
        let f = self.fraction;
        param.map(|t| {
            let target = Tensor::<D>::from_data(data, &t.device());
            t.mul_scalar(1.0 - f) + target.mul_scalar(f)
        })
    }
}

impl Dreamer {
    /// One training step on a batch drawn from `replay`.
    pub(crate) fn train_step(&mut self, replay: &Replay) -> TrainStep {
        let batch = replay.sample(
            self.config.batch_size,
            self.config.batch_length,
            &mut self.replay_rng,
        );
        let started = Instant::now();
        let (starts, model_loss) = self.world_model_step(&batch);
        self.weights_changed();
        let modelled = Instant::now();
        let imagined = self.imagine(starts);
        let dreamt = Instant::now();
        let (actor_loss, critic_loss, actor_entropy) = self.actor_critic_step(&imagined);
        self.weights_changed();
        self.count_train_step();
        TrainStep {
            model_loss,
            actor_loss,
            critic_loss,
            actor_entropy,
            world_model_seconds: (modelled - started).as_secs_f64(),
            imagination_seconds: (dreamt - modelled).as_secs_f64(),
            actor_critic_seconds: dreamt.elapsed().as_secs_f64(),
        }
    }

    /// The world model's loss on `batch`, one Adam step; returns the posterior states to
    /// imagine from and the loss.
    fn world_model_step(&mut self, batch: &Batch) -> (Starts, f64) {
        let dims = self.dims;
        let dev = self.device.clone();
        let (b, t) = (self.config.batch_size, self.config.batch_length);
        let (rows, d, a) = (batch.rows, dims.obs, dims.actions);
        let (s, c, e) = (dims.stoch, dims.classes, dims.embed);
        let mix = self.config.unimix;
        let obs = Tensor::<2>::from_data(TensorData::new(batch.obs.clone(), [rows, d]), &dev);
        let embed = self.wm.encode(obs).reshape([b, t, e]);
        let prev =
            Tensor::<3>::from_data(TensorData::new(batch.prev_actions.clone(), [b, t, a]), &dev);
        let keep: Vec<f32> = batch
            .firsts
            .iter()
            .map(|&f| if f { 0.0 } else { 1.0 })
            .collect();
        let keep = Tensor::<3>::from_data(TensorData::new(keep, [b, t, 1]), &dev);
        let mut h = Tensor::<2>::zeros([b, dims.deter], &dev);
        let mut z = Tensor::<2>::zeros([b, dims.latent()], &dev);
        let (mut hs, mut zs, mut posts) = (vec![], vec![], vec![]);
        for step in 0..t {
            let at = |x: &Tensor<3>, w: usize| x.clone().narrow(1, step, 1).reshape([b, w]);
            let k = at(&keep, 1);
            h = self.wm.step(h * k.clone(), z * k, at(&prev, a));
            let post = mixed_log_probs(
                self.wm
                    .posterior(h.clone(), at(&embed, e))
                    .reshape([b, s, c]),
                mix,
            );
            z = sample_straight_through(post.clone(), &mut self.latent_rng);
            hs.push(h.clone());
            zs.push(z.clone());
            posts.push(post);
        }
        let h_all = Tensor::stack::<3>(hs, 1).reshape([rows, dims.deter]);
        let z_all = Tensor::stack::<3>(zs, 1).reshape([rows, dims.latent()]);
        let post = Tensor::stack::<4>(posts, 1).reshape([rows, s, c]);
        // The prior depends on h alone: one pass over every step.
        let prior = mixed_log_probs(self.wm.prior(h_all.clone()).reshape([rows, s, c]), mix);
        let feat = Tensor::cat(vec![h_all.clone(), z_all.clone()], 1);

        let out = self.wm.decode(feat.clone());
        let target: Vec<f32> = batch.obs.iter().map(|&x| symlog(x)).collect();
        let target = Tensor::<2>::from_data(TensorData::new(target, [rows, d]), &dev);
        let recon = (out.clone().narrow(1, 0, d) - target)
            .square()
            .sum_dim(1)
            .reshape([rows]);
        let masks = Tensor::<2>::from_data(TensorData::new(batch.masks.clone(), [rows, a]), &dev);
        let mask_loss = bce(out.narrow(1, d, a), masks);
        let reward_loss = self.twohot.loss(
            self.wm.reward(feat.clone()),
            &self.twohot.targets(&batch.rewards),
        );
        let conts = Tensor::<2>::from_data(TensorData::new(batch.conts.clone(), [rows, 1]), &dev);
        let cont_loss = bce(self.wm.cont(feat), conts);
        let free = self.config.free_nats;
        let dyn_loss = kl(post.clone().detach(), prior.clone()).clamp_min(free);
        let rep_loss = kl(post, prior.detach()).clamp_min(free);
        let loss = (recon + mask_loss + reward_loss + cont_loss).mean()
            + dyn_loss.mean().mul_scalar(self.config.dyn_scale)
            + rep_loss.mean().mul_scalar(self.config.rep_scale);
        let value = f64::from(read(loss.clone().detach())[0]);
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.wm);
        clip_global_norm(&self.wm, &mut grads, self.config.model_grad_clip);
        self.wm = self
            .wm_opt
            .step(self.config.model_lr, self.wm.clone(), grads);

        let picked: Vec<usize> = match self.config.imagination_starts {
            Some(k) if k < rows => (0..k).map(|i| i * rows / k).collect(),
            _ => (0..rows).collect(),
        };
        let index = Tensor::<1, Int>::from_data(
            TensorData::new(
                picked.iter().map(|&i| i as i64).collect::<Vec<_>>(),
                [picked.len()],
            ),
            &dev.clone().inner(),
        );
        let starts = Starts {
            h: h_all.inner().select(0, index.clone()),
            z: z_all.inner().select(0, index),
            conts: picked.iter().map(|&i| batch.conts[i]).collect(),
        };
        (starts, value)
    }

    /// `horizon` steps from `starts` with the prior and the actor (its samples masked to
    /// the decoder's predicted legal actions), on the plain device.
    fn imagine(&mut self, starts: Starts) -> Imagined {
        let dims = self.dims;
        let (d, a, s, c) = (dims.obs, dims.actions, dims.stoch, dims.classes);
        let n = starts.conts.len();
        let horizon = self.config.horizon;
        let unimix = self.config.unimix;
        let (wm, actor) = self.inference().clone();
        let device = starts.h.device();
        let (mut h, mut z) = (starts.h, starts.z);
        let mut feats = vec![Tensor::cat(vec![h.clone(), z.clone()], 1)];
        let (mut actions, mut legal_all) = (Vec::with_capacity(horizon * n), vec![]);
        for k in 0..horizon {
            let logits = read(actor.forward(feats[k].clone()));
            let mask_logits = read(wm.decode(feats[k].clone()).narrow(1, d, a));
            let mut onehot = vec![0.0f32; n * a];
            for i in 0..n {
                let row = &mask_logits[i * a..(i + 1) * a];
                let mut legal: Vec<bool> = row.iter().map(|&x| x > 0.0).collect();
                if !legal.contains(&true) {
                    legal[argmax(row)] = true;
                }
                let probs = policy_probs(&logits[i * a..(i + 1) * a], &legal, unimix);
                let action = sample_index(&probs, &mut self.imagine_rng);
                onehot[i * a + action] = 1.0;
                actions.push(action as i64);
                legal_all.extend(legal.iter().map(|&l| f32::from(u8::from(l))));
            }
            let onehot = Tensor::<2>::from_data(TensorData::new(onehot, [n, a]), &device);
            h = wm.step(h, z, onehot);
            let prior = mixed_log_probs(wm.prior(h.clone()).reshape([n, s, c]), unimix);
            let sample = sample_one_hot(&read(prior.exp()), c, &mut self.imagine_rng);
            z = Tensor::<2>::from_data(TensorData::new(sample, [n, s * c]), &device);
            feats.push(Tensor::cat(vec![h.clone(), z.clone()], 1));
        }
        let later = Tensor::cat(feats[1..].to_vec(), 0);
        let rewards = self.twohot.decode(wm.reward(later.clone()));
        let conts = read(sigmoid(wm.cont(later)));
        Imagined {
            feats,
            actions,
            legal: legal_all,
            rewards,
            conts,
            start_conts: starts.conts,
        }
    }

    /// The actor's and the critic's losses on `imagined`, one Adam step each, then the slow
    /// critic's move; returns the actor's and critic's losses and the mean entropy.
    pub(crate) fn actor_critic_step(&mut self, imagined: &Imagined) -> (f64, f64, f64) {
        let cfg = &self.config;
        let (gamma, lambda, horizon) = (cfg.gamma, cfg.lambda, cfg.horizon);
        let n = imagined.start_conts.len();
        let a = self.dims.actions;
        let all = Tensor::cat(imagined.feats.clone(), 0);
        let values = self.twohot.decode(self.critic.valid().forward(all.clone()));
        let conts = if self.sabotage == Some(Sabotage::IgnoreContinue) {
            vec![1.0; imagined.conts.len()]
        } else {
            imagined.conts.clone()
        };
        let returns = lambda_returns(&values, &imagined.rewards, &conts, n, gamma, lambda);
        let w = weights(&imagined.start_conts, &conts, n, horizon, gamma);
        let scale = self.scale.update(&returns, cfg.return_decay) as f32;
        let sign = if self.sabotage == Some(Sabotage::FlipAdvantage) {
            -1.0
        } else {
            1.0
        };
        let advantages: Vec<f32> = returns
            .iter()
            .zip(&values)
            .map(|(r, v)| sign * (r - v) / scale)
            .collect();
        let dev = self.device.clone();
        let rows = horizon * n;
        let vector = |xs: Vec<f32>| Tensor::<1>::from_data(TensorData::new(xs, [rows]), &dev);
        // Steps 0..H, the ones the actor acted in and the critic is trained on.
        let first = all.narrow(0, 0, rows);
        let inputs = first.clone().autodiff();

        let legal =
            Tensor::<2>::from_data(TensorData::new(imagined.legal.clone(), [rows, a]), &dev);
        let logp = masked_log_policy(self.actor.forward(inputs.clone()), legal, cfg.unimix);
        let chosen =
            Tensor::<2, Int>::from_data(TensorData::new(imagined.actions.clone(), [rows, 1]), &dev);
        let chosen = logp.clone().gather(1, chosen).reshape([rows]);
        let entropy = (logp.clone().exp() * logp).sum_dim(1).neg().reshape([rows]);
        let weight = vector(w.clone());
        let actor_loss = (weight.clone()
            * (chosen * vector(advantages) + entropy.clone().mul_scalar(cfg.entropy)))
        .mean()
        .neg();
        let entropy = f64::from(read(entropy.mean().detach())[0]);
        let actor_value = f64::from(read(actor_loss.clone().detach())[0]);
        let mut grads = GradientsParams::from_grads(actor_loss.backward(), &self.actor);
        clip_global_norm(&self.actor, &mut grads, cfg.actor_critic_grad_clip);
        self.actor = self.actor_opt.step(cfg.actor_lr, self.actor.clone(), grads);

        let slow_values = self.twohot.decode(self.slow.forward(first));
        let logits = self.critic.forward(inputs);
        let critic_loss = (weight
            * (self
                .twohot
                .loss(logits.clone(), &self.twohot.targets(&returns))
                + self
                    .twohot
                    .loss(logits, &self.twohot.targets(&slow_values))
                    .mul_scalar(cfg.slow_reg)))
        .mean();
        let critic_value = f64::from(read(critic_loss.clone().detach())[0]);
        let mut grads = GradientsParams::from_grads(critic_loss.backward(), &self.critic);
        clip_global_norm(&self.critic, &mut grads, cfg.actor_critic_grad_clip);
        self.critic = self
            .critic_opt
            .step(cfg.critic_lr, self.critic.clone(), grads);

        let mut collect = Collect(Vec::new());
        self.critic.visit(&mut collect);
        let mut mix = Mix {
            values: collect.0.into_iter(),
            fraction: self.config.slow_fraction,
        };
        self.slow = self.slow.clone().map(&mut mix);
        (actor_value, critic_value, entropy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambda_returns_of_a_known_chain() {
        // Two starts, horizon 2: rewards 1 each step, all continuing, values 0 but the last.
        let values = [0.0, 0.0, 0.0, 0.0, 10.0, 20.0];
        let rewards = [1.0, 1.0, 1.0, 1.0];
        let conts = [1.0, 1.0, 1.0, 0.0];
        let (g, l) = (0.9, 1.0);
        let r = lambda_returns(&values, &rewards, &conts, 2, g, l);
        // λ = 1: Monte-Carlo returns bootstrapped from the last value.
        let want0 = 1.0 + 0.9 * (1.0 + 0.9 * 10.0);
        let want1 = 1.0 + 0.9 * (1.0 + 0.0 * 20.0);
        assert!(
            (r[0] - want0).abs() < 1e-5 && (r[1] - want1).abs() < 1e-5,
            "{r:?}"
        );
        assert!((r[2] - (1.0 + 0.9 * 10.0)).abs() < 1e-5 && (r[3] - 1.0).abs() < 1e-5);
        let w = weights(&[1.0, 1.0], &conts, 2, 2, g);
        assert_eq!(w, vec![1.0, 1.0, 0.9, 0.9]);
    }
}
