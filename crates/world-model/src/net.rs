//! The attention network in burn: the paper's architecture, in its pair-table and direct forms.
//!
//! Items and the behaviour go through one shared 2-layer ReLU MLP (d_in → d_hidden →
//! d_hidden); keys K and values V are linear projections of the item embeddings, the query Q a
//! linear projection of the behaviour embedding, all d_k wide; scaled dot-product attention
//! over the item set, then a linear layer to one logit. The attention is the standard
//! softmax(QKᵀ/√d_k)·V. The paper prints softmax(QKᵀ/√d_k · V), with the closing parenthesis
//! misplaced: that form is not even shaped right for a 1 × d_k output.
//!
//! Padded item slots are masked with −1e9 before the softmax (so an all-padded row gives no
//! NaN), and the attention weights are multiplied by the keep-mask after it, so an empty state
//! attends to nothing and its logit is the output bias alone.
//!
//! Training runs the pair-table form factored and differentiated by hand
//! ([`table_grad`](crate::table_grad)), from this network's weights.
//!
//! The plain form ([`AttentionNet::tables`] and [`AttentionNet::pair_logits`]) stays for the
//! tests as the reference the factored step is checked against.

use burn::module::{Module, Param};
use burn::nn::Linear;
#[cfg(test)]
use burn::tensor::Gradients;
#[cfg(test)]
use burn::tensor::Int;
use burn::tensor::activation::{relu, softmax};
use burn::tensor::{Bool, Device, Tensor, TensorData};

use crate::dense::{Dense, Weights};

/// The score given to padded slots before the softmax.
pub(crate) const PAD_SCORE: f32 = -1.0e9;

/// The discriminative attention model f_θ(X, b) as a burn module.
#[derive(Module, Debug)]
pub(crate) struct AttentionNet {
    /// The trainable identity embeddings (random-embedding ablation only).
    identity_table: Option<Param<Tensor<2>>>,
    enc1: Linear,
    enc2: Linear,
    key: Linear,
    query: Linear,
    value: Linear,
    out: Linear,
}

#[cfg(test)]
/// The vocabulary rows' input vectors, as the pair-table forward needs them.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per training session; boxing buys nothing
pub(crate) enum VocabInputs {
    /// Frozen text embeddings: the whole `[V, d_in]` input is a constant.
    Fixed(Tensor<2>),
    /// Trainable embeddings: row r takes table row `row_identity[r]`, then its constant
    /// attribute block (`[V, identity_dim]`).
    Trainable {
        row_identity: Tensor<1, Int>,
        attribute_block: Tensor<2>,
    },
}

#[cfg(test)]
/// One batch of (X, b) pairs in pair-table form, `size` pairs of `slots` item slots.
#[derive(Clone, Debug)]
pub(crate) struct PairBatch {
    pub size: usize,
    pub slots: usize,
    /// `[size·slots]`: behaviour row × V + item row.
    pub pair_index: Tensor<1, Int>,
    /// `[size·slots]`: item row.
    pub item_index: Tensor<1, Int>,
    /// `[size, slots]`: true on padding.
    pub pad: Tensor<2, Bool>,
    /// `[size, slots]`: 1 on real items, 0 on padding.
    pub keep: Tensor<2>,
    /// The second changes of two-item behaviours, when the batch has any.
    pub second: Option<SecondQuery>,
}

#[cfg(test)]
/// The second change of two-item behaviours (paper App. "Multi-Item Behaviours"). The query
/// of b = {c₁, c₂} is q(c₁) + q(c₂): Q is linear, so its scores are S[c₁, j] + S[c₂, j], and
/// the pair tables serve two-item behaviours unchanged.
#[derive(Clone, Debug)]
pub(crate) struct SecondQuery {
    /// `[size·slots]`: second change's row × V + item row (row 0 for single-item pairs).
    pub pair_index: Tensor<1, Int>,
    /// `[size, 1]`: 1 for two-item pairs, 0 for single-item ones.
    pub weight: Tensor<2>,
}

/// One batch in direct form: item and behaviour input vectors.
#[derive(Clone, Debug)]
pub(crate) struct DirectBatch {
    /// `[B, N, d_in]`.
    pub items: Tensor<3>,
    /// `[B, d_in]`.
    pub behaviour: Tensor<2>,
    /// `[B, 1, N]`: true on padding.
    pub pad: Tensor<3, Bool>,
    /// `[B, 1, N]`: 1 on real items.
    pub keep: Tensor<3>,
    /// The second changes' input vectors `[B, d_in]` and weights `[B, 1]` (1 for two-item
    /// behaviours), when the batch has any.
    pub second: Option<(Tensor<2>, Tensor<2>)>,
}

pub(crate) fn linear(dense: &Dense, device: &Device) -> Linear {
    let weight = Tensor::<2>::from_data(
        TensorData::new(dense.weight.clone(), [dense.d_in, dense.d_out]),
        device,
    );
    let bias = Tensor::<1>::from_data(TensorData::new(dense.bias.clone(), [dense.d_out]), device);
    Linear {
        weight: Param::from_tensor(weight),
        bias: Some(Param::from_tensor(bias)),
    }
}

/// The bias of `layer` (every layer has one).
pub(crate) fn bias_of(layer: &Linear) -> Tensor<1> {
    layer.bias.as_ref().expect("every layer has a bias").val()
}

/// The values of a tensor on the host (every tensor of the model is f32).
pub(crate) fn host<const D: usize>(tensor: Tensor<D>) -> Vec<f32> {
    tensor
        .into_data()
        .try_into_vec::<f32>()
        .expect("the model's tensors are f32")
}

pub(crate) fn dense(layer: &Linear) -> Dense {
    let [d_in, d_out] = layer.weight.dims();
    let weight = host(layer.weight.val());
    let bias = host(layer.bias.as_ref().expect("every layer has a bias").val());
    Dense {
        d_in,
        d_out,
        weight,
        bias,
    }
}

impl AttentionNet {
    /// The network holding `weights`, on `device`.
    pub fn from_weights(weights: &Weights, identity_dim: usize, device: &Device) -> Self {
        let identity_table = weights.identity_table.as_ref().map(|table| {
            let rows = table.len() / identity_dim;
            Param::from_tensor(Tensor::<2>::from_data(
                TensorData::new(table.clone(), [rows, identity_dim]),
                device,
            ))
        });
        Self {
            identity_table,
            enc1: linear(&weights.enc1, device),
            enc2: linear(&weights.enc2, device),
            key: linear(&weights.key, device),
            query: linear(&weights.query, device),
            value: linear(&weights.value, device),
            out: linear(&weights.out, device),
        }
    }

    /// The weights as plain vectors.
    pub fn weights(&self) -> Weights {
        Weights {
            identity_table: self.identity_table.as_ref().map(|t| host(t.val())),
            ..self.per_layer(dense)
        }
    }

    /// The gradients of every weight in `grads`, shaped as the weights (zeros where a weight
    /// has none).
    #[cfg(test)]
    pub fn gradients(&self, grads: &mut Gradients) -> Weights {
        fn take<const D: usize>(t: Tensor<D>, grads: &mut Gradients) -> Vec<f32> {
            match t.grad_remove(grads) {
                Some(g) => host(g),
                None => vec![0.0; t.dims().iter().product()],
            }
        }
        let layers = self.per_layer(|layer| {
            let [d_in, d_out] = layer.weight.dims();
            Dense {
                d_in,
                d_out,
                weight: take(layer.weight.val(), grads),
                bias: take(bias_of(layer), grads),
            }
        });
        Weights {
            identity_table: self.identity_table.as_ref().map(|t| take(t.val(), grads)),
            ..layers
        }
    }

    /// A [`Weights`] of `layer` of each layer in the network's order, without an identity
    /// table.
    fn per_layer(&self, mut layer: impl FnMut(&Linear) -> Dense) -> Weights {
        Weights {
            enc1: layer(&self.enc1),
            enc2: layer(&self.enc2),
            key: layer(&self.key),
            query: layer(&self.query),
            value: layer(&self.value),
            out: layer(&self.out),
            identity_table: None,
        }
    }

    /// Replaces the trainable identity table (after the vocabulary grew).
    pub fn set_identity_table(&mut self, table: Vec<f32>, identity_dim: usize, device: &Device) {
        let rows = table.len() / identity_dim;
        self.identity_table = Some(Param::from_tensor(Tensor::<2>::from_data(
            TensorData::new(table, [rows, identity_dim]),
            device,
        )));
    }

    fn d_k(&self) -> usize {
        self.key.weight.val().dims()[1]
    }

    /// The shared element-wise MLP.
    fn encode(&self, x: Tensor<2>) -> Tensor<2> {
        self.enc2.forward(relu(self.enc1.forward(x)))
    }

    /// The `[V, d_in]` input vectors of the vocabulary rows.
    #[cfg(test)]
    pub fn vocab_features(&self, inputs: &VocabInputs) -> Tensor<2> {
        match inputs {
            VocabInputs::Fixed(x) => x.clone(),
            VocabInputs::Trainable {
                row_identity,
                attribute_block,
            } => {
                let table = self
                    .identity_table
                    .as_ref()
                    .expect("the trainable-embedding network has an identity table")
                    .val();
                Tensor::cat(
                    vec![
                        table.select(0, row_identity.clone()),
                        attribute_block.clone(),
                    ],
                    1,
                )
            }
        }
    }

    /// The pair tables of the vocabulary rows `x` (`[V, d_in]`) in the plain form (the
    /// reference for the factored step of [`crate::table_grad`]): S = Q Kᵀ/√d_k flattened
    /// behaviour-major (`S[b·V + j]`), and vs = out(V) without the output bias (`[V]`).
    #[cfg(test)]
    pub fn tables(&self, x: Tensor<2>) -> (Tensor<1>, Tensor<1>) {
        let rows = x.dims()[0];
        let scale = (self.d_k() as f64).sqrt();
        let h = self.encode(x);
        let k = self.key.forward(h.clone());
        let q = self.query.forward(h.clone());
        let vs = self
            .value
            .forward(h)
            .matmul(self.out.weight.val())
            .reshape([rows]);
        let s = q
            .matmul(k.transpose())
            .div_scalar(scale)
            .reshape([rows * rows]);
        (s, vs)
    }

    /// logit(X, b) = Σ_j softmax_j(S[b, item_j]) · vs[item_j] + bias, exact because everything
    /// after the MLP is bilinear in (Q, K) and linear in V.
    #[cfg(test)]
    pub fn pair_logits(&self, s: Tensor<1>, vs: Tensor<1>, batch: &PairBatch) -> Tensor<1> {
        let shape = [batch.size, batch.slots];
        let mut scores = s.clone().select(0, batch.pair_index.clone()).reshape(shape);
        if let Some(second) = &batch.second {
            let more = s.select(0, second.pair_index.clone()).reshape(shape);
            scores = scores + more * second.weight.clone();
        }
        let scores = scores.mask_fill(batch.pad.clone(), PAD_SCORE);
        let attention = softmax(scores, 1) * batch.keep.clone();
        let values = vs.select(0, batch.item_index.clone()).reshape(shape);
        let bias = self
            .out
            .bias
            .as_ref()
            .expect("the logit layer has a bias")
            .val();
        (attention * values).sum_dim(1).reshape([batch.size]) + bias
    }

    /// The direct forward: MLP and projections on every item slot of every pair.
    pub fn direct_logits(&self, batch: &DirectBatch) -> Tensor<1> {
        let [b, n, d_in] = batch.items.dims();
        let d_k = self.d_k();
        // Flatten to 2-D before the linear layers (burn notes, pitfall 10).
        let h = self.encode(batch.items.clone().reshape([b * n, d_in]));
        let k = self.key.forward(h.clone()).reshape([b, n, d_k]);
        let v = self.value.forward(h).reshape([b, n, d_k]);
        let mut q = self.query.forward(self.encode(batch.behaviour.clone()));
        if let Some((second, weight)) = &batch.second {
            q = q + self.query.forward(self.encode(second.clone())) * weight.clone();
        }
        let q = q.reshape([b, 1, d_k]);
        let scores = q
            .matmul(k.swap_dims(1, 2))
            .div_scalar((d_k as f64).sqrt())
            .mask_fill(batch.pad.clone(), PAD_SCORE);
        let attention = softmax(scores, 2) * batch.keep.clone();
        let attended = attention.matmul(v).reshape([b, d_k]);
        self.out.forward(attended).reshape([b])
    }
}
