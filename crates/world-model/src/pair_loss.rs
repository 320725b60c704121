//! The pair-table tail of an optimizer step on the host: each (X, b) pair of the batch gathers
//! its scores S[b, item_j] and values vs[item_j] from the tables, then the masked softmax over
//! the item slots, the logit, the BCE against ρ and their gradient with respect to the tables,
//! in one pass over the batch ([`table_grad`](crate::table_grad) takes it back through the
//! network).
//!
//! Per pair the math is the plain burn form's
//! ([`AttentionNet::pair_logits`](crate::net::AttentionNet::pair_logits) and the BCE of the
//! fit): padded slots get no weight (the burn form masks them with −1e9, whose exponential is
//! exactly 0 in f32), an empty state's logit is the output bias, and a two-item behaviour adds
//! its second change's scores (its query is q(c₁) + q(c₂)).

use crate::dataset::TrainingSet;

/// The batch's logits and targets, and the gradient of its mean BCE with respect to the pair
/// tables; the buffers are reused from step to step.
#[derive(Clone, Debug, Default)]
pub(crate) struct PairLoss {
    /// `[pairs]` the logits z.
    pub logits: Vec<f32>,
    /// `[pairs]` the targets ρ.
    pub targets: Vec<f32>,
    /// `[Q·K]` ∂L/∂S over the tables' Q query and K key rows, query-major (`S[b·K + j]`).
    pub grad_s: Vec<f32>,
    /// `[K]` ∂L/∂vs.
    pub grad_vs: Vec<f32>,
    /// ∂L/∂bias.
    pub grad_bias: f64,
    /// One pair's scores, then softmax weights, per item.
    weights: Vec<f32>,
}

impl PairLoss {
    /// Runs the pairs `indices` of `data` (compacted: behaviours on query rows, items on key
    /// rows) through the tables `s` (`[queries·keys]`), `vs` (`[keys]`) and `bias`: fills the
    /// logits, the targets and the gradient of the batch's mean BCE (1 − ρ)·z − log σ(z). The
    /// softmax runs in f32 as the burn form's does; the logit's weighted sum and ∂L/∂z in f64.
    pub fn compute(
        &mut self,
        data: &TrainingSet,
        indices: &[u32],
        (queries, keys): (usize, usize),
        tables: (&[f32], &[f32], f32),
    ) {
        let (s, vs, bias) = tables;
        assert_eq!(
            (s.len(), vs.len()),
            (queries * keys, keys),
            "tables of `queries` × `keys` rows"
        );
        let slots = data.slots;
        self.logits.clear();
        self.targets.clear();
        self.grad_s.clear();
        self.grad_s.resize(queries * keys, 0.0);
        self.grad_vs.clear();
        self.grad_vs.resize(keys, 0.0);
        self.weights.resize(slots, 0.0);
        let scale = 1.0 / indices.len().max(1) as f64;
        let bias = f64::from(bias);
        let mut grad_bias = 0.0;
        for &i in indices {
            let i = i as usize;
            let len = data.lengths[i] as usize;
            let items = &data.item_rows[i * slots..i * slots + len];
            let first_at = data.behaviour_rows[i] as usize * keys;
            let second_at = data.second_rows[i].map(|r| r as usize * keys);
            let first = &s[first_at..first_at + keys];
            let second = second_at.map(|at| &s[at..at + keys]);
            let w = &mut self.weights[..len];
            // Scores, then softmax weights over the items (padding takes no part).
            match second {
                None => {
                    for (w, &item) in w.iter_mut().zip(items) {
                        *w = first[item as usize];
                    }
                }
                Some(second) => {
                    for (w, &item) in w.iter_mut().zip(items) {
                        *w = first[item as usize] + second[item as usize];
                    }
                }
            }
            let max = w.iter().fold(f32::NEG_INFINITY, |m, &x| m.max(x));
            let mut total = 0.0f32;
            for w in w.iter_mut() {
                *w = (*w - max).exp();
                total += *w;
            }
            let mut attended = 0.0f64;
            for (w, &item) in w.iter_mut().zip(items) {
                *w /= total;
                attended += f64::from(*w) * f64::from(vs[item as usize]);
            }
            let z = attended + bias;
            let rho = data.rho[i];
            self.logits.push(z as f32);
            self.targets.push(rho);
            // ∂L/∂z = (σ(z) − ρ)/B, then back through the attention.
            let dz = (sigmoid(z) - f64::from(rho)) * scale;
            grad_bias += dz;
            for (&w, &item) in w.iter().zip(items) {
                let item = item as usize;
                let dw = dz * f64::from(w);
                self.grad_vs[item] += dw as f32;
                let dx = (dw * (f64::from(vs[item]) - attended)) as f32;
                self.grad_s[first_at + item] += dx;
                if let Some(at) = second_at {
                    self.grad_s[at + item] += dx;
                }
            }
        }
        self.grad_bias = grad_bias;
    }
}

impl PairLoss {
    /// The mean BCE-with-logits of the last [`compute`](Self::compute)'s batch against its
    /// soft targets (computed only when asked: the fit reports the last batch's).
    pub fn last_loss(&self) -> f64 {
        batch_loss(&self.logits, &self.targets)
    }
}

/// Mean BCE-with-logits (1 − ρ)·z − log σ(z) of `logits` against the soft targets `rho`.
pub(crate) fn batch_loss(logits: &[f32], rho: &[f32]) -> f64 {
    let n = logits.len().max(1) as f64;
    let mut loss = 0.0;
    for (&z, &r) in logits.iter().zip(rho) {
        let (z, r) = (f64::from(z), f64::from(r));
        // softplus(−z) = −log σ(z), computed stably.
        let softplus = (-z).max(0.0) + (-z.abs()).exp().ln_1p();
        loss += (1.0 - r) * z + softplus;
    }
    loss / n
}

/// The logistic function, without overflow for large |z|.
fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two vocabulary rows; pairs: an empty state, a one-item state with padding, a two-item
    /// state with a duplicate, a two-item behaviour.
    fn data() -> TrainingSet {
        TrainingSet {
            slots: 3,
            item_rows: vec![0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0],
            pad: vec![
                true, true, true, false, true, true, false, false, false, false, false, true,
            ],
            lengths: vec![0, 1, 3, 2],
            behaviour_rows: vec![1, 0, 1, 0],
            second_rows: vec![None, None, None, Some(1)],
            joint: Vec::new(),
            rho: vec![0.3, 0.9, 0.1, 0.6],
        }
    }

    fn loss_of(data: &TrainingSet, s: &[f32], vs: &[f32], bias: f32) -> f64 {
        let mut l = PairLoss::default();
        l.compute(data, &[0, 1, 2, 3], (2, 2), (s, vs, bias));
        let n = l.logits.len() as f64;
        l.logits
            .iter()
            .zip(&l.targets)
            .map(|(&z, &r)| {
                let (z, r) = (f64::from(z), f64::from(r));
                (1.0 - r) * z - sigmoid(z).ln()
            })
            .sum::<f64>()
            / n
    }

    #[test]
    fn the_empty_state_is_the_bias_and_one_item_is_its_value() {
        let (s, vs) = ([0.5, -1.0, 2.0, 0.25], [1.5, -0.5]);
        let mut l = PairLoss::default();
        l.compute(&data(), &[0, 1], (2, 2), (&s, &vs, 0.2));
        assert_eq!(l.logits[0], 0.2);
        assert!((l.logits[1] - (-0.5 + 0.2)).abs() < 1e-7, "{:?}", l.logits);
        assert_eq!(l.targets, [0.3, 0.9]);
    }

    #[test]
    fn the_gradient_is_the_loss_derivative() {
        let data = data();
        let (s, vs, bias) = ([0.5f32, -1.0, 2.0, 0.25], [1.5f32, -0.5], 0.2f32);
        let mut l = PairLoss::default();
        l.compute(&data, &[0, 1, 2, 3], (2, 2), (&s, &vs, bias));
        // Central differences in f32 inputs: step 1e-2 keeps the rounding error small.
        let h = 1e-2f32;
        let check = |analytic: f64, plus: f64, minus: f64| {
            let numeric = (plus - minus) / (2.0 * f64::from(h));
            assert!((analytic - numeric).abs() < 1e-4, "{analytic} vs {numeric}");
        };
        for k in 0..4 {
            let (mut p, mut m) = (s, s);
            p[k] += h;
            m[k] -= h;
            check(
                f64::from(l.grad_s[k]),
                loss_of(&data, &p, &vs, bias),
                loss_of(&data, &m, &vs, bias),
            );
        }
        for k in 0..2 {
            let (mut p, mut m) = (vs, vs);
            p[k] += h;
            m[k] -= h;
            check(
                f64::from(l.grad_vs[k]),
                loss_of(&data, &s, &p, bias),
                loss_of(&data, &s, &m, bias),
            );
        }
        check(
            l.grad_bias,
            loss_of(&data, &s, &vs, bias + h),
            loss_of(&data, &s, &vs, bias - h),
        );
    }
}
