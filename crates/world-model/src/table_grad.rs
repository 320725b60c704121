//! The factored pair-table step's forward and backward, differentiated by hand, on burn's
//! Flex device without the autodiff graph.
//!
//! The step is a chain of small matrix products (each one runs on one core: Flex splits only
//! larger ones over threads), so burn's graph bookkeeping, and the network rebuilt around
//! the weights at every step, cost a share of it; written out, the step is the products and a
//! few element-wise passes, and the weights stay on the host between steps. The test checks the loss and every gradient against burn's autodiff of the plain form
//! ([`crate::net`]); only the floating-point order differs.
//!
//! The factorisation makes each matrix product as small as the model allows, exactly:
//!
//! - The first layer's input is [identity ‖ attribute block], so
//!   X·W₁ = X_id·W₁_id + X_attr·W₁_attr: the identity part has one distinct row per identity
//!   and the attribute part one per attribute, each product only its half of W₁ (the other
//!   half of each input is zeros), and the V rows are their broadcast sums.
//! - The tables hold only the vocabulary rows the fit's data uses (the items of its states and
//!   its behaviours' targets): no other row has a score, a value or a gradient in the loss.
//! - Scores are needed only from a query row (a behaviour's target) to a key row (a state's
//!   item), and values only on key rows: the held rows are ordered so that the queries are
//!   the first Q and the keys the last K (rows that are both in the middle), and S is Q × K.
//! - With h̃ = [h ‖ 1] and W̃_q = [W_q; b_qᵀ] (likewise W̃_k, W̃_v), Q = h̃_q·W̃_q and
//!   K = h̃_k·W̃_k, so S = QKᵀ/√d_k = h̃_q·(h̃_k·Mᵀ)ᵀ with M = W̃_q·W̃_kᵀ/√d_k: a (d_hidden+1)²
//!   middle matrix instead of two d_k-wide projections, which pays while d_hidden + 1 < d_k
//!   (the paper's 128 against 256), applied on the key side (fewer rows than the queries on
//!   the tasks measured: 74 against 156 on Freeze-Wand).
//! - vs = V·w_out = h̃_k·(W̃_v·w_out): one column instead of a K × d_k projection.
//!
//! The gathers, softmax and loss over the batch's (X, b) pairs run on the host
//! ([`pair_loss`](crate::pair_loss)), and give the gradient with respect to S and vs.
//!
//! With the identities' vectors E and the attributes' blocks B, the spread matrix P
//! (`[R, identities + attributes]`), h̃ = [h ‖ 1] (h̃_q its first Q rows, h̃_k its last K) and
//! the bias-augmented projections W̃ = [W; bᵀ]:
//!
//! ```text
//! Y = [E·W₁_id; B·W₁_attr],  A₁ = P·Y + b₁,  h₁ = relu(A₁),  h = h₁·W₂ + b₂,
//! M = W̃_q·W̃_kᵀ/√d_k,  G = h̃_k·Mᵀ,  S = h̃_q·Gᵀ,  c = W̃_v·w_out,  vs = h̃_k·c.
//! ```

use burn::tensor::activation::relu;
use burn::tensor::ops::PadMode;
use burn::tensor::{Device, Tensor, TensorData};

use crate::dataset::TrainingSet;
use crate::dense::{Dense, Weights};
use crate::helper::{Helper, fork};
use crate::net::host;
use crate::pair_loss::PairLoss;

/// The constant parts of the held vocabulary rows' first-layer inputs, on the host device.
/// Row r = identity index × attributes + attribute has input [identity vector ‖ attribute
/// block], so its first-layer pre-activation is the sum of the identity's e·W₁_id and the
/// attribute's block·W₁_attr, with W₁ = [W₁_id; W₁_attr] split at the identity width.
#[derive(Clone, Debug)]
pub(crate) struct VocabParts {
    /// Identity i's frozen text vector e_i (`[identities, identity_dim]`, then the permuted
    /// copies with joint pairs); `None` when the identities come from the trainable table.
    pub identities: Option<Tensor<2>>,
    /// Attribute a's block, its one-hot tiled to the identity width
    /// (`[attributes, identity_dim]`, then the permuted copies with joint pairs).
    pub attributes: Tensor<2>,
    /// `[R, identities + attributes]`, one row per vocabulary row the tables hold (the rows a
    /// fit's data uses): the row of vocabulary row r holds a 1 at column r / attributes (its
    /// identity) and at identities + r mod attributes (its attribute), so P·Y, with Y the
    /// identities' e·W₁_id stacked on the attributes' block·W₁_attr, is each held row's X·W₁,
    /// a sum of exactly two terms (a joint pair's row: four, its second change's from the
    /// permuted copies).
    pub spread: Tensor<2>,
    /// The number of identity rows of the first layer's input (the identities, twice with
    /// joint pairs: as they are, then permuted).
    pub num_identities: usize,
    /// Q, the query rows: the first Q held rows.
    pub queries: usize,
    /// K, the key rows: the last K held rows.
    pub keys: usize,
}

impl VocabParts {
    /// R, the rows the tables hold.
    pub fn rows(&self) -> usize {
        self.spread.dims()[0]
    }
}

/// A `[rows, cols]` tensor of `values` on `device`.
fn tensor(values: &[f32], shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values.to_vec(), shape), device)
}

/// W̃ = [W; bᵀ] of `layer`, `[d_in + 1, d_out]`.
fn augmented(layer: &Dense, device: &Device) -> Tensor<2> {
    let mut values = layer.weight.clone();
    values.extend_from_slice(&layer.bias);
    Tensor::from_data(
        TensorData::new(values, [layer.d_in + 1, layer.d_out]),
        device,
    )
}

/// The column sums of `t` (`[rows, cols]`), the gradient of a broadcast bias.
fn column_sums(t: Tensor<2>) -> Vec<f32> {
    host(t.sum_dim(0))
}

/// One step's loss and the gradient of every weight: the pair tables of `parts` under
/// `weights`, the batch `indices` of `data` through them on the host (into `loss`), and back;
/// with a `helper`, the products that do not wait on each other run on two threads.
pub(crate) fn table_gradients(
    weights: &Weights,
    parts: &VocabParts,
    data: &TrainingSet,
    indices: &[u32],
    loss: &mut PairLoss,
    helper: Option<&Helper>,
) -> Weights {
    let device = parts.spread.device();
    let rows = parts.rows();
    let (h_dim, d_k) = (weights.enc1.d_out, weights.d_k());
    let scale = 1.0 / (d_k as f64).sqrt();
    let dim = weights.enc1.d_in / 2;
    let (w1_id, w1_attr) = weights.enc1.weight.split_at(dim * h_dim);
    let (w1_id, w1_attr) = (
        tensor(w1_id, [dim, h_dim], &device),
        tensor(w1_attr, [dim, h_dim], &device),
    );
    let w2 = tensor(&weights.enc2.weight, [h_dim, h_dim], &device);
    let (wq, wk, wv) = (
        augmented(&weights.query, &device),
        augmented(&weights.key, &device),
        augmented(&weights.value, &device),
    );
    let w_out = tensor(&weights.out.weight, [d_k, 1], &device);
    let b1 = tensor(&weights.enc1.bias, [1, h_dim], &device);
    let b2 = tensor(&weights.enc2.bias, [1, h_dim], &device);
    let n = parts.num_identities;
    let x_id = parts.identities.clone().unwrap_or_else(|| {
        let table = weights
            .identity_table
            .as_ref()
            .expect("trainable identities have a table");
        tensor(&table[..n * dim], [n, dim], &device)
    });
    let x_attr = parts.attributes.clone();
    let attrs = x_attr.dims()[0];

    // Forward. The weight-only products (M, c) go to the helper while this thread runs the
    // encoder.
    let weight_products = {
        let (wq, wk, wv, w_out) = (wq.clone(), wk.clone(), wv.clone(), w_out.clone());
        fork(helper, move || {
            let m = wq.matmul(wk.transpose()).mul_scalar(scale);
            (m, wv.matmul(w_out))
        })
    };
    let y = Tensor::cat(
        vec![
            x_id.clone().matmul(w1_id.clone()),
            x_attr.clone().matmul(w1_attr),
        ],
        0,
    );
    let a1 = parts.spread.clone().matmul(y) + b1;
    let h1 = relu(a1.clone());
    let h = h1.clone().matmul(w2.clone()) + b2;
    let ht = Tensor::cat(vec![h, Tensor::ones([rows, 1], &device)], 1);
    let (queries, keys) = (parts.queries, parts.keys);
    let first_key = rows - keys;
    let hq = ht.clone().slice([0..queries, 0..h_dim + 1]);
    let hk = ht.slice([first_key..rows, 0..h_dim + 1]);
    let (m, c) = weight_products.wait();
    let g = hk.clone().matmul(m.clone().transpose());
    let s = hq.clone().matmul(g.clone().transpose());
    let vs = hk.clone().matmul(c.clone());
    let bias = weights.out_bias();
    loss.compute(data, indices, (queries, keys), (&host(s), &host(vs), bias));

    // Backward: the projections' gradients on the helper while this thread takes the
    // gradient down the encoder.
    let ds = tensor(&loss.grad_s, [queries, keys], &device);
    let dvs = tensor(&loss.grad_vs, [keys, 1], &device);
    let dg_pending = {
        let (ds, hq) = (ds.clone(), hq);
        fork(helper, move || ds.transpose().matmul(hq))
    };
    let dhq = ds.matmul(g);
    let dg = dg_pending.wait();
    let projections = {
        let (dg, hk, dvs) = (dg.clone(), hk.clone(), dvs.clone());
        fork(helper, move || {
            let dc = hk.clone().transpose().matmul(dvs);
            let d_wv = host(dc.clone().matmul(w_out.transpose()));
            let d_out = host(wv.transpose().matmul(dc));
            let dm = dg.transpose().matmul(hk);
            let d_wq = host(dm.clone().matmul(wk).mul_scalar(scale));
            let d_wk = host(dm.transpose().matmul(wq).mul_scalar(scale));
            (d_wq, d_wk, d_wv, d_out)
        })
    };
    let dhk = dg.matmul(m) + dvs.matmul(c.transpose());
    // The query block and the key block back on the held rows (they share the middle ones).
    let zero = PadMode::Constant(0.0);
    let dht =
        dhq.pad([(0, rows - queries), (0, 0)], zero) + dhk.pad([(first_key, 0), (0, 0)], zero);
    let dh = dht.slice([0..rows, 0..h_dim]);
    let d_w2 = host(h1.transpose().matmul(dh.clone()));
    let dh1 = dh.clone().matmul(w2.transpose());
    let d_b2 = column_sums(dh);
    let da1 = dh1.mask_fill(a1.lower_equal_elem(0.0), 0.0);
    let d_b1 = column_sums(da1.clone());
    let dy = parts.spread.clone().transpose().matmul(da1);
    let dy_id = dy.clone().slice([0..n, 0..h_dim]);
    let d_w1 = host(Tensor::cat(
        vec![
            x_id.transpose().matmul(dy_id.clone()),
            x_attr
                .transpose()
                .matmul(dy.slice([n..n + attrs, 0..h_dim])),
        ],
        0,
    ));
    // The identity rows' inputs are the table's rows: their gradient is dY_id·W₁_idᵀ.
    let d_rows = parts
        .identities
        .is_none()
        .then(|| host(dy_id.matmul(w1_id.transpose())));
    let (d_wq, d_wk, d_wv, d_out) = projections.wait();
    let split = |layer: &Dense, augmented: Vec<f32>| {
        let at = layer.d_in * layer.d_out;
        Dense {
            bias: augmented[at..].to_vec(),
            weight: {
                let mut weight = augmented;
                weight.truncate(at);
                weight
            },
            ..layer.shape()
        }
    };
    let identity_table = weights.identity_table.as_ref().map(|table| {
        let mut grad = d_rows.unwrap_or_default();
        grad.resize(table.len(), 0.0);
        grad
    });
    Weights {
        enc1: Dense {
            weight: d_w1,
            bias: d_b1,
            ..weights.enc1.shape()
        },
        enc2: Dense {
            weight: d_w2,
            bias: d_b2,
            ..weights.enc2.shape()
        },
        key: split(&weights.key, d_wk),
        query: split(&weights.query, d_wq),
        value: split(&weights.value, d_wv),
        out: Dense {
            weight: d_out,
            bias: vec![loss.grad_bias as f32],
            ..weights.out.shape()
        },
        identity_table,
    }
}
