//! The generative head's network in burn, trained in pair-table form.
//!
//! The encoder is the discriminative model's: the shared 2-layer ReLU MLP on the item and
//! behaviour vectors, keys and values of the items, the query of the behaviour's target x′
//! (q(c₁) + q(c₂) for a two-item behaviour), one softmax attention over the items giving the
//! context c = Σ_j a_j v_j. Only the head differs: instead of one logit from c, each item slot
//! i gets C logits (every attribute, and gone) from a linear layer over [h_i, c, t_i·c,
//! t_i·h_b], where h_i is the item's MLP output, t_i is 1 on the slot b addresses and h_b the
//! MLP output of that change's target x′. Written as four affine maps,
//! `logits_i = item(h_i) + context(c) + t_i·(target(c) + change(h_b))`.
//!
//! Everything after the MLP is linear in the values, so per step the network runs on the V
//! vocabulary rows only (`context(c) = Σ_j a_j·W_c v_j + b_c` gathers V × C tables), exactly.

use burn::module::Module;
use burn::nn::Linear;
use burn::tensor::activation::{log_softmax, relu, softmax};
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

use crate::dense::Dense;
use crate::net::{PAD_SCORE, bias_of, dense, linear};
use mead_abstraction::rng::component_rng;

/// Every weight of the generative model, as plain vectors.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GenerativeWeights {
    pub enc1: Dense,
    pub enc2: Dense,
    pub key: Dense,
    pub query: Dense,
    pub value: Dense,
    /// h_i → C.
    pub item: Dense,
    /// c → C.
    pub context: Dense,
    /// c → C, on the addressed slot only.
    pub target: Dense,
    /// h_b → C, on the addressed slot only.
    pub change: Dense,
}

impl GenerativeWeights {
    /// Fresh weights (burn's default initialisation) for weight-init seed `seed`.
    pub fn init(d_in: usize, d_hidden: usize, d_k: usize, classes: usize, seed: u64) -> Self {
        let mut rng = component_rng(seed, "world-model/generative-weights");
        let mut layer = |d_in: usize, d_out: usize| Dense::init(&mut rng, d_in, d_out);
        Self {
            enc1: layer(d_in, d_hidden),
            enc2: layer(d_hidden, d_hidden),
            key: layer(d_hidden, d_k),
            query: layer(d_hidden, d_k),
            value: layer(d_hidden, d_k),
            item: layer(d_hidden, classes),
            context: layer(d_k, classes),
            target: layer(d_k, classes),
            change: layer(d_hidden, classes),
        }
    }

    /// The number of trainable scalars.
    pub fn num_params(&self) -> usize {
        [
            &self.enc1,
            &self.enc2,
            &self.key,
            &self.query,
            &self.value,
            &self.item,
            &self.context,
            &self.target,
            &self.change,
        ]
        .iter()
        .map(|d| d.weight.len() + d.bias.len())
        .sum()
    }
}

/// The generative model as a burn module.
#[derive(Module, Debug)]
pub(crate) struct GenerativeNet {
    enc1: Linear,
    enc2: Linear,
    key: Linear,
    query: Linear,
    value: Linear,
    item: Linear,
    context: Linear,
    target: Linear,
    change: Linear,
}

/// One batch of pairs in pair-table form: `size` pairs of `slots` item slots.
#[derive(Clone, Debug)]
pub(crate) struct Batch {
    pub size: usize,
    pub slots: usize,
    /// `[size·slots]`: behaviour row × V + item row.
    pub pair_index: Tensor<1, Int>,
    /// The second change's scores, `[size·slots]`, and `[size, 1]` weights (1 for two-item
    /// pairs), when the batch has a two-item pair.
    pub second: Option<(Tensor<1, Int>, Tensor<2>)>,
    /// `[size·slots]`: item row.
    pub item_index: Tensor<1, Int>,
    /// `[size·slots]`: the addressing change's target row (0 elsewhere).
    pub change_index: Tensor<1, Int>,
    /// `[size, slots]`: true on padding.
    pub pad: Tensor<2, Bool>,
    /// `[size, slots]`: 1 on real items.
    pub keep: Tensor<2>,
    /// `[size, slots, 1]`: 1 on the addressed slots.
    pub addressed: Tensor<3>,
}

impl GenerativeNet {
    /// The network holding `weights`, on `device`.
    pub fn from_weights(w: &GenerativeWeights, device: &Device) -> Self {
        Self {
            enc1: linear(&w.enc1, device),
            enc2: linear(&w.enc2, device),
            key: linear(&w.key, device),
            query: linear(&w.query, device),
            value: linear(&w.value, device),
            item: linear(&w.item, device),
            context: linear(&w.context, device),
            target: linear(&w.target, device),
            change: linear(&w.change, device),
        }
    }

    /// The weights as plain vectors.
    pub fn weights(&self) -> GenerativeWeights {
        GenerativeWeights {
            enc1: dense(&self.enc1),
            enc2: dense(&self.enc2),
            key: dense(&self.key),
            query: dense(&self.query),
            value: dense(&self.value),
            item: dense(&self.item),
            context: dense(&self.context),
            target: dense(&self.target),
            change: dense(&self.change),
        }
    }

    /// The `[size, slots, C]` logits of the pairs of `batch`, the vocabulary rows' input
    /// vectors `inputs` (`[V, d_in]`).
    pub fn logits(&self, inputs: Tensor<2>, batch: &Batch) -> Tensor<3> {
        let rows = inputs.dims()[0];
        let h = self.enc2.forward(relu(self.enc1.forward(inputs)));
        let k = self.key.forward(h.clone());
        let q = self.query.forward(h.clone());
        let v = self.value.forward(h.clone());
        let d_k = k.dims()[1];
        let scores_table = q
            .matmul(k.transpose())
            .div_scalar((d_k as f64).sqrt())
            .reshape([rows * rows]);
        let item_table = self.item.forward(h.clone());
        let change_table = self.change.forward(h);
        let context_table = v.clone().matmul(self.context.weight.val());
        let target_table = v.matmul(self.target.weight.val());
        let classes = item_table.dims()[1];

        let (b, n) = (batch.size, batch.slots);
        let mut scores = scores_table
            .clone()
            .select(0, batch.pair_index.clone())
            .reshape([b, n]);
        if let Some((index, weight)) = &batch.second {
            let more = scores_table.select(0, index.clone()).reshape([b, n]);
            scores = scores + more * weight.clone();
        }
        let scores = scores.mask_fill(batch.pad.clone(), PAD_SCORE);
        let attention = (softmax(scores, 1) * batch.keep.clone()).reshape([b, n, 1]);
        let gather = |table: Tensor<2>, index: &Tensor<1, Int>| {
            table.select(0, index.clone()).reshape([b, n, classes])
        };
        let attend = |table: Tensor<2>, bias: Tensor<1>| {
            (attention.clone() * gather(table, &batch.item_index)).sum_dim(1)
                + bias.reshape([1, 1, classes])
        };
        let context = attend(context_table, bias_of(&self.context));
        let target = attend(target_table, bias_of(&self.target));
        let change = gather(change_table, &batch.change_index);
        gather(item_table, &batch.item_index)
            + context
            + batch.addressed.clone() * (change + target)
    }

    /// The mean over pairs of −Σ_slots Σ_classes p̂ log p: the cross-entropy of each slot's
    /// categorical against its empirical distribution `distribution` (`[size, slots, C]`,
    /// zero on padding), with the logits.
    pub fn loss(
        &self,
        inputs: Tensor<2>,
        batch: &Batch,
        distribution: Tensor<3>,
    ) -> (Tensor<1>, Tensor<3>) {
        let logits = self.logits(inputs, batch);
        let log_p = log_softmax(logits.clone(), 2);
        let loss = (log_p * distribution)
            .sum()
            .neg()
            .div_scalar(batch.size as f64);
        (loss, logits)
    }
}

/// A `[len]` index tensor.
pub(crate) fn index_tensor(values: Vec<i64>, device: &Device) -> Tensor<1, Int> {
    let len = values.len();
    Tensor::from_data(TensorData::new(values, [len]), device)
}
