//! The actor-critic networks: [`ActorCritic`] is either the MLP pair ([`MlpActorCritic`], the
//! default) or the set-attention encoder ([`SetActorCritic`](crate::set_attention::SetActorCritic))
//! chosen by [`Network`](crate::Network).
//!
//! In the MLP pair, actor and critic share no layers (CleanRL's default), so the value loss
//! cannot disturb the policy's features. Weights start orthogonal with gain √2 in hidden
//! layers, 0.01 in the policy's output layer (an almost uniform first policy) and 1 in the
//! value's; biases start at 0 ("the 37 implementation details of PPO", detail 2).

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::activation::{log_softmax, relu, tanh};
use burn::tensor::{Bool, Device, Tensor, TensorData};
use mead_abstraction::rng::ComponentRng;

use crate::init::orthogonal;
use crate::set_attention::SetActorCritic;
use crate::{Activation, Network, PpoConfig};

/// The logit given to masked actions: their probability is exp(−1e9) = 0, and unlike −∞ it
/// gives no NaN in the entropy (0 · −1e9 = 0).
pub(crate) const MASKED_LOGIT: f32 = -1.0e9;

/// The learner's network: the MLP pair or the set-attention encoder.
// One network per learner: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub(crate) enum ActorCritic {
    /// Two MLPs over the flat observation.
    Mlp(MlpActorCritic),
    /// A masked self-attention encoder over the observation read as a padded set.
    Set(SetActorCritic),
}

impl ActorCritic {
    /// Fresh weights of the network `config` names, drawn from `rng`.
    pub fn init(
        config: &PpoConfig,
        obs_dim: usize,
        num_actions: usize,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        match &config.network {
            Network::Mlp => Self::Mlp(MlpActorCritic::init(
                obs_dim,
                num_actions,
                &config.hidden_sizes,
                config.activation,
                rng,
                device,
            )),
            Network::SetAttention(set) => {
                Self::Set(SetActorCritic::init(set, obs_dim, num_actions, rng, device))
            }
        }
    }

    /// log π(a | s) over the masked distribution, `[B, num_actions]`, and V(s), `[B]`, in one
    /// pass: `illegal` is true where an action is masked out; those entries come out near
    /// −1e9 (probability 0).
    pub fn log_probs_and_values(
        &self,
        obs: Tensor<2>,
        illegal: Tensor<2, Bool>,
    ) -> (Tensor<2>, Tensor<1>) {
        let (logits, values) = match self {
            Self::Mlp(net) => (net.logits(obs.clone()), net.values(obs)),
            Self::Set(net) => net.logits_and_values(obs),
        };
        let log_probs = log_softmax(logits.mask_fill(illegal, MASKED_LOGIT), 1);
        (log_probs, values)
    }

    /// The state values V(s), `[B]`.
    pub fn values(&self, obs: Tensor<2>) -> Tensor<1> {
        match self {
            Self::Mlp(net) => net.values(obs),
            Self::Set(net) => net.logits_and_values(obs).1,
        }
    }
}

/// The actor-critic MLPs as a burn module.
#[derive(Module, Debug)]
pub(crate) struct MlpActorCritic {
    actor: Vec<Linear>,
    critic: Vec<Linear>,
    #[module(skip)]
    activation: Activation,
}

/// One `d_in → d_out` layer with orthogonal weights at `gain` and zero bias.
pub(crate) fn layer(
    rng: &mut ComponentRng,
    d_in: usize,
    d_out: usize,
    gain: f64,
    device: &Device,
) -> Linear {
    let weight = orthogonal(rng, d_in, d_out, gain);
    Linear {
        weight: Param::from_tensor(Tensor::from_data(
            TensorData::new(weight, [d_in, d_out]),
            device,
        )),
        bias: Some(Param::from_tensor(Tensor::from_data(
            TensorData::new(vec![0.0f32; d_out], [d_out]),
            device,
        ))),
    }
}

/// The layers of an MLP `d_in → hidden… → d_out`, the last with `out_gain`.
fn mlp_layers(
    rng: &mut ComponentRng,
    d_in: usize,
    hidden: &[usize],
    d_out: usize,
    out_gain: f64,
    device: &Device,
) -> Vec<Linear> {
    let widths: Vec<usize> = std::iter::once(d_in)
        .chain(hidden.iter().copied())
        .chain(std::iter::once(d_out))
        .collect();
    let last = widths.len() - 2;
    widths
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let gain = if i == last {
                out_gain
            } else {
                std::f64::consts::SQRT_2
            };
            layer(rng, w[0], w[1], gain, device)
        })
        .collect()
}

impl MlpActorCritic {
    /// Fresh weights drawn from `rng`: the actor first, then the critic.
    pub fn init(
        obs_dim: usize,
        num_actions: usize,
        hidden: &[usize],
        activation: Activation,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        let actor = mlp_layers(rng, obs_dim, hidden, num_actions, 0.01, device);
        let critic = mlp_layers(rng, obs_dim, hidden, 1, 1.0, device);
        Self {
            actor,
            critic,
            activation,
        }
    }

    fn run(&self, layers: &[Linear], obs: Tensor<2>) -> Tensor<2> {
        let last = layers.len() - 1;
        layers.iter().enumerate().fold(obs, |h, (i, l)| {
            let h = l.forward(h);
            match (i == last, self.activation) {
                (true, _) => h,
                (false, Activation::Tanh) => tanh(h),
                (false, Activation::Relu) => relu(h),
            }
        })
    }

    /// The policy's raw logits, `[B, num_actions]`, for observations `[B, obs_dim]`.
    pub fn logits(&self, obs: Tensor<2>) -> Tensor<2> {
        self.run(&self.actor, obs)
    }

    /// The state values V(s), `[B]`.
    pub fn values(&self, obs: Tensor<2>) -> Tensor<1> {
        let b = obs.dims()[0];
        self.run(&self.critic, obs).reshape([b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    fn net(device: &Device) -> ActorCritic {
        let mut rng = component_rng(0, "t");
        let config = PpoConfig {
            hidden_sizes: vec![8, 8],
            ..PpoConfig::default()
        };
        ActorCritic::init(&config, 3, 4, &mut rng, device)
    }

    fn rows(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    #[test]
    fn the_network_has_the_configured_shape() {
        let n = net(&Device::flex());
        // actor 3→8→8→4, critic 3→8→8→1
        assert_eq!(n.num_params(), (32 + 72 + 36) + (32 + 72 + 9));
    }

    #[test]
    fn masked_actions_get_probability_zero_and_the_rest_renormalise() {
        let device = Device::flex();
        let n = net(&device);
        let obs = Tensor::<2>::from_data(TensorData::new(vec![0.3f32, -1.0, 2.0], [1, 3]), &device);
        let none = Tensor::<2, Bool>::from_data(TensorData::new(vec![false; 4], [1, 4]), &device);
        let some = Tensor::<2, Bool>::from_data(
            TensorData::new(vec![true, false, true, false], [1, 4]),
            &device,
        );
        let full: Vec<f64> = rows(n.log_probs_and_values(obs.clone(), none).0)
            .iter()
            .map(|&l| f64::from(l).exp())
            .collect();
        let masked: Vec<f64> = rows(n.log_probs_and_values(obs, some).0)
            .iter()
            .map(|&l| f64::from(l).exp())
            .collect();
        assert!((full.iter().sum::<f64>() - 1.0).abs() < 1e-5);
        assert_eq!((masked[0], masked[2]), (0.0, 0.0));
        let kept = full[1] + full[3];
        assert!(
            (masked[1] - full[1] / kept).abs() < 1e-5,
            "{masked:?} {full:?}"
        );
        assert!((masked[3] - full[3] / kept).abs() < 1e-5);
    }
}
