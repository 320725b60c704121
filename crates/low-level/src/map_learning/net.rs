//! The map network M_θ(S_{t−1}, A_t, S_t) in burn (paper App. "Learning Object-Centric
//! Map"): learned glyph and action embeddings, a convolutional encoder of the two frames'
//! grids, the inventory tokens, the features and which glyphs each frame shows, then two
//! 2-layer heads giving per-slot categorical logits over identities and over attributes.
//!
//! The glyph presence is ours: it gives the heads "this glyph is nowhere on the map" and
//! "nowhere in the observation" directly (an object the hero stands on is hidden under it),
//! which the convolutions and the flattened tokens alone did not learn within the training
//! budget (an object stood on was never read).
//!
//! Weights start orthogonal (gain √2 before a ReLU, 1 at the outputs), embeddings standard
//! normal scaled by 0.1, all drawn on the host from the learner's ChaCha stream.

use burn::module::{Module, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Linear, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor, TensorData};
use mead_abstraction::MapInputShape;
use mead_abstraction::rng::ComponentRng;

use crate::init::{orthogonal, standard_normal};
use crate::map_learning::{MapConfig, MapVocab};
use crate::network::layer;

/// A batch of samples as index and feature tensors.
pub(crate) struct MapBatch {
    /// Embedding rows of the grids, before then after: `[2, B·rows·cols]` flattened to one
    /// dimension, before first.
    pub grids: Tensor<1, Int>,
    /// Embedding rows of the tokens, `[B · 2 · tokens]` (before, after per sample).
    pub tokens: Tensor<1, Int>,
    /// Features, before and after, `[B, 2 · features]`, then per frame which embedding rows
    /// its grid shows anywhere and which its grid or tokens show (0 or 1), `[B, 4 · inputs]`
    /// more.
    pub features: Tensor<2>,
    /// Action rows, `[B]` (the last row: an episode's first observation).
    pub actions: Tensor<1, Int>,
    /// Samples in the batch.
    pub size: usize,
}

/// The sizes a network is built with.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MapDims {
    pub shape: MapInputShape,
    pub inputs: usize,
    pub actions: usize,
    pub slots: usize,
    pub identities: usize,
    pub attributes: usize,
}

impl MapDims {
    pub fn new(shape: MapInputShape, vocab: &MapVocab, num_actions: usize, slots: usize) -> Self {
        Self {
            shape,
            inputs: vocab.inputs.len() + 1,
            actions: num_actions + 1,
            slots,
            identities: vocab.identity_classes(),
            attributes: vocab.attribute_classes(),
        }
    }
}

/// The network.
#[derive(Module, Debug)]
pub(crate) struct MapNet {
    glyphs: Param<Tensor<2>>,
    actions: Param<Tensor<2>>,
    convs: Vec<Conv2d>,
    grid_out: Linear,
    identity_hidden: Linear,
    identity_out: Linear,
    attribute_hidden: Linear,
    attribute_out: Linear,
}

/// A conv output side for a 3 × 3 kernel with padding 1.
fn conv_side(side: usize, stride: usize) -> usize {
    (side + 2 - 3) / stride + 1
}

fn embedding(rng: &mut ComponentRng, rows: usize, dim: usize, device: &Device) -> Param<Tensor<2>> {
    let values: Vec<f32> = (0..rows * dim)
        .map(|_| (0.1 * standard_normal(rng)) as f32)
        .collect();
    Param::from_tensor(Tensor::from_data(
        TensorData::new(values, [rows, dim]),
        device,
    ))
}

fn conv(
    rng: &mut ComponentRng,
    c_in: usize,
    c_out: usize,
    stride: usize,
    device: &Device,
) -> Conv2d {
    let mut conv = Conv2dConfig::new([c_in, c_out], [3, 3])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
        .init(device);
    // orthogonal() is [fan_in, c_out]; the kernel is [c_out, c_in, 3, 3].
    let fan_in = c_in * 9;
    let w = orthogonal(rng, fan_in, c_out, 2f64.sqrt());
    let mut kernel = vec![0.0f32; fan_in * c_out];
    for i in 0..fan_in {
        for o in 0..c_out {
            kernel[o * fan_in + i] = w[i * c_out + o];
        }
    }
    conv.weight = Param::from_tensor(Tensor::from_data(
        TensorData::new(kernel, [c_out, c_in, 3, 3]),
        device,
    ));
    conv.bias = Some(Param::from_tensor(Tensor::zeros([c_out], device)));
    conv
}

impl MapNet {
    /// Fresh weights for `dims`, sized by `config`, drawn from `rng`.
    pub fn init(
        config: &MapConfig,
        dims: &MapDims,
        rng: &mut ComponentRng,
        device: &Device,
    ) -> Self {
        let d = config.embed_dim;
        let [c1, c2, c3] = config.channels;
        let convs = vec![
            conv(rng, 2 * d, c1, 1, device),
            conv(rng, c1, c2, 2, device),
            conv(rng, c2, c3, 2, device),
        ];
        let (rows, cols) = (dims.shape.rows, dims.shape.cols);
        let side = |s: usize| conv_side(conv_side(s, 2), 2);
        let flat = c3 * side(rows) * side(cols);
        let h = config.hidden;
        let latent =
            h + 2 * dims.shape.tokens * d + 2 * (dims.shape.features + 2 * dims.inputs) + d;
        let gain = 2f64.sqrt();
        Self {
            glyphs: embedding(rng, dims.inputs, d, device),
            actions: embedding(rng, dims.actions, d, device),
            convs,
            grid_out: layer(rng, flat, h, gain, device),
            identity_hidden: layer(rng, latent, h, gain, device),
            identity_out: layer(rng, h, dims.slots * dims.identities, 1.0, device),
            attribute_hidden: layer(rng, latent, h, gain, device),
            attribute_out: layer(rng, h, dims.slots * dims.attributes, 1.0, device),
        }
    }

    /// Per-slot logits: identities `[B, slots, identity classes]` and attributes `[B, slots,
    /// attribute classes]`.
    pub fn forward(&self, batch: MapBatch, dims: &MapDims) -> (Tensor<3>, Tensor<3>) {
        let b = batch.size;
        let d = self.glyphs.val().dims()[1];
        let (rows, cols) = (dims.shape.rows, dims.shape.cols);
        let cells = self.glyphs.val().select(0, batch.grids); // [2·B·cells, d]
        let frames = cells.reshape([2, b, rows, cols, d]);
        let before = frames.clone().narrow(0, 0, 1).reshape([b, rows, cols, d]);
        let after = frames.narrow(0, 1, 1).reshape([b, rows, cols, d]);
        let grid = Tensor::cat(vec![before, after], 3).permute([0, 3, 1, 2]);
        let x = self.convs.iter().fold(grid, |x, c| relu(c.forward(x)));
        let x = relu(self.grid_out.forward(x.reshape([b as i32, -1])));
        let tokens = self
            .glyphs
            .val()
            .select(0, batch.tokens)
            .reshape([b, 2 * dims.shape.tokens * d]);
        let action = self.actions.val().select(0, batch.actions);
        let latent = Tensor::cat(vec![x, tokens, batch.features, action], 1);
        let identity = self
            .identity_out
            .forward(relu(self.identity_hidden.forward(latent.clone())))
            .reshape([b, dims.slots, dims.identities]);
        let attribute = self
            .attribute_out
            .forward(relu(self.attribute_hidden.forward(latent)))
            .reshape([b, dims.slots, dims.attributes]);
        (identity, attribute)
    }
}
