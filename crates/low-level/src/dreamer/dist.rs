//! Dreamer-v3's distributions: symlog squashing, the two-hot discrete regression of rewards
//! and values, categorical latents with a uniform mix, sampled on the host from ChaCha
//! streams, with straight-through gradients.

use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::{Tensor, TensorData};
use mead_abstraction::rng::{ComponentRng, unit};

/// sign(x) · ln(1 + |x|).
pub(crate) fn symlog(x: f32) -> f32 {
    x.signum() * x.abs().ln_1p()
}

/// sign(x) · (e^|x| − 1), the inverse of [`symlog`].
pub(crate) fn symexp(x: f32) -> f32 {
    x.signum() * x.abs().exp_m1()
}

/// The two-hot encoding over bins spread evenly in symlog space over [−20, 20].
#[derive(Clone, Debug)]
pub(crate) struct TwoHot {
    bins: Vec<f32>,
}

impl TwoHot {
    /// `n` bins (at least 3).
    pub fn new(n: usize) -> Self {
        let step = 40.0 / (n - 1) as f32;
        Self {
            bins: (0..n).map(|i| -20.0 + step * i as f32).collect(),
        }
    }

    /// The number of bins.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// Writes the two-hot target of `y` (its symlog split between the two nearest bins)
    /// into `out`, which is zeroed first.
    pub fn encode(&self, y: f32, out: &mut [f32]) {
        out.fill(0.0);
        let x = symlog(y).clamp(self.bins[0], self.bins[self.bins.len() - 1]);
        let step = self.bins[1] - self.bins[0];
        let pos = (x - self.bins[0]) / step;
        let below = (pos.floor() as usize).min(self.bins.len() - 2);
        let w = (x - self.bins[below]) / step;
        out[below] = 1.0 - w;
        out[below + 1] = w;
    }

    /// The predicted value of rows of logits `[R, bins]`: symexp of the expected bin.
    pub fn decode(&self, logits: Tensor<2>) -> Vec<f32> {
        let [rows, n] = logits.dims();
        let bins =
            Tensor::<2>::from_data(TensorData::new(self.bins.clone(), [n, 1]), &logits.device());
        let expected = softmax(logits, 1).matmul(bins).reshape([rows]);
        read(expected).into_iter().map(symexp).collect()
    }

    /// −Σ target · log softmax(logits) per row: the two-hot cross-entropy, `[R]`.
    pub fn loss(&self, logits: Tensor<2>, targets: &[f32]) -> Tensor<1> {
        let [rows, n] = logits.dims();
        let t = Tensor::<2>::from_data(
            TensorData::new(targets.to_vec(), [rows, n]),
            &logits.device(),
        );
        (log_softmax(logits, 1) * t)
            .sum_dim(1)
            .neg()
            .reshape([rows])
    }

    /// The two-hot targets of `values`, row after row.
    pub fn targets(&self, values: &[f32]) -> Vec<f32> {
        let n = self.len();
        let mut out = vec![0.0; values.len() * n];
        for (v, row) in values.iter().zip(out.chunks_exact_mut(n)) {
            self.encode(*v, row);
        }
        out
    }
}

/// A tensor's values on the host.
pub(crate) fn read<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .expect("f32 data")
}

/// log of (1 − mix) · softmax(logits) + mix / C over the last axis of `[R, S, C]`.
pub(crate) fn mixed_log_probs(logits: Tensor<3>, mix: f64) -> Tensor<3> {
    if mix == 0.0 {
        return log_softmax(logits, 2);
    }
    let c = logits.dims()[2] as f64;
    softmax(logits, 2)
        .mul_scalar(1.0 - mix)
        .add_scalar(mix / c)
        .log()
}

/// One sample per categorical of `log_probs` `[R, S, C]`, drawn on the host by inverse CDF,
/// as one-hot rows `[R, S·C]` plus the straight-through gradient of the probabilities.
pub(crate) fn sample_straight_through(log_probs: Tensor<3>, rng: &mut ComponentRng) -> Tensor<2> {
    let [r, s, c] = log_probs.dims();
    let probs = log_probs.exp();
    let host = read(probs.clone());
    let onehot = sample_one_hot(&host, c, rng);
    let sample = Tensor::<3>::from_data(TensorData::new(onehot, [r, s, c]), &probs.device());
    (sample + probs.clone() - probs.detach()).reshape([r, s * c])
}

/// One category per row of `c` probabilities, as one-hot rows.
pub(crate) fn sample_one_hot(probs: &[f32], c: usize, rng: &mut ComponentRng) -> Vec<f32> {
    let mut out = vec![0.0; probs.len()];
    for (p, o) in probs.chunks_exact(c).zip(out.chunks_exact_mut(c)) {
        o[sample_index(p, rng)] = 1.0;
    }
    out
}

/// One index drawn from `probs` (which sum to about one) by inverse CDF; the last positive
/// entry takes any rounding remainder.
pub(crate) fn sample_index(probs: &[f32], rng: &mut ComponentRng) -> usize {
    let u = unit(rng) as f32 * probs.iter().sum::<f32>();
    let mut acc = 0.0;
    let mut last = 0;
    for (i, &p) in probs.iter().enumerate() {
        if p > 0.0 {
            acc += p;
            last = i;
            if u < acc {
                return i;
            }
        }
    }
    last
}

/// Σ over latents of KL(p ‖ q) from log-probabilities `[R, S, C]`, per row `[R]`.
pub(crate) fn kl(log_p: Tensor<3>, log_q: Tensor<3>) -> Tensor<1> {
    let r = log_p.dims()[0];
    (log_p.clone().exp() * (log_p - log_q))
        .sum_dim(2)
        .sum_dim(1)
        .reshape([r])
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Device;
    use mead_abstraction::rng::component_rng;

    #[test]
    fn symlog_and_symexp_invert_each_other() {
        for x in [-1e4f32, -3.0, -0.5, 0.0, 0.2, 7.0, 1e5] {
            assert!(
                (symexp(symlog(x)) - x).abs() <= 1e-4 * x.abs().max(1.0),
                "{x}"
            );
        }
    }

    #[test]
    fn two_hot_targets_decode_to_their_value() {
        let th = TwoHot::new(255);
        let values = [-250.0f32, -1.0, 0.0, 0.3, 1.0, 12.5];
        let targets = th.targets(&values);
        // Logits whose softmax is the target: log of it, −∞ held off by a floor.
        let logits: Vec<f32> = targets.iter().map(|&t| t.max(1e-30).ln()).collect();
        let t = Tensor::<2>::from_data(
            TensorData::new(logits, [values.len(), 255]),
            &Device::flex(),
        );
        for (got, want) in th.decode(t).iter().zip(values) {
            assert!(
                (got - want).abs() <= 1e-3 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn samples_follow_their_probabilities() {
        let mut rng = component_rng(3, "t");
        let probs = [0.1f32, 0.0, 0.6, 0.3];
        let mut counts = [0usize; 4];
        for _ in 0..20_000 {
            counts[sample_index(&probs, &mut rng)] += 1;
        }
        assert_eq!(counts[1], 0);
        for (c, p) in counts.iter().zip(probs) {
            assert!((*c as f32 / 20_000.0 - p).abs() < 0.015, "{counts:?}");
        }
    }

    #[test]
    fn the_kl_of_a_distribution_with_itself_is_zero_and_positive_otherwise() {
        let d = Device::flex();
        let a =
            Tensor::<3>::from_data(TensorData::new(vec![0.0f32, 1.0, 2.0, -1.0], [1, 2, 2]), &d);
        let b =
            Tensor::<3>::from_data(TensorData::new(vec![1.0f32, 0.0, 2.0, -1.0], [1, 2, 2]), &d);
        let (la, lb) = (mixed_log_probs(a, 0.01), mixed_log_probs(b, 0.01));
        assert!(read(kl(la.clone(), la.clone()))[0].abs() < 1e-6);
        assert!(read(kl(la, lb))[0] > 0.1);
    }
}
