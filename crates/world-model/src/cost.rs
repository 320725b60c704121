//! The arithmetic of one optimizer step, counted, and the speed of plain matrix products of
//! the same shapes: what `cargo xtask bench mead` compares the step against.
//!
//! The count follows the factored pair-table step op by op (see [`StepShape::gemms`]), so it
//! shrinks with the factorisation; [`StepShape::plain_form_flops`] is the same step counted
//! in the plain form (every vocabulary row through the whole network, separate K, Q and V
//! projections), the count the factorisation started from.

use std::time::Instant;

use burn::tensor::{Tensor, TensorData};

use crate::BackendKind;

/// The sizes that fix the cost of one optimizer step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepShape {
    /// Known identities; the vocabulary has V = `identities × attributes` rows.
    pub identities: usize,
    /// Attributes of the vocabulary.
    pub attributes: usize,
    /// R, the vocabulary rows the data uses (its items and its behaviours' targets), the rows
    /// of the factored step's tables; at most V.
    pub rows: usize,
    /// Q, the held rows that are behaviours' targets (the scores' queries).
    pub queries: usize,
    /// K, the held rows that are states' items (the scores' keys and the values).
    pub keys: usize,
    /// Width of an identity embedding; an item vector has d_in = 2 × `identity_dim` entries.
    pub identity_dim: usize,
    /// Width of the shared MLP's layers.
    pub d_hidden: usize,
    /// Width of keys, queries and values.
    pub d_k: usize,
    /// (X, b) pairs per batch.
    pub batch: usize,
    /// Item slots per pair (the longest state of the data).
    pub slots: usize,
    /// Whether the identity embeddings are trained (their gradient is one more product).
    pub trainable_identities: bool,
}

/// One matrix product `[m, k] × [k, n]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Gemm {
    /// Rows of the left factor and of the product.
    pub m: usize,
    /// The shared dimension.
    pub k: usize,
    /// Columns of the right factor and of the product.
    pub n: usize,
}

impl Gemm {
    /// Its floating-point operations: one multiply and one add per term, 2·m·k·n.
    pub fn flops(&self) -> f64 {
        2.0 * (self.m * self.k * self.n) as f64
    }
}

/// The floating-point operations of one optimizer step, by kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFlops {
    /// The matrix products, forward and backward ([`StepShape::gemms`]).
    pub gemm: f64,
    /// The pairs' gathers, softmax, logits and BCE, forward and backward: 14 per item slot
    /// and 20 per pair (padding slots included).
    pub pairs: f64,
    /// Adam: 12 per weight.
    pub optimizer: f64,
}

impl StepFlops {
    /// All of them.
    pub fn total(&self) -> f64 {
        self.gemm + self.pairs + self.optimizer
    }
}

impl StepShape {
    /// V, the vocabulary rows.
    pub fn vocabulary(&self) -> usize {
        self.identities * self.attributes
    }

    /// d_in, the width of an item vector.
    pub fn d_in(&self) -> usize {
        2 * self.identity_dim
    }

    /// The number of trainable weights.
    pub fn weights(&self) -> usize {
        let (h, dk) = (self.d_hidden, self.d_k);
        let table = if self.trainable_identities {
            self.identities * self.identity_dim
        } else {
            0
        };
        (self.d_in() + 1) * h + (h + 1) * h + 3 * (h + 1) * dk + dk + 1 + table
    }

    /// Every matrix product of one factored step, forward then backward. With D = identities +
    /// attributes distinct first-layer rows, R held rows of which Q queries and K keys, and
    /// h̃ = [h ‖ 1] (H′ = d_hidden + 1 columns): forward Y = [E·W₁_id; B·W₁_attr] (the
    /// identities' vectors and the attributes' blocks through their halves of W₁,
    /// `[identities, d_id]·[d_id, H]` and `[attributes, d_id]·[d_id, H]`),
    /// M = W̃_q·W̃_kᵀ (`[H′, d_k]·[d_k, H′]`), the rows' pre-activations spread·Y
    /// (`[R, D]·[D, H]`), the second layer, c = W̃_v·w_out, G = h̃_k·Mᵀ (`[K, H′]·[H′, H′]`),
    /// S = h̃_q·Gᵀ (`[Q, H′]·[H′, K]`) and vs = h̃_k·c; backward both factors' gradients of
    /// each, except the constant inputs' (spread, B, and E for frozen embeddings).
    pub fn gemms(&self) -> Vec<Gemm> {
        let g = |m, k, n| Gemm { m, k, n };
        let (v, h, dk) = (self.rows, self.d_hidden, self.d_k);
        let (n, a, dim) = (self.identities, self.attributes, self.identity_dim);
        let (d, ht) = (n + a, self.d_hidden + 1);
        let (q, k) = (self.queries, self.keys);
        let mut out = vec![
            // Forward.
            g(n, dim, h),
            g(a, dim, h),
            g(ht, dk, ht),
            g(v, d, h),
            g(v, h, h),
            g(ht, dk, 1),
            g(k, ht, ht),
            g(q, ht, k),
            g(k, ht, 1),
            // Backward, last product first.
            g(q, k, ht),
            g(k, q, ht),
            g(ht, k, 1),
            g(ht, 1, dk),
            g(dk, ht, 1),
            g(ht, k, ht),
            g(ht, ht, dk),
            g(ht, ht, dk),
            g(k, ht, ht),
            g(k, 1, ht),
            g(h, v, h),
            g(v, h, h),
            g(d, v, h),
            g(dim, n, h),
            g(dim, a, h),
        ];
        if self.trainable_identities {
            out.push(g(n, h, dim));
        }
        out
    }

    /// The step's floating-point operations, counted.
    pub fn flops(&self) -> StepFlops {
        let items = (self.batch * self.slots) as f64;
        StepFlops {
            gemm: self.gemms().iter().map(Gemm::flops).sum(),
            pairs: 14.0 * items + 20.0 * self.batch as f64,
            optimizer: 12.0 * self.weights() as f64,
        }
    }

    /// The matrix products of the same step in the plain form: all V rows' d_in-wide inputs
    /// through both layers, K, Q and V projected apart (`[V, H]·[H, d_k]` each), vs = V·w_out
    /// and S = Q·Kᵀ, forward and backward (the first layer's input gradient only for trainable
    /// embeddings).
    pub fn plain_form_gemms(&self) -> Vec<Gemm> {
        let g = |m, k, n| Gemm { m, k, n };
        let (v, d_in, h, dk) = (self.vocabulary(), self.d_in(), self.d_hidden, self.d_k);
        let mut out = vec![g(v, d_in, h), g(v, h, h)];
        out.extend([g(v, h, dk); 3]);
        out.extend([g(v, dk, 1), g(v, dk, v)]);
        out.extend([g(v, v, dk), g(dk, v, v)]);
        out.extend([g(v, 1, dk), g(dk, v, 1)]);
        for _ in 0..3 {
            out.extend([g(v, dk, h), g(h, v, dk)]);
        }
        out.extend([g(v, h, h), g(h, v, h), g(d_in, v, h)]);
        if self.trainable_identities {
            out.push(g(v, h, d_in));
        }
        out
    }

    /// The plain form's matrix-product operations ([`plain_form_gemms`](Self::plain_form_gemms)).
    pub fn plain_form_flops(&self) -> f64 {
        self.plain_form_gemms().iter().map(Gemm::flops).sum()
    }
}

/// Seconds per pass of the matrix products `gemms`, each a plain burn matmul of contiguous
/// operands on `backend`'s device (no autodiff): the median of `passes` timed passes, after one
/// untimed pass. The speed these shapes allow on this machine, the ceiling for a step made of
/// them.
pub fn gemm_seconds(gemms: &[Gemm], passes: usize, backend: BackendKind) -> f64 {
    let device = backend.device();
    let operand = |rows: usize, cols: usize| {
        let values: Vec<f32> = (0..rows * cols)
            .map(|i| ((i * 7919 % 1000) as f32 - 500.0) * 1e-3)
            .collect();
        Tensor::<2>::from_data(TensorData::new(values, [rows, cols]), &device)
    };
    let operands: Vec<(Tensor<2>, Tensor<2>)> = gemms
        .iter()
        .map(|g| (operand(g.m, g.k), operand(g.k, g.n)))
        .collect();
    // The CPU backends run each operation when it is called, as the training step's do.
    let pass = || {
        for (a, b) in &operands {
            std::hint::black_box(a.clone().matmul(b.clone()));
        }
    };
    pass();
    let mut times: Vec<f64> = (0..passes.max(1))
        .map(|_| {
            let t = Instant::now();
            pass();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Freeze-Wand at the paper's sizes: 32 identities × 6 attributes, batch 2048 of 10 slots.
    fn freeze_wand() -> StepShape {
        StepShape {
            identities: 32,
            attributes: 6,
            rows: 192,
            queries: 160,
            keys: 96,
            identity_dim: 300,
            d_hidden: 128,
            d_k: 256,
            batch: 2048,
            slots: 10,
            trainable_identities: false,
        }
    }

    #[test]
    fn the_counts_follow_the_shapes() {
        let s = freeze_wand();
        let (v, d_in, h, dk, d, ht) = (192.0, 600.0, 128.0, 256.0, 38.0, 129.0);
        let (q, k) = (160.0, 96.0);
        // Forward products once, backward twice, except the constant factors' gradients.
        let macs = 2.0 * d * (d_in / 2.0) * h
            + 2.0 * v * d * h
            + 3.0 * v * h * h
            + 3.0 * ht * dk * ht
            + 3.0 * k * ht * ht
            + 3.0 * q * ht * k
            + 3.0 * ht * dk
            + 3.0 * k * ht;
        let flops = s.flops();
        assert_eq!(flops.gemm, 2.0 * macs);
        assert_eq!(flops.pairs, 14.0 * 2048.0 * 10.0 + 20.0 * 2048.0);
        assert_eq!(s.weights(), 76_928 + 16_512 + 3 * 33_024 + 257);
        assert_eq!(flops.optimizer, 12.0 * s.weights() as f64);
        assert!((flops.gemm / 1e6 - 75.8).abs() < 0.1, "{}", flops.gemm);
        // The plain form: enc1 forward and weight gradient, enc2, K/Q/V, vs and S three times.
        let plain = 2.0 * v * d_in * h + 3.0 * (v * h * h + 3.0 * v * h * dk + v * dk + v * v * dk);
        assert_eq!(s.plain_form_flops(), 2.0 * plain);
        assert!((s.plain_form_flops() / 1e6 - 248.1).abs() < 0.1);
        // Trainable embeddings add the first layer's input gradient to both.
        let t = StepShape {
            trainable_identities: true,
            ..s
        };
        assert_eq!(t.flops().gemm - flops.gemm, 2.0 * 32.0 * h * 300.0);
        assert_eq!(
            t.plain_form_flops() - s.plain_form_flops(),
            2.0 * v * h * d_in
        );
        assert_eq!(t.weights() - s.weights(), 32 * 300);
    }

    #[test]
    fn plain_matmuls_are_timed() {
        let gemms = [Gemm { m: 8, k: 4, n: 2 }, Gemm { m: 1, k: 3, n: 5 }];
        let t = gemm_seconds(&gemms, 3, BackendKind::Flex);
        assert!(t > 0.0 && t < 1.0, "{t}");
    }
}
