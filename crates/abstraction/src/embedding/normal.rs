//! Portable standard normals: the same bits on every IEEE-754 platform.
//!
//! `f64::ln` calls the platform's `libm`, whose last bit may differ between systems, so the
//! hashed embedder uses [`ln`] below, built only from `+ - × ÷` and bit manipulation (all
//! correctly rounded by IEEE 754; Rust never fuses them into FMAs on its own), and the
//! polar form of the Box–Muller transform, which needs `ln` and `sqrt` (also correctly rounded)
//! but no `sin`/`cos`.

use rand_chacha::rand_core::Rng;

use crate::rng;

/// Adds `weight` × a vector of i.i.d. standard normals from `rng` to `acc`, component by
/// component. Normals are drawn in pairs; for an odd length the last pair's second is dropped.
pub(super) fn add_standard_normals(acc: &mut [f64], rng: &mut impl Rng, weight: f64) {
    for pair in acc.chunks_mut(2) {
        let (z0, z1) = normal_pair(rng);
        pair[0] += weight * z0;
        if let Some(second) = pair.get_mut(1) {
            *second += weight * z1;
        }
    }
}

/// Two independent standard normals by the polar (Marsaglia) form of Box–Muller: draw (u, v)
/// uniform in [-1, 1)², reject unless 0 < s = u² + v² < 1, return (u, v) · √(−2 ln s / s).
pub(super) fn normal_pair(rng: &mut impl Rng) -> (f64, f64) {
    loop {
        // 2·unit − 1 is exact: unit is a multiple of 2⁻⁵³ in [0, 1).
        let u = 2.0 * rng::unit(rng) - 1.0;
        let v = 2.0 * rng::unit(rng) - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let factor = (-2.0 * ln(s) / s).sqrt();
            return (u * factor, v * factor);
        }
    }
}

/// The natural logarithm of a positive finite `x`, to about 1 ulp, from basic IEEE operations.
///
/// Writes x = m · 2ᵉ with m in [√½, √2], then ln m = 2 atanh(s) with s = (m − 1)/(m + 1),
/// |s| ≤ 0.172, summed as the series 2 Σₖ s²ᵏ⁺¹/(2k + 1) up to k = 12 (next term < 1e-19).
pub(super) fn ln(x: f64) -> f64 {
    debug_assert!(x > 0.0 && x.is_finite(), "ln({x}) is outside (0, ∞)");
    const MANTISSA_BITS: u32 = 52;
    const MANTISSA_MASK: u64 = (1 << MANTISSA_BITS) - 1;
    const EXPONENT_BIAS: i64 = 1023;
    const TWO_POW_54: f64 = (1u64 << 54) as f64;
    const TERMS: u32 = 13;

    let (bits, mut exponent) = if x.to_bits() >> MANTISSA_BITS == 0 {
        // Subnormal: scale into the normal range first (exact).
        ((x * TWO_POW_54).to_bits(), -54)
    } else {
        (x.to_bits(), 0)
    };
    exponent += ((bits >> MANTISSA_BITS) & 0x7ff) as i64 - EXPONENT_BIAS;
    let mut m = f64::from_bits((bits & MANTISSA_MASK) | ((EXPONENT_BIAS as u64) << MANTISSA_BITS));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        exponent += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut series = 1.0 / f64::from(2 * TERMS - 1);
    for k in (0..TERMS - 1).rev() {
        series = series * s2 + 1.0 / f64::from(2 * k + 1);
    }
    exponent as f64 * std::f64::consts::LN_2 + 2.0 * s * series
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::component_rng;

    #[test]
    fn the_portable_logarithm_matches_the_platform_one_to_rounding() {
        let mut rng = component_rng(3, "ln");
        let mut xs: Vec<f64> = vec![1.0, 0.5, 2.0, std::f64::consts::E, 1e-300, 5e-324, 1e300];
        xs.extend((0..20_000).map(|_| 1.0 - rng::unit(&mut rng)));
        xs.extend((0..2_000).map(|i| (1.0 - rng::unit(&mut rng)) * 2f64.powi(i % 600 - 300)));
        for x in xs {
            let (mine, reference) = (ln(x), x.ln());
            let tolerance = 4.0 * f64::EPSILON * reference.abs().max(1.0);
            assert!(
                (mine - reference).abs() <= tolerance,
                "ln({x:e}) = {mine:e}, platform says {reference:e}"
            );
        }
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn draws_look_standard_normal() {
        let mut rng = component_rng(11, "normals");
        let n = 200_000;
        let mut acc = vec![0.0; n];
        add_standard_normals(&mut acc, &mut rng, 1.0);
        let mean = acc.iter().sum::<f64>() / n as f64;
        let var = acc.iter().map(|z| (z - mean) * (z - mean)).sum::<f64>() / n as f64;
        let within_one_sd = acc.iter().filter(|z| z.abs() < 1.0).count() as f64 / n as f64;
        // Standard errors: mean 0.0022, variance 0.0032, P(|z| < 1) = 0.6827 ± 0.0010.
        assert!(mean.abs() < 0.012, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
        assert!((within_one_sd - 0.6827).abs() < 0.005, "{within_one_sd}");
    }

    #[test]
    fn odd_lengths_are_filled_and_weights_scale_the_draws() {
        let mut a = vec![0.0; 5];
        let mut b = vec![0.0; 5];
        add_standard_normals(&mut a, &mut component_rng(5, "w"), 1.0);
        add_standard_normals(&mut b, &mut component_rng(5, "w"), 0.5);
        assert!(a.iter().all(|&z| z != 0.0));
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x * 0.5, *y);
        }
    }
}
