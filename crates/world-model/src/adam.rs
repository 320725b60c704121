//! Adam on the host, fused: one pass per weight tensor instead of burn's dozen tensor ops, each
//! with its own allocation (the optimizer was an eighth of the plain step and a quarter of the
//! factored one).
//!
//! The update is burn 0.22's `Adam` (no weight decay, no AMSGrad) operation for operation, in
//! f32: m ← β₁m + (1 − β₁)g, v ← β₂v + (1 − β₂)g², then with t the parameter's step count,
//! c₂ = √(1 − β₂ᵗ), w ← w − lr · (m · c₂/(1 − β₁ᵗ)) / (√v + ε·c₂). The moments and the step
//! count are per weight tensor, as burn keys them by parameter: a tensor whose shape changes
//! (the trainable identity table after the vocabulary grew) starts again from t = 0, as the
//! new parameter would in burn.

use crate::AttentionConfig;
use crate::dense::Weights;
use crate::helper::{Helper, fork};

/// One weight tensor's moments and step count.
#[derive(Clone, Debug, Default)]
struct Moments {
    first: Vec<f32>,
    second: Vec<f32>,
    time: i32,
}

/// The Adam optimizer over the attention model's weights.
#[derive(Clone, Debug)]
pub(crate) struct Adam {
    /// The config's betas and ε (the learning rate comes with each step).
    rule: Rule,
    /// Per weight tensor, in [`Weights::tensors_mut`] order.
    moments: Vec<Moments>,
}

impl Adam {
    /// A fresh optimizer with the config's betas and ε.
    pub fn new(config: &AttentionConfig) -> Self {
        Self {
            rule: Rule {
                beta_1: config.adam_betas.0 as f32,
                beta_2: config.adam_betas.1 as f32,
                epsilon: config.adam_eps as f32,
                lr: 0.0,
            },
            moments: Vec::new(),
        }
    }

    /// One step on `weights` with gradients `grads` (the same shapes) at learning rate `lr`;
    /// with a `helper`, about half of the parameters are updated on it (each tensor's update
    /// is the same arithmetic on either thread).
    pub fn step(
        &mut self,
        lr: f64,
        weights: &mut Weights,
        grads: Weights,
        helper: Option<&Helper>,
    ) {
        let rule = Rule {
            lr: lr as f32,
            ..self.rule
        };
        let mut tensors = weights.tensors_mut();
        let mut grads = grads.into_tensors();
        assert_eq!(tensors.len(), grads.len(), "a gradient per weight tensor");
        self.moments.resize_with(tensors.len(), Moments::default);
        let mut moved = vec![false; tensors.len()];
        let remote = helper.map(|helper| {
            // The helper's share: whole tensors, moved there and back, largest first onto
            // the lighter side.
            let mut order: Vec<usize> = (0..tensors.len()).collect();
            order.sort_by_key(|&i| std::cmp::Reverse(tensors[i].len()));
            let (mut here, mut there) = (0, 0);
            let mut share = Vec::new();
            for i in order {
                if there < here {
                    moved[i] = true;
                    there += tensors[i].len();
                    share.push((
                        i,
                        std::mem::take(&mut *tensors[i]),
                        std::mem::take(&mut grads[i]),
                        std::mem::take(&mut self.moments[i]),
                    ));
                } else {
                    here += tensors[i].len();
                }
            }
            fork(Some(helper), move || {
                for (_, w, g, state) in &mut share {
                    rule.update(w, g, state);
                }
                share
            })
        });
        for (((w, g), state), moved) in tensors
            .iter_mut()
            .zip(&grads)
            .zip(&mut self.moments)
            .zip(moved)
        {
            if !moved {
                rule.update(w, g, state);
            }
        }
        if let Some(remote) = remote {
            for (i, w, _, state) in remote.wait() {
                *tensors[i] = w;
                self.moments[i] = state;
            }
        }
    }
}

/// Adam's update rule with its constants.
#[derive(Clone, Copy, Debug)]
struct Rule {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    lr: f32,
}

impl Rule {
    /// One step of one weight tensor `w` with gradient `g` and moments `state`.
    fn update(&self, w: &mut [f32], g: &[f32], state: &mut Moments) {
        assert_eq!(w.len(), g.len(), "a gradient has its weight's shape");
        let (b1, b2, lr) = (self.beta_1, self.beta_2, self.lr);
        if state.first.len() != w.len() {
            *state = Moments {
                first: vec![0.0; w.len()],
                second: vec![0.0; w.len()],
                time: 0,
            };
        }
        state.time += 1;
        let c2 = (1.0 - b2.powi(state.time)).sqrt();
        let combined = c2 / (1.0 - b1.powi(state.time));
        let eps = self.epsilon * c2;
        let (f1, f2) = (1.0 - b1, 1.0 - b2);
        for (((w, &g), m), v) in w
            .iter_mut()
            .zip(g)
            .zip(&mut state.first)
            .zip(&mut state.second)
        {
            *m = *m * b1 + g * f1;
            *v = *v * b2 + g * g * f2;
            *w -= (*m * combined) / (v.sqrt() + eps) * lr;
        }
    }
}

#[cfg(test)]
mod tests {
    use burn::optim::{AdamConfig, Optimizer};
    use burn::tensor::{Device, Tensor, TensorData};

    use super::*;

    #[test]
    fn the_host_update_is_burns_adam() {
        let config = AttentionConfig {
            identity_dim: 4,
            d_hidden: 8,
            d_k: 8,
            ..AttentionConfig::default()
        };
        let mut weights = Weights::init(&config, 1, None);
        let burn = AdamConfig::new()
            .with_beta_1(config.adam_betas.0 as f32)
            .with_beta_2(config.adam_betas.1 as f32)
            .with_epsilon(config.adam_eps as f32)
            .build();
        let device = Device::flex();
        let tensor =
            |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [v.len()]), &device);
        let mut burn_weights: Vec<Tensor<1>> = weights.tensors().into_iter().map(tensor).collect();
        let mut burn_states = vec![None; burn_weights.len()];
        let mut host = Adam::new(&config);
        for step in 0..6 {
            // Gradients of all magnitudes and signs, some exactly zero.
            let mut grads = weights.clone();
            for (k, g) in grads.tensors_mut().into_iter().enumerate() {
                for (i, x) in g.iter_mut().enumerate() {
                    let j = (i * 31 + k * 7 + step * 13) % 17;
                    *x = if j == 0 {
                        0.0
                    } else {
                        (j as f32 - 8.5) * 10f32.powi(step as i32 % 3 - 2)
                    };
                }
            }
            host.step(1e-3, &mut weights, grads.clone(), None);
            for ((w, state), g) in burn_weights
                .iter_mut()
                .zip(&mut burn_states)
                .zip(grads.tensors())
            {
                let (next, next_state) = burn.step(1e-3, w.clone(), tensor(g), state.take());
                *w = next;
                *state = next_state;
            }
        }
        for (host, burn) in weights.tensors().into_iter().zip(burn_weights) {
            let burn = burn.into_data().try_into_vec::<f32>().unwrap();
            assert_eq!(host, &burn[..], "the host update differs from burn's");
        }
    }

    #[test]
    fn the_update_is_the_same_on_two_threads() {
        let config = AttentionConfig::default();
        let ids = [mead_abstraction::Identity(1), mead_abstraction::Identity(4)];
        let mut one = Weights::init(&config, 3, Some(&ids));
        let mut two = one.clone();
        let (mut alone, mut shared) = (Adam::new(&config), Adam::new(&config));
        let helper = Helper::spawn();
        for step in 0..3 {
            let mut grads = one.clone();
            for (k, g) in grads.tensors_mut().into_iter().enumerate() {
                for (i, x) in g.iter_mut().enumerate() {
                    *x = ((i * 7 + k * 3 + step) % 11) as f32 - 5.0;
                }
            }
            alone.step(1e-3, &mut one, grads.clone(), None);
            shared.step(1e-3, &mut two, grads, Some(&helper));
        }
        assert_eq!(one.tensors(), two.tensors());
    }

    #[test]
    fn a_tensor_that_changes_shape_starts_over() {
        let config = AttentionConfig {
            identity_dim: 2,
            d_hidden: 4,
            d_k: 4,
            ..AttentionConfig::default()
        };
        let ids = [mead_abstraction::Identity(1)];
        let mut weights = Weights::init(&config, 1, Some(&ids));
        let mut adam = Adam::new(&config);
        let grads = weights.clone();
        adam.step(1e-2, &mut weights, grads.clone(), None);
        adam.step(1e-2, &mut weights, grads.clone(), None);
        assert_eq!(adam.moments[12].time, 2);
        // The table grows by one identity: its moments restart, the others go on.
        let more = [mead_abstraction::Identity(1), mead_abstraction::Identity(2)];
        let mut grown = Weights::init(&config, 1, Some(&more));
        let grads = grown.clone();
        adam.step(1e-2, &mut grown, grads.clone(), None);
        assert_eq!((adam.moments[0].time, adam.moments[12].time), (3, 1));
    }
}
