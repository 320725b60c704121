//! Seeded initial weights, drawn on the host from ChaCha streams.
//!
//! burn's backend seed is process-global (`Device::seed` sets one RNG behind a lock that
//! every thread shares), so two models initialised on two threads would interleave their draws.
//! Drawing the initial values here, from a stream owned by the caller, keeps every fit
//! reproducible whatever else the process does.

use mead_abstraction::Identity;
use mead_abstraction::rng::{ComponentRng, component_rng, unit};

/// `n` draws from U(−1/√fan_in, 1/√fan_in): burn's (and PyTorch's) default `Linear`
/// initialisation, Kaiming-uniform with gain 1/√3, for weights and biases alike.
pub(crate) fn kaiming_uniform(rng: &mut ComponentRng, fan_in: usize, n: usize) -> Vec<f32> {
    let bound = 1.0 / (fan_in as f64).sqrt();
    (0..n)
        .map(|_| ((2.0 * unit(rng) - 1.0) * bound) as f32)
        .collect()
}

/// `n` i.i.d. standard normals (polar Box–Muller).
pub(crate) fn standard_normals(rng: &mut ComponentRng, n: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        let u = 2.0 * unit(rng) - 1.0;
        let v = 2.0 * unit(rng) - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let factor = (-2.0 * s.ln() / s).sqrt();
            out.push((u * factor) as f32);
            out.push((v * factor) as f32);
        }
    }
    out.truncate(n);
    out
}

/// The N(0, 1) identity embedding of `identity` for the trainable-random ablation, as
/// initialised by weight-init seed `seed`.
///
/// Each identity has its own stream, so its initial vector does not depend on the order in which
/// identities were met, and an identity first seen after a fit gets exactly the (untrained)
/// vector it would have started from.
pub fn random_identity_vector(seed: u64, identity: Identity, dim: usize) -> Vec<f32> {
    let mut rng = component_rng(seed, &format!("world-model/identity/{}", identity.0));
    standard_normals(&mut rng, dim)
}

/// The weight-init seeds of one fit: the first for the reset that starts it, the next for each
/// reset at a local minimum.
pub(crate) fn init_seeds(fit_seed: u64) -> ComponentRng {
    component_rng(fit_seed, "world-model/init")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaiming_draws_stay_within_the_bound() {
        let mut rng = component_rng(1, "t");
        let w = kaiming_uniform(&mut rng, 100, 10_000);
        assert!(w.iter().all(|x| x.abs() <= 0.1));
        assert!(w.iter().any(|x| x.abs() > 0.09));
    }

    #[test]
    fn random_identity_vectors_look_standard_normal_and_are_reproducible() {
        let v = random_identity_vector(3, Identity(7), 20_001);
        assert_eq!(v.len(), 20_001);
        assert_eq!(v, random_identity_vector(3, Identity(7), 20_001));
        assert_ne!(v, random_identity_vector(4, Identity(7), 20_001));
        let mean = v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
