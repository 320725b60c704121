//! Seeded initial weights drawn on the host: orthogonal matrices, as PPO implementations use.
//!
//! burn's backend seed is process-global, so the initial values are drawn here from a ChaCha
//! stream the caller owns (as in `mead-world-model`), which keeps every run reproducible
//! whatever else the process does.

use mead_abstraction::rng::{ComponentRng, unit};

/// One standard normal draw (Box–Muller on two unit floats).
pub(crate) fn standard_normal(rng: &mut ComponentRng) -> f64 {
    let u = 1.0 - unit(rng); // in (0, 1], so the log is finite
    let v = unit(rng);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// A `[d_in, d_out]` row-major weight (burn's layout, y = x·W) that is `gain` times a random
/// semi-orthogonal matrix: orthonormal columns when `d_in ≥ d_out`, orthonormal rows otherwise.
/// This is PyTorch's `orthogonal_` (a Gaussian matrix through QR), done by modified
/// Gram–Schmidt, which yields R with a positive diagonal and so a Haar-distributed Q.
pub(crate) fn orthogonal(rng: &mut ComponentRng, d_in: usize, d_out: usize, gain: f64) -> Vec<f32> {
    let (tall, short) = (d_in.max(d_out), d_in.min(d_out));
    // `short` column vectors of length `tall`, orthonormalised in turn.
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(short);
    while columns.len() < short {
        let mut v: Vec<f64> = (0..tall).map(|_| standard_normal(rng)).collect();
        for q in &columns {
            let dot: f64 = v.iter().zip(q).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(q).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-8 {
            v.iter_mut().for_each(|a| *a /= norm);
            columns.push(v);
        }
    }
    let mut weight = vec![0.0f32; d_in * d_out];
    for (c, column) in columns.iter().enumerate() {
        for (r, &value) in column.iter().enumerate() {
            // Tall matrix: W[r][c]; wide matrix: W = Qᵀ, so W[c][r].
            let at = if d_in >= d_out {
                r * d_out + c
            } else {
                c * d_out + r
            };
            weight[at] = (gain * value) as f32;
        }
    }
    weight
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    /// WᵀW (tall) or WWᵀ (wide), divided by gain².
    fn gram(w: &[f32], d_in: usize, d_out: usize, gain: f64) -> Vec<Vec<f64>> {
        let at = |r: usize, c: usize| f64::from(w[r * d_out + c]) / gain;
        if d_in >= d_out {
            (0..d_out)
                .map(|i| {
                    (0..d_out)
                        .map(|j| (0..d_in).map(|r| at(r, i) * at(r, j)).sum())
                        .collect()
                })
                .collect()
        } else {
            (0..d_in)
                .map(|i| {
                    (0..d_in)
                        .map(|j| (0..d_out).map(|c| at(i, c) * at(j, c)).sum())
                        .collect()
                })
                .collect()
        }
    }

    #[test]
    fn orthogonal_weights_are_semi_orthogonal_at_the_gain() {
        for (d_in, d_out, gain) in [(7, 3, 2f64.sqrt()), (3, 7, 0.01), (5, 5, 1.0)] {
            let mut rng = component_rng(1, "t");
            let w = orthogonal(&mut rng, d_in, d_out, gain);
            for (i, row) in gram(&w, d_in, d_out, gain).iter().enumerate() {
                for (j, &g) in row.iter().enumerate() {
                    let expected = if i == j { 1.0 } else { 0.0 };
                    assert!(
                        (g - expected).abs() < 1e-5,
                        "{d_in}x{d_out}: [{i}][{j}] = {g}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_same_stream_gives_the_same_weights() {
        let draw = |seed| orthogonal(&mut component_rng(seed, "t"), 4, 6, 1.0);
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }
}
