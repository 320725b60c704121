//! The training set: every unique (X, b) pair of the statistics with its target ρ(X, b), in
//! vocabulary rows, and the uniform sampler of batches.

#[cfg(test)]
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::rng::{ComponentRng, below};
use mead_abstraction::{AbstractState, Behaviour, TransitionStats};

use crate::Vocabulary;
#[cfg(test)]
use crate::net::{PairBatch, SecondQuery};

/// The vocabulary rows a fit's tables hold ([`TrainingSet::compact`]): the query rows (the
/// behaviours' targets) and the key rows (the states' items), ordered query-only rows, then
/// rows that are both, then key-only rows, so that the queries and the keys are each one
/// contiguous block.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct HeldRows {
    /// The vocabulary rows, in table order.
    pub rows: Vec<u32>,
    /// The query rows are the first `queries` of `rows`.
    pub queries: usize,
    /// The key rows are the last `keys` of `rows`.
    pub keys: usize,
}

/// The unique (X, b) pairs as vocabulary rows, padded to the longest state.
#[derive(Clone, Debug)]
pub(crate) struct TrainingSet {
    /// Item slots per pair: the longest state (at least 1).
    pub slots: usize,
    /// `[pairs × slots]` item rows; padded slots hold row 0.
    pub item_rows: Vec<u32>,
    /// `[pairs × slots]`: true on padding.
    pub pad: Vec<bool>,
    /// `[pairs]` the number of items of each state: its real slots come first, then padding.
    pub lengths: Vec<u32>,
    /// `[pairs]` behaviour rows.
    pub behaviour_rows: Vec<u32>,
    /// `[pairs]` the second change's row of a two-item behaviour (with
    /// [`PairQuery::Sum`](crate::PairQuery::Sum); none after [`join_pairs`](Self::join_pairs)).
    pub second_rows: Vec<Option<u32>>,
    /// After [`join_pairs`](Self::join_pairs): the (first, second) vocabulary rows of each
    /// distinct two-item behaviour, whose row is the vocabulary's size plus its index here.
    pub joint: Vec<(u32, u32)>,
    /// `[pairs]` targets ρ(X, b).
    pub rho: Vec<f32>,
}

impl TrainingSet {
    /// Every entry of `stats` with target ρ(X, b) at smoothing `epsilon`.
    ///
    /// # Panics
    ///
    /// If an item or behaviour of `stats` has no row in `vocabulary` (grow it first).
    pub fn from_stats(stats: &TransitionStats, vocabulary: &Vocabulary, epsilon: f64) -> Self {
        let pairs = stats
            .entries()
            .iter()
            .map(|e| (&e.state, &e.behaviour, e.counts.rho(epsilon) as f32));
        Self::from_pairs(pairs, vocabulary)
    }

    /// The given pairs, each with a target.
    pub fn from_pairs<'a>(
        pairs: impl IntoIterator<Item = (&'a AbstractState, &'a Behaviour, f32)> + Clone,
        vocabulary: &Vocabulary,
    ) -> Self {
        let slots = pairs
            .clone()
            .into_iter()
            .map(|(x, _, _)| x.len())
            .max()
            .unwrap_or(0)
            .max(1);
        let mut set = Self {
            slots,
            item_rows: Vec::new(),
            pad: Vec::new(),
            lengths: Vec::new(),
            behaviour_rows: Vec::new(),
            second_rows: Vec::new(),
            joint: Vec::new(),
            rho: Vec::new(),
        };
        let row = |item| {
            vocabulary
                .row(item)
                .expect("the vocabulary covers the training set") as u32
        };
        for (state, behaviour, rho) in pairs {
            for slot in 0..slots {
                match state.items().get(slot) {
                    Some(&item) => {
                        set.item_rows.push(row(item));
                        set.pad.push(false);
                    }
                    None => {
                        set.item_rows.push(0);
                        set.pad.push(true);
                    }
                }
            }
            set.lengths
                .push(u32::try_from(state.len()).expect("fewer than 2³² items"));
            set.behaviour_rows.push(row(behaviour.target()));
            set.second_rows.push(behaviour.second_target().map(row));
            set.rho.push(rho);
        }
        set
    }

    /// The same pairs with every two-item behaviour as one row of its own
    /// ([`PairQuery::Joint`](crate::PairQuery::Joint)): the k-th distinct (first, second)
    /// rows, in the order of the data, become row `vocabulary_rows + k`.
    pub fn join_pairs(mut self, vocabulary_rows: usize) -> Self {
        let mut index: std::collections::BTreeMap<(u32, u32), u32> = Default::default();
        for (behaviour, second) in self.behaviour_rows.iter_mut().zip(&mut self.second_rows) {
            if let Some(second) = second.take() {
                let next = self.joint.len();
                let k = *index.entry((*behaviour, second)).or_insert_with(|| {
                    self.joint.push((*behaviour, second));
                    u32::try_from(next).expect("fewer than 2³² pairs")
                });
                *behaviour = u32::try_from(vocabulary_rows).expect("fewer than 2³² rows") + k;
            }
        }
        self
    }

    /// The number of pairs.
    pub fn len(&self) -> usize {
        self.rho.len()
    }

    /// The same pairs on the vocabulary rows they use, and those rows ([`HeldRows`]): the
    /// tables of a fit need only these (a row no item or behaviour of the data takes gets no
    /// score, value or gradient), and the scores only between a query row and a key row. The
    /// compact set's behaviour rows count from the first query row, its item rows from the
    /// first key row; padded slots hold key 0.
    pub fn compact(&self) -> (Self, HeldRows) {
        let mut queries: Vec<u32> = self.behaviour_rows.clone();
        queries.extend(self.second_rows.iter().flatten());
        queries.sort_unstable();
        queries.dedup();
        let mut keys = Vec::new();
        for (i, &len) in self.lengths.iter().enumerate() {
            let start = i * self.slots;
            keys.extend_from_slice(&self.item_rows[start..start + len as usize]);
        }
        keys.sort_unstable();
        keys.dedup();
        if keys.is_empty() {
            // Only empty states: one key row keeps the tables non-empty (it gets no gradient).
            keys.extend(queries.first());
        }
        let is_key = |row: &u32| keys.binary_search(row).is_ok();
        let mut rows: Vec<u32> = queries.iter().copied().filter(|r| !is_key(r)).collect();
        rows.extend(queries.iter().copied().filter(is_key));
        rows.extend(keys.iter().filter(|r| queries.binary_search(r).is_err()));
        let held = HeldRows {
            queries: queries.len(),
            keys: keys.len(),
            rows,
        };
        let mut at = vec![0u32; held.rows.iter().max().map_or(0, |&m| m as usize + 1)];
        for (i, &row) in held.rows.iter().enumerate() {
            at[row as usize] = u32::try_from(i).expect("fewer than 2³² rows");
        }
        let first_key = (held.rows.len() - held.keys) as u32;
        let query = |row: u32| at[row as usize];
        let compact = Self {
            slots: self.slots,
            item_rows: self
                .item_rows
                .iter()
                .zip(&self.pad)
                .map(|(&row, &pad)| if pad { 0 } else { at[row as usize] - first_key })
                .collect(),
            pad: self.pad.clone(),
            lengths: self.lengths.clone(),
            behaviour_rows: self.behaviour_rows.iter().map(|&r| query(r)).collect(),
            second_rows: self.second_rows.iter().map(|r| r.map(query)).collect(),
            joint: self.joint.clone(),
            rho: self.rho.clone(),
        };
        (compact, held)
    }

    /// The pairs `indices` as tensors on `device`, for a vocabulary of `rows` rows, with
    /// their targets (the plain burn form of the tests).
    #[cfg(test)]
    pub fn batch(&self, indices: &[u32], rows: usize, device: &Device) -> (PairBatch, Vec<f32>) {
        let (size, slots) = (indices.len(), self.slots);
        let mut pair_index = Vec::with_capacity(size * slots);
        let mut item_index = Vec::with_capacity(size * slots);
        let mut pad = Vec::with_capacity(size * slots);
        let mut rho = Vec::with_capacity(size);
        for &i in indices {
            let i = i as usize;
            let behaviour = i64::from(self.behaviour_rows[i]);
            for slot in i * slots..(i + 1) * slots {
                let item = i64::from(self.item_rows[slot]);
                pair_index.push(behaviour * rows as i64 + item);
                item_index.push(item);
                pad.push(self.pad[slot]);
            }
            rho.push(self.rho[i]);
        }
        let keep: Vec<f32> = pad.iter().map(|&p| if p { 0.0 } else { 1.0 }).collect();
        let second = self.second_query(indices, rows, device);
        let batch = PairBatch {
            size,
            slots,
            pair_index: Tensor::from_data(TensorData::new(pair_index, [size * slots]), device),
            item_index: Tensor::from_data(TensorData::new(item_index, [size * slots]), device),
            pad: Tensor::from_data(TensorData::new(pad, [size, slots]), device),
            keep: Tensor::from_data(TensorData::new(keep, [size, slots]), device),
            second,
        };
        (batch, rho)
    }

    /// The second changes' score indices of the pairs `indices`, when any is two-item.
    #[cfg(test)]
    fn second_query(&self, indices: &[u32], rows: usize, device: &Device) -> Option<SecondQuery> {
        if indices
            .iter()
            .all(|&i| self.second_rows[i as usize].is_none())
        {
            return None;
        }
        let (size, slots) = (indices.len(), self.slots);
        let mut pair_index = Vec::with_capacity(size * slots);
        let mut weight = Vec::with_capacity(size);
        for &i in indices {
            let i = i as usize;
            let second = self.second_rows[i];
            let behaviour = i64::from(second.unwrap_or(0));
            for slot in i * slots..(i + 1) * slots {
                pair_index.push(behaviour * rows as i64 + i64::from(self.item_rows[slot]));
            }
            weight.push(if second.is_some() { 1.0f32 } else { 0.0 });
        }
        Some(SecondQuery {
            pair_index: Tensor::from_data(TensorData::new(pair_index, [size * slots]), device),
            weight: Tensor::from_data(TensorData::new(weight, [size, 1]), device),
        })
    }
}

/// Uniform batches of unique pairs: all pairs when there are at most `max_batch`, else
/// `max_batch` drawn without replacement (a partial Fisher–Yates shuffle per step).
#[derive(Clone, Debug)]
pub(crate) struct BatchSampler {
    order: Vec<u32>,
    max_batch: usize,
    rng: ComponentRng,
}

impl BatchSampler {
    /// A sampler over `len` pairs.
    pub fn new(len: usize, max_batch: usize, rng: ComponentRng) -> Self {
        let len = u32::try_from(len).expect("fewer than 2³² training pairs");
        Self {
            order: (0..len).collect(),
            max_batch,
            rng,
        }
    }

    /// Whether every batch is the whole set.
    #[cfg(test)]
    pub fn is_full_batch(&self) -> bool {
        self.order.len() <= self.max_batch
    }

    /// The next batch's pair indices.
    pub fn next_batch(&mut self) -> &[u32] {
        let n = self.order.len();
        if n <= self.max_batch {
            return &self.order;
        }
        for i in 0..self.max_batch {
            let j = i + below(&mut self.rng, (n - i) as u32) as usize;
            self.order.swap(i, j);
        }
        &self.order[..self.max_batch]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IdentityEmbeddingKind;
    use mead_abstraction::rng::component_rng;
    use mead_abstraction::{Attribute, HashedTextEmbedder, Identity, Item};

    #[test]
    fn states_are_padded_to_the_longest_and_rows_follow_the_vocabulary() {
        let item = |id, a| Item::new(Identity(id), Attribute(a));
        let long = AbstractState::new([item(1, 0), item(2, 1), item(2, 1)]);
        let short = AbstractState::new([item(2, 0)]);
        let b = Behaviour::new(item(2, 0), Attribute(1));
        let mut stats = TransitionStats::new();
        stats.record(&long, &b, true);
        stats.record(&short, &b, false);
        let mut vocab = Vocabulary::new(2, 4, IdentityEmbeddingKind::FrozenText);
        vocab
            .insert_stats(&stats, &|_| "thing".into(), &HashedTextEmbedder::new(4))
            .unwrap();
        let set = TrainingSet::from_stats(&stats, &vocab, 1e-3);
        assert_eq!((set.len(), set.slots), (2, 3));
        assert_eq!(set.item_rows, [0, 3, 3, 2, 0, 0]);
        assert_eq!(set.pad, [false, false, false, false, true, true]);
        assert_eq!(set.lengths, [3, 1]);
        assert_eq!(set.behaviour_rows, [3, 3]);
        assert!(set.rho[0] > 0.99 && set.rho[1] < 0.01);
    }

    #[test]
    fn compacting_keeps_the_pairs_on_the_rows_they_use() {
        let item = |id, a| Item::new(Identity(id), Attribute(a));
        let mut stats = TransitionStats::new();
        let x = AbstractState::new([item(1, 2), item(3, 0)]);
        stats.record(&x, &Behaviour::new(item(3, 0), Attribute(1)), true);
        stats.record(
            &AbstractState::new([item(3, 0)]),
            &Behaviour::new(item(3, 0), Attribute(2)),
            false,
        );
        // (3, 1) is both a behaviour's target and an item.
        stats.record(
            &AbstractState::new([item(3, 1)]),
            &Behaviour::new(item(3, 1), Attribute(2)),
            true,
        );
        let mut vocab = Vocabulary::new(3, 4, IdentityEmbeddingKind::FrozenText);
        vocab
            .insert_stats(&stats, &|_| "thing".into(), &HashedTextEmbedder::new(4))
            .unwrap();
        let set = TrainingSet::from_stats(&stats, &vocab, 1e-3);
        let (compact, held) = set.compact();
        // Used: items (1, 2), (3, 0), (3, 1) and behaviour targets (3, 1), (3, 2), of 2 × 3
        // rows; (3, 1) sits between the query-only and the key-only rows.
        assert_eq!(vocab.len(), 6);
        assert_eq!((held.rows.len(), held.queries, held.keys), (4, 2, 3));
        let keys = &held.rows[held.rows.len() - held.keys..];
        let sorted = |rows: &[u32]| {
            let mut rows = rows.to_vec();
            rows.sort_unstable();
            rows.dedup();
            rows
        };
        assert_eq!(
            sorted(&held.rows[..held.queries]),
            sorted(&set.behaviour_rows)
        );
        let items: Vec<u32> = (0..set.item_rows.len())
            .filter(|&slot| !set.pad[slot])
            .map(|slot| set.item_rows[slot])
            .collect();
        assert_eq!(sorted(keys), sorted(&items));
        for (slot, (&g, &l)) in set.item_rows.iter().zip(&compact.item_rows).enumerate() {
            if !set.pad[slot] {
                assert_eq!(keys[l as usize], g);
            }
        }
        for (&g, &l) in set.behaviour_rows.iter().zip(&compact.behaviour_rows) {
            assert_eq!(held.rows[l as usize], g);
        }
        assert_eq!((compact.pad, compact.lengths), (set.pad, set.lengths));
    }

    #[test]
    fn large_sets_are_sampled_without_replacement_and_small_ones_whole() {
        let mut sampler = BatchSampler::new(10, 4, component_rng(1, "t"));
        assert!(!sampler.is_full_batch());
        let mut seen = [0; 10];
        for _ in 0..1000 {
            let mut batch = sampler.next_batch().to_vec();
            assert_eq!(batch.len(), 4);
            batch.sort_unstable();
            batch.dedup();
            assert_eq!(batch.len(), 4, "a batch repeats a pair");
            for i in batch {
                seen[i as usize] += 1;
            }
        }
        // Each pair expects 400 draws (sd ≈ 15).
        assert!(seen.iter().all(|&c| (320..480).contains(&c)), "{seen:?}");
        let mut small = BatchSampler::new(3, 4, component_rng(1, "t"));
        assert!(small.is_full_batch());
        assert_eq!(small.next_batch(), [0, 1, 2]);
    }
}
