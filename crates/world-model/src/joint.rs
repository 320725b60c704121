//! The joint input of a two-item behaviour ([`PairQuery::Joint`](crate::PairQuery::Joint)):
//! x(c₁) + π(x(c₂)), with π one fixed permutation of the coordinates of each half of an item
//! vector (the identity vector and the attribute block alike). Without π the sum of two item
//! vectors [e₁ + e₂ ‖ a₁ + a₂] would not say which attribute goes with which identity.

use mead_abstraction::rng::{below, component_rng};

/// The seed of π's stream: π is part of the model's definition, the same for every run.
const PERMUTATION_SEED: u64 = 0;

/// π over `dim` coordinates: `pi[i]` is the coordinate of x that lands at i.
pub(crate) fn permutation(dim: usize) -> Vec<usize> {
    let mut rng = component_rng(PERMUTATION_SEED, "world-model/pair-permutation");
    let mut pi: Vec<usize> = (0..dim).collect();
    for i in (1..dim).rev() {
        let j = below(&mut rng, u32::try_from(i + 1).expect("a width below 2³²")) as usize;
        pi.swap(i, j);
    }
    pi
}

/// x(c₁) + π(x(c₂)) for item vectors `first` and `second` (`[identity ‖ attribute block]`,
/// each half `pi.len()` wide).
pub(crate) fn joint_features(first: &[f32], second: &[f32], pi: &[usize]) -> Vec<f32> {
    let dim = pi.len();
    assert_eq!(
        (first.len(), second.len()),
        (2 * dim, 2 * dim),
        "item vectors of two halves of the permutation's width"
    );
    let mut x = first.to_vec();
    for half in [0, dim] {
        for (i, &from) in pi.iter().enumerate() {
            x[half + i] += second[half + from];
        }
    }
    x
}

/// π(v) for one half-width vector `v`.
pub(crate) fn permuted(v: &[f32], pi: &[usize]) -> Vec<f32> {
    pi.iter().map(|&from| v[from]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_permutation_is_fixed_and_a_permutation() {
        let pi = permutation(300);
        assert_eq!(pi, permutation(300));
        let mut sorted = pi.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..300).collect::<Vec<_>>());
        assert!(pi.iter().enumerate().filter(|&(i, &p)| i == p).count() < 10);
    }

    #[test]
    fn the_joint_input_keeps_which_attribute_goes_with_which_identity() {
        let pi = permutation(4);
        let item = |e: [f32; 4], a: usize| {
            let mut x = e.to_vec();
            x.extend((0..4).map(|i| if i % 2 == a { 1.0 } else { 0.0 }));
            x
        };
        let (plank, wood) = ([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]);
        let swapped_attributes = (
            joint_features(&item(plank, 1), &item(wood, 0), &pi),
            joint_features(&item(plank, 0), &item(wood, 1), &pi),
        );
        assert_ne!(swapped_attributes.0, swapped_attributes.1);
        // π acts on each half alone.
        let x = joint_features(&item(plank, 1), &item(wood, 0), &pi);
        let mut expected = item(plank, 1);
        for (i, v) in permuted(&item(wood, 0)[..4], &pi).into_iter().enumerate() {
            expected[i] += v;
        }
        for (i, v) in permuted(&item(wood, 0)[4..], &pi).into_iter().enumerate() {
            expected[4 + i] += v;
        }
        assert_eq!(x, expected);
    }
}
