//! Dreamer-v3's networks in burn: dense layers (linear, layer norm, SiLU), the GRU with a
//! normalised gate, the world model (set encoder over the item slots, RSSM, decoder,
//! reward and continue heads) and the actor's and critic's MLPs.
//!
//! Weights start orthogonal, drawn on the host from the learner's ChaCha stream; the reward
//! and critic heads' output layers start at zero (as Dreamer-v3), the actor's at gain 0.01
//! (an almost uniform first policy, as the PPO baseline's).

use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear};
use burn::tensor::activation::{sigmoid, silu, tanh};
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::rng::ComponentRng;

use crate::dreamer::DreamerConfig;
use crate::init::orthogonal;
use crate::network::layer;
use crate::set_attention::{EncoderLayer, encode_items};

/// Linear, layer norm, SiLU.
#[derive(Module, Debug)]
pub(crate) struct Dense {
    linear: Linear,
    norm: LayerNorm,
}

impl Dense {
    fn init(rng: &mut ComponentRng, d_in: usize, d_out: usize, device: &Device) -> Self {
        Self {
            linear: layer(rng, d_in, d_out, 1.0, device),
            norm: LayerNormConfig::new(d_out).init(device),
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        silu(self.norm.forward(self.linear.forward(x)))
    }
}

/// `layers` dense layers of `units`, then a linear output (`out_gain` 0: zeros).
#[derive(Module, Debug)]
pub(crate) struct Mlp {
    hidden: Vec<Dense>,
    out: Linear,
}

impl Mlp {
    pub fn init(
        rng: &mut ComponentRng,
        d_in: usize,
        (units, layers): (usize, usize),
        d_out: usize,
        out_gain: f64,
        device: &Device,
    ) -> Self {
        let hidden: Vec<Dense> = (0..layers)
            .map(|i| Dense::init(rng, if i == 0 { d_in } else { units }, units, device))
            .collect();
        let last = if layers == 0 { d_in } else { units };
        let out = if out_gain == 0.0 {
            Linear {
                weight: Param::from_tensor(Tensor::zeros([last, d_out], device)),
                bias: Some(Param::from_tensor(Tensor::zeros([d_out], device))),
            }
        } else {
            layer(rng, last, d_out, out_gain, device)
        };
        Self { hidden, out }
    }

    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let x = self.hidden.iter().fold(x, |x, d| d.forward(x));
        self.out.forward(x)
    }
}

/// Dreamer-v3's GRU: one linear layer over [input, h] with a layer norm, reset r, candidate
/// c = tanh(r ⊙ ĉ) and update u = σ(û − 1); h' = u ⊙ c + (1 − u) ⊙ h.
#[derive(Module, Debug)]
pub(crate) struct Gru {
    linear: Linear,
    norm: LayerNorm,
}

impl Gru {
    fn init(rng: &mut ComponentRng, d_in: usize, units: usize, device: &Device) -> Self {
        Self {
            linear: layer(rng, d_in + units, 3 * units, 1.0, device),
            norm: LayerNormConfig::new(3 * units).init(device),
        }
    }

    fn forward(&self, x: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let units = h.dims()[1];
        let parts = self
            .norm
            .forward(self.linear.forward(Tensor::cat(vec![x, h.clone()], 1)));
        let mut parts = parts.split(units, 1).into_iter();
        let (reset, cand, update) = (
            parts.next().expect("3 parts"),
            parts.next().expect("3 parts"),
            parts.next().expect("3 parts"),
        );
        let cand = tanh(sigmoid(reset) * cand);
        let update = sigmoid(update.sub_scalar(1.0));
        update.clone() * cand + (update.neg().add_scalar(1.0)) * h
    }
}

/// The world model: the set encoder e = enc(o), the RSSM (h' = GRU(h, [z, a]), prior
/// p(z | h), posterior q(z | h, e)) and the heads on the feature [h, z]: the decoder (the
/// observation in symlog space, then the legal-action mask's logits — the mask head is ours,
/// for masking the actor in imagination), the reward's two-hot logits and the continue
/// logit.
#[derive(Module, Debug)]
pub(crate) struct WorldModel {
    embed: Linear,
    slot_embedding: Param<Tensor<2>>,
    layers: Vec<EncoderLayer>,
    norm: LayerNorm,
    img_in: Dense,
    gru: Gru,
    prior: Mlp,
    posterior: Mlp,
    decoder: Mlp,
    reward: Mlp,
    cont: Mlp,
    #[module(skip)]
    slots: usize,
}

/// The sizes every part of the learner agrees on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dims {
    pub obs: usize,
    pub actions: usize,
    pub deter: usize,
    pub stoch: usize,
    pub classes: usize,
    pub embed: usize,
}

impl Dims {
    /// The width of the feature [h, z].
    pub fn feat(&self) -> usize {
        self.deter + self.stoch * self.classes
    }

    /// The width of z.
    pub fn latent(&self) -> usize {
        self.stoch * self.classes
    }
}

impl WorldModel {
    pub fn init(
        config: &DreamerConfig,
        dims: Dims,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        let (deter, units, depth) = config.size.units();
        let e = &config.encoder;
        let (n, d) = (e.slots, e.d_model);
        let item_dim = dims.obs / n;
        let embed = layer(rng, item_dim, d, 1.0, device);
        let slot_embedding = Param::from_tensor(Tensor::from_data(
            TensorData::new(orthogonal(rng, n, d, 1.0), [n, d]),
            device,
        ));
        let layers = (0..e.layers)
            .map(|_| EncoderLayer::init(e, rng, device))
            .collect();
        let latent = dims.latent();
        let feat = deter + latent;
        Self {
            embed,
            slot_embedding,
            layers,
            norm: LayerNormConfig::new(d).init(device),
            img_in: Dense::init(rng, latent + dims.actions, units, device),
            gru: Gru::init(rng, units, deter, device),
            prior: Mlp::init(rng, deter, (units, 1), latent, 1.0, device),
            posterior: Mlp::init(rng, deter + dims.embed, (units, 1), latent, 1.0, device),
            decoder: Mlp::init(
                rng,
                feat,
                (units, depth),
                dims.obs + dims.actions,
                1.0,
                device,
            ),
            reward: Mlp::init(rng, feat, (units, depth), config.bins, 0.0, device),
            cont: Mlp::init(rng, feat, (units, depth), 1, 1.0, device),
            slots: n,
        }
    }

    /// The embeddings `[R, N·d]` of observations `[R, obs]`: every slot's encoding, in slot
    /// order (an action names a slot).
    pub fn encode(&self, obs: Tensor<2>) -> Tensor<2> {
        let r = obs.dims()[0];
        let (x, _) = encode_items(
            &self.embed,
            &self.slot_embedding,
            &self.layers,
            &self.norm,
            obs,
            self.slots,
        );
        let [_, n, d] = x.dims();
        x.reshape([r, n * d])
    }

    /// h' from h `[R, deter]`, z `[R, S·C]` and the one-hot action `[R, A]`.
    pub fn step(&self, h: Tensor<2>, z: Tensor<2>, action: Tensor<2>) -> Tensor<2> {
        let x = self.img_in.forward(Tensor::cat(vec![z, action], 1));
        self.gru.forward(x, h)
    }

    /// The prior's logits `[R, S·C]`.
    pub fn prior(&self, h: Tensor<2>) -> Tensor<2> {
        self.prior.forward(h)
    }

    /// The posterior's logits `[R, S·C]` given the embedding.
    pub fn posterior(&self, h: Tensor<2>, embed: Tensor<2>) -> Tensor<2> {
        self.posterior.forward(Tensor::cat(vec![h, embed], 1))
    }

    /// The decoder's output `[R, obs + A]`: symlog observation, then mask logits.
    pub fn decode(&self, feat: Tensor<2>) -> Tensor<2> {
        self.decoder.forward(feat)
    }

    /// The reward head's two-hot logits `[R, bins]`.
    pub fn reward(&self, feat: Tensor<2>) -> Tensor<2> {
        self.reward.forward(feat)
    }

    /// The continue head's logit `[R, 1]`.
    pub fn cont(&self, feat: Tensor<2>) -> Tensor<2> {
        self.cont.forward(feat)
    }
}
