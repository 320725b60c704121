//! Seed streams: one independent ChaCha stream per component, derived from one seed.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// The random generator every component uses.
pub type ComponentRng = ChaCha8Rng;

/// An independent stream for `component` (e.g. `"env"`, `"behaviours"`) under `seed`.
///
/// The same (seed, component) always gives the same stream, and different components give
/// unrelated streams, so adding a component never shifts another's random numbers.
pub fn component_rng(seed: u64, component: &str) -> ComponentRng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(fnv1a64(component.as_bytes()));
    rng
}

/// Where a [`ComponentRng`] is in its stream, to save and restore it exactly (checkpoints).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RngState {
    /// The 32-byte key, as 64 hex digits.
    pub seed: String,
    /// The stream.
    pub stream: u64,
    /// The position in the stream, in 32-bit words (a decimal string: it needs 128 bits).
    pub word_pos: String,
}

impl RngState {
    /// Where `rng` is now.
    pub fn of(rng: &ComponentRng) -> Self {
        Self {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    /// The generator at this position; the error names the malformed field.
    pub fn restore(&self) -> Result<ComponentRng, String> {
        let bad_seed = || format!("rng seed {:?} is not 64 hex digits", self.seed);
        if self.seed.len() != 64 || !self.seed.is_ascii() {
            return Err(bad_seed());
        }
        let mut seed = [0u8; 32];
        for (i, byte) in seed.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&self.seed[2 * i..2 * i + 2], 16).map_err(|_| bad_seed())?;
        }
        let word_pos: u128 = self
            .word_pos
            .parse()
            .map_err(|_| format!("rng word_pos {:?} is not a number", self.word_pos))?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }
}

/// A uniform integer in `0..n` without modulo bias (Lemire's method). `n` must be positive.
pub fn below(rng: &mut impl Rng, n: u32) -> u32 {
    assert!(n > 0, "below(0) has no value to return");
    let mut m = u64::from(rng.next_u32()) * u64::from(n);
    if (m as u32) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u32) < threshold {
            m = u64::from(rng.next_u32()) * u64::from(n);
        }
    }
    (m >> 32) as u32
}

/// A uniform float in [0, 1) with 53 random bits.
pub fn unit(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The 64-bit FNV-1a hash: stable across platforms and releases (unlike `std`'s hasher).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let mut a = component_rng(7, "env");
        let mut b = component_rng(7, "env");
        let mut c = component_rng(7, "behaviours");
        let xs: Vec<u32> = (0..4).map(|_| a.next_u32()).collect();
        let ys: Vec<u32> = (0..4).map(|_| b.next_u32()).collect();
        let zs: Vec<u32> = (0..4).map(|_| c.next_u32()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn a_saved_stream_continues_where_it_was() {
        let mut a = component_rng(11, "env");
        for _ in 0..5 {
            a.next_u32();
        }
        let state = RngState::of(&a);
        let json = serde_json::to_string(&state).unwrap();
        let mut b = serde_json::from_str::<RngState>(&json)
            .unwrap()
            .restore()
            .unwrap();
        let xs: Vec<u64> = (0..4).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..4).map(|_| b.next_u64()).collect();
        assert_eq!(xs, ys);
        let bad = RngState {
            seed: "zz".into(),
            ..state
        };
        assert!(bad.restore().unwrap_err().contains("hex"));
    }

    #[test]
    fn below_is_roughly_uniform() {
        let mut rng = component_rng(1, "test");
        let mut counts = [0u32; 7];
        for _ in 0..70_000 {
            counts[below(&mut rng, 7) as usize] += 1;
        }
        // Each bin expects 10000 with sd ≈ 93; 5 sd is a loose, never-flaky bound.
        assert!(
            counts.iter().all(|&c| (c as i64 - 10_000).abs() < 470),
            "{counts:?}"
        );
    }

    #[test]
    fn unit_stays_in_the_half_open_interval() {
        let mut rng = component_rng(2, "test");
        assert!(
            (0..10_000)
                .map(|_| unit(&mut rng))
                .all(|u| (0.0..1.0).contains(&u))
        );
    }
}
