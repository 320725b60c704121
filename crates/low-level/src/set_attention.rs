//! The set-attention actor-critic ([`Network::SetAttention`](crate::Network)): a small
//! pre-norm transformer encoder over a padded set of item vectors, with padding masked out of
//! the attention, learned slot embeddings, per-slot actor logits and a critic on the mean of
//! the present items' encodings.
//!
//! Weights start orthogonal (drawn on the host from the learner's ChaCha stream, as the MLP's):
//! gain 1 for the item embedding, the attention projections and the feed-forward output, √2
//! for the feed-forward and critic hidden layers, 0.01 for the actor (an almost uniform first
//! policy) and 1 for the value; biases start at 0 and layer norms at the identity.

use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear};
use burn::tensor::activation::{relu, softmax};
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::rng::ComponentRng;

use crate::SetAttentionConfig;
use crate::init::orthogonal;
use crate::network::layer;

/// The additive attention score of a padding key: its weight is exp(−1e9) = 0.
const PADDING_SCORE: f64 = -1.0e9;

/// One pre-norm encoder layer: x + MHA(LN(x)), then x + FF(LN(x)).
#[derive(Module, Debug)]
pub(crate) struct EncoderLayer {
    norm_attention: LayerNorm,
    query: Linear,
    key: Linear,
    value: Linear,
    out: Linear,
    norm_ff: LayerNorm,
    ff_in: Linear,
    ff_out: Linear,
    #[module(skip)]
    heads: usize,
}

impl EncoderLayer {
    pub(crate) fn init(
        config: &SetAttentionConfig,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        let d = config.d_model;
        let sqrt2 = std::f64::consts::SQRT_2;
        Self {
            norm_attention: LayerNormConfig::new(d).init(device),
            query: layer(rng, d, d, 1.0, device),
            key: layer(rng, d, d, 1.0, device),
            value: layer(rng, d, d, 1.0, device),
            out: layer(rng, d, d, 1.0, device),
            norm_ff: LayerNormConfig::new(d).init(device),
            ff_in: layer(rng, d, config.ff_dim, sqrt2, device),
            ff_out: layer(rng, config.ff_dim, d, 1.0, device),
            heads: config.heads,
        }
    }

    /// `x` is `[B, N, d]`; `key_bias` is `[B, 1, 1, N]`: 0 for an item, −1e9 for padding.
    pub(crate) fn forward(&self, x: Tensor<3>, key_bias: Tensor<4>) -> Tensor<3> {
        let [b, n, d] = x.dims();
        let (h, dh) = (self.heads, d / self.heads);
        // Linear layers run on [B·N, d] (a 3-D Linear re-packs its weight per batch element).
        let normed = self.norm_attention.forward(x.clone()).reshape([b * n, d]);
        let split = |t: Tensor<2>| t.reshape([b, n, h, dh]).swap_dims(1, 2);
        let q = split(self.query.forward(normed.clone()));
        let k = split(self.key.forward(normed.clone()));
        let v = split(self.value.forward(normed));
        let scores = q.matmul(k.transpose()).div_scalar((dh as f64).sqrt()) + key_bias;
        let attended = softmax(scores, 3)
            .matmul(v)
            .swap_dims(1, 2)
            .reshape([b * n, d]);
        let x = x + self.out.forward(attended).reshape([b, n, d]);
        let normed = self.norm_ff.forward(x.clone()).reshape([b * n, d]);
        let ff = self.ff_out.forward(relu(self.ff_in.forward(normed)));
        x + ff.reshape([b, n, d])
    }
}

/// The set-attention actor-critic as a burn module.
#[derive(Module, Debug)]
pub(crate) struct SetActorCritic {
    embed: Linear,
    /// `[N, d]`: one learned vector per slot, added to the slot's item embedding.
    slot_embedding: Param<Tensor<2>>,
    layers: Vec<EncoderLayer>,
    norm: LayerNorm,
    actor: Linear,
    critic_hidden: Linear,
    critic_out: Linear,
    #[module(skip)]
    slots: usize,
    #[module(skip)]
    choices: usize,
    #[module(skip)]
    d_model: usize,
}

impl SetActorCritic {
    /// Fresh weights drawn from `rng`, for `obs_dim / slots`-wide item vectors and
    /// `num_actions / slots` choices per slot (shapes checked by
    /// [`Network::validate_shape`](crate::Network::validate_shape)).
    pub fn init(
        config: &SetAttentionConfig,
        obs_dim: usize,
        num_actions: usize,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        let (n, d) = (config.slots, config.d_model);
        let item_dim = obs_dim / n;
        let choices = num_actions / n;
        let sqrt2 = std::f64::consts::SQRT_2;
        let embed = layer(rng, item_dim, d, 1.0, device);
        let slot_embedding = Param::from_tensor(Tensor::from_data(
            TensorData::new(orthogonal(rng, n, d, 1.0), [n, d]),
            device,
        ));
        let layers = (0..config.layers)
            .map(|_| EncoderLayer::init(config, rng, device))
            .collect();
        Self {
            embed,
            slot_embedding,
            layers,
            norm: LayerNormConfig::new(d).init(device),
            actor: layer(rng, d, choices, 0.01, device),
            critic_hidden: layer(rng, d, d, sqrt2, device),
            critic_out: layer(rng, d, 1, 1.0, device),
            slots: n,
            choices,
            d_model: d,
        }
    }

    /// The raw logits `[B, N × choices]` (slot-major) and the values `[B]` of observations
    /// `[B, N × item_dim]`.
    pub fn logits_and_values(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<1>) {
        let [b, _] = obs.dims();
        let (n, d) = (self.slots, self.d_model);
        let (x, present) = encode_items(
            &self.embed,
            &self.slot_embedding,
            &self.layers,
            &self.norm,
            obs,
            n,
        );
        let logits = self
            .actor
            .forward(x.clone().reshape([b * n, d]))
            .reshape([b, n * self.choices]);
        let weights = present.reshape([b, n, 1]);
        let count = weights.clone().sum_dim(1).clamp_min(1.0);
        let pooled = ((x * weights).sum_dim(1) / count).reshape([b, d]);
        let values = self
            .critic_out
            .forward(relu(self.critic_hidden.forward(pooled)))
            .reshape([b]);
        (logits, values)
    }
}

/// The set encoder's pass over observations `[B, N × item_dim]` of `slots` item vectors
/// (each ending in its presence flag): item embedding plus slot embedding, the encoder
/// layers with padding masked out as keys, the final norm. Returns the encodings `[B, N, d]`
/// and the presence flags `[B, N]`.
pub(crate) fn encode_items(
    embed: &Linear,
    slot_embedding: &Param<Tensor<2>>,
    layers: &[EncoderLayer],
    norm: &LayerNorm,
    obs: Tensor<2>,
    slots: usize,
) -> (Tensor<3>, Tensor<2>) {
    let [b, width] = obs.dims();
    let (n, f) = (slots, width / slots);
    let d = slot_embedding.dims()[1];
    let items = obs.reshape([b * n, f]);
    // The presence flag is each item vector's last value.
    let present = items.clone().narrow(1, f - 1, 1).reshape([b, n]);
    let slot = slot_embedding.val().unsqueeze_dim::<3>(0).expand([b, n, d]);
    let x = embed.forward(items).reshape([b, n, d]) + slot;
    let key_bias = present
        .clone()
        .sub_scalar(1.0)
        .mul_scalar(-PADDING_SCORE)
        .reshape([b, 1, 1, n]);
    let x = layers.iter().fold(x, |x, l| l.forward(x, key_bias.clone()));
    (norm.forward(x), present)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    const SLOTS: usize = 3;
    const ITEM: usize = 3;

    fn net() -> SetActorCritic {
        let config = SetAttentionConfig {
            slots: SLOTS,
            d_model: 8,
            heads: 2,
            layers: 2,
            ff_dim: 16,
        };
        SetActorCritic::init(
            &config,
            SLOTS * ITEM,
            SLOTS * 2,
            &mut component_rng(0, "t"),
            &Device::flex(),
        )
    }

    fn run(net: &SetActorCritic, obs: Vec<f32>) -> (Vec<f32>, Vec<f32>) {
        let rows = obs.len() / (SLOTS * ITEM);
        let x = Tensor::<2>::from_data(TensorData::new(obs, [rows, SLOTS * ITEM]), &Device::flex());
        let (logits, values) = net.logits_and_values(x);
        let read = |t: Tensor<2>| t.into_data().try_into_vec::<f32>().unwrap();
        (read(logits), read(values.reshape([rows, 1])))
    }

    #[test]
    fn padding_slots_do_not_change_the_items_logits_or_the_value() {
        let n = net();
        // Two items and a padding slot, whose features should not matter.
        let a = vec![0.5, -1.0, 1.0, 2.0, 0.3, 1.0, 0.0, 0.0, 0.0];
        let b = vec![0.5, -1.0, 1.0, 2.0, 0.3, 1.0, 9.0, -7.0, 0.0];
        let (la, va) = run(&n, a.clone());
        let (lb, vb) = run(&n, b);
        for (x, y) in la[..4].iter().zip(&lb[..4]) {
            assert!((x - y).abs() < 1e-5, "{la:?} vs {lb:?}");
        }
        assert!((va[0] - vb[0]).abs() < 1e-5, "{va:?} vs {vb:?}");
        // An item's features do matter.
        let mut c = a;
        c[0] = -3.0;
        let (lc, vc) = run(&n, c);
        assert!(
            la[..4]
                .iter()
                .zip(&lc[..4])
                .any(|(x, y)| (x - y).abs() > 1e-7)
        );
        assert_ne!(va, vc);
    }

    #[test]
    fn rows_of_a_batch_are_independent() {
        let n = net();
        let one = vec![0.5, -1.0, 1.0, 2.0, 0.3, 1.0, 0.0, 0.0, 0.0];
        let other = vec![1.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (l1, v1) = run(&n, one.clone());
        let (l2, v2) = run(&n, [one, other].concat());
        assert_eq!(l2.len(), 2 * SLOTS * 2);
        for (x, y) in l1.iter().zip(&l2) {
            assert!((x - y).abs() < 1e-5);
        }
        assert!((v1[0] - v2[0]).abs() < 1e-5);
    }

    #[test]
    fn the_first_policy_is_almost_uniform() {
        let (logits, _) = run(&net(), vec![0.5, -1.0, 1.0, 2.0, 0.3, 1.0, 0.0, 0.0, 0.0]);
        assert!(logits.iter().all(|l| l.abs() < 0.1), "{logits:?}");
    }
}
