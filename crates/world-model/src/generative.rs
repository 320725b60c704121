//! The generative world model: the discriminative model's encoder with a head that predicts
//! the distribution over next abstract states (paper §4.5 and App. "Generative and
//! Discriminative Modelling").

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt;
use std::sync::Arc;
use std::time::Instant;

use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::embedding::item_features;
use mead_abstraction::rng::component_rng;
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Identity, IdentityEmbedder, Item, Outcome, SuccessModel,
    TransitionStats,
};
use rand_chacha::rand_core::Rng as _;

use crate::attention::burn_adam;
use crate::dataset::BatchSampler;
use crate::dense::{Dense, dot};
use crate::init::init_seeds;
use crate::net::host;
use crate::{
    AttentionConfig, AttentionModel, Describer, FitReport, IdentityEmbeddingKind, Vocabulary,
    WorldModelError,
};

mod data;
mod net;

use data::{NextStateSet, target_slots};
use net::{Batch, GenerativeNet, GenerativeWeights, index_tensor};

/// The generative world model Pr(X′ | X, b): per item of X, a categorical over its next
/// attribute or its disappearance, so that a predicted X′ can be any state reachable by
/// changing any of the items, not only Δ(X, b).
///
/// It shares the discriminative [`AttentionModel`]'s encoder and hyper-parameters
/// ([`AttentionConfig`]): the same MLP, the same attention of the behaviour's query over the
/// items; only the head differs (see the `generative::net` module: per slot, a linear map of the
/// item's encoding, the attention context, and on the slot b addresses, the context and the
/// change's encoding). It is fitted by cross-entropy against the empirical distribution of
/// each slot's next class over the next states recorded with
/// [`TransitionStats::record_next`], in the exact pair-table form, on burn's autodiff.
///
/// As a [`SuccessModel`], f(X, b) is the probability that b's item takes its new attribute
/// (both items for a two-item behaviour), so MCTS explores on it unchanged, and its
/// [`outcomes`](SuccessModel::outcomes) are the modal next state X′ = argmax Pr(X′ | X, b)
/// with its probability, which is how the paper plans with a generative model (Dijkstra on
/// −log Pr(X′ | X, b)).
///
/// The fit follows Algorithm 1's schedule (fresh weights, at least `min_steps`, until the
/// running accuracy reaches `target_accuracy` or `max_steps`) with the attention model's
/// accuracy, (f > 0.5) == (ρ > 0.5) on the batch, so the two stop on the same question; it
/// has no local-minimum resets. Identities are embedded with frozen text only.
pub struct GenerativeModel {
    config: AttentionConfig,
    embedder: Arc<dyn IdentityEmbedder>,
    vocabulary: Vocabulary,
    device: Device,
    net: GenerativeNet,
    init_seed: u64,
    /// The host copy of the weights and the rows met so far.
    tables: Tables,
    describer: Option<Describer>,
}

/// What one vocabulary row contributes, computed on the host from the weights.
#[derive(Clone, Debug)]
struct RowCode {
    key: Vec<f32>,
    /// The query, scaled by 1/√d_k.
    query: Vec<f32>,
    /// item(h): C logits.
    item: Vec<f32>,
    /// change(h): C logits, when the row is a change's target.
    change: Vec<f32>,
    /// W_c·v: its share of context(c).
    context: Vec<f32>,
    /// W_t·v: its share of target(c).
    target: Vec<f32>,
}

/// The host tables: weights, and every attribute's row of each identity met (with the
/// identity's vector, so new weights rebuild the rows without embedding again).
struct Tables {
    weights: GenerativeWeights,
    num_attributes: usize,
    index: HashMap<Identity, usize>,
    identities: Vec<(Identity, Vec<f32>)>,
    rows: Vec<RowCode>,
}

impl Tables {
    fn new(weights: GenerativeWeights, num_attributes: usize) -> Self {
        Self {
            weights,
            num_attributes,
            index: HashMap::new(),
            identities: Vec::new(),
            rows: Vec::new(),
        }
    }

    /// The code of `item` whose identity's vector is `vector`.
    fn code(&self, vector: &[f32], attribute: Attribute) -> RowCode {
        let w = &self.weights;
        let x = item_features(vector, attribute, self.num_attributes);
        let h = w.enc2.forward(&w.enc1.forward(&x, true), false);
        let v = w.value.forward(&h, false);
        let scale = 1.0 / (w.key.d_out as f32).sqrt();
        RowCode {
            key: w.key.forward(&h, false),
            query: w
                .query
                .forward(&h, false)
                .iter()
                .map(|q| q * scale)
                .collect(),
            item: w.item.forward(&h, false),
            change: w.change.forward(&h, false),
            context: times(&v, &w.context),
            target: times(&v, &w.target),
        }
    }

    fn insert(&mut self, identity: Identity, vector: Vec<f32>) {
        if self.index.contains_key(&identity) {
            return;
        }
        self.index.insert(identity, self.rows.len());
        for a in 0..self.num_attributes {
            let code = self.code(&vector, Attribute(a as u8));
            self.rows.push(code);
        }
        self.identities.push((identity, vector));
    }

    fn get(&self, item: Item) -> Option<&RowCode> {
        let base = *self.index.get(&item.identity)?;
        self.rows.get(base + usize::from(item.attribute.0))
    }
}

/// x·W without the bias.
fn times(x: &[f32], layer: &Dense) -> Vec<f32> {
    let mut y = vec![0.0f64; layer.d_out];
    for (k, &a) in x.iter().enumerate() {
        let w = &layer.weight[k * layer.d_out..(k + 1) * layer.d_out];
        for (yj, &wj) in y.iter_mut().zip(w) {
            *yj += f64::from(a) * f64::from(wj);
        }
    }
    y.into_iter().map(|v| v as f32).collect()
}

/// The per-slot prediction of one (X, b).
struct SlotLogits {
    /// `[slot][class]` logits.
    logits: Vec<Vec<f32>>,
    /// The slots b addresses.
    targets: [Option<usize>; 2],
}

impl GenerativeModel {
    /// An untrained model over `num_attributes` attributes whose identity embeddings come from
    /// `embedder` (its dimension must be `config.identity_dim`; the embedding frozen text).
    pub fn new(
        config: AttentionConfig,
        num_attributes: usize,
        embedder: Arc<dyn IdentityEmbedder>,
    ) -> Result<Self, WorldModelError> {
        AttentionModel::check_parts(&config, num_attributes, &*embedder)?;
        if config.identity_embedding != IdentityEmbeddingKind::FrozenText {
            return Err(WorldModelError::GenerativeEmbedding);
        }
        if config.pair_query != crate::PairQuery::Sum {
            return Err(WorldModelError::GenerativePairQuery);
        }
        let vocabulary = Vocabulary::new(
            num_attributes,
            config.identity_dim,
            config.identity_embedding,
        );
        let device = config.backend.device().autodiff();
        let weights = Self::fresh_weights(&config, num_attributes, 0);
        let net = GenerativeNet::from_weights(&weights, &device);
        Ok(Self {
            tables: Tables::new(weights, num_attributes),
            config,
            embedder,
            vocabulary,
            device,
            net,
            init_seed: 0,
            describer: None,
        })
    }

    fn fresh_weights(
        config: &AttentionConfig,
        num_attributes: usize,
        seed: u64,
    ) -> GenerativeWeights {
        GenerativeWeights::init(
            config.d_in(),
            config.d_hidden,
            config.d_k,
            num_attributes + 1,
            seed,
        )
    }

    /// The hyper-parameters (the encoder's and the fit's, shared with the attention model).
    pub fn config(&self) -> &AttentionConfig {
        &self.config
    }

    /// The (identity, attribute) rows met by the fits so far.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocabulary
    }

    /// The number of trainable scalars.
    pub fn num_params(&self) -> usize {
        self.tables.weights.num_params()
    }

    /// The weight-init seed of the current weights.
    pub fn init_seed(&self) -> u64 {
        self.init_seed
    }

    /// Sets the description function for identities met without a [`prepare`](Self::prepare).
    pub fn set_describer(&mut self, describer: Describer) {
        self.describer = Some(describer);
    }

    /// Fresh weights from `init_seed`.
    pub fn reset(&mut self, init_seed: u64) {
        let weights = self.reset_net(init_seed);
        self.rebuild_tables(weights);
    }

    /// Fresh network weights from `init_seed`, the host tables left as they are; returns the
    /// weights.
    fn reset_net(&mut self, init_seed: u64) -> GenerativeWeights {
        let weights =
            Self::fresh_weights(&self.config, self.vocabulary.num_attributes(), init_seed);
        self.net = GenerativeNet::from_weights(&weights, &self.device);
        self.init_seed = init_seed;
        weights
    }

    /// Makes the host tables hold every identity of `state` (its text from `describe`).
    pub fn prepare(&mut self, state: &AbstractState, describe: &dyn Fn(Identity) -> String) {
        for item in state.items() {
            if !self.tables.index.contains_key(&item.identity) {
                let vector = self.embedder.embed(&describe(item.identity));
                self.tables.insert(item.identity, vector);
            }
        }
    }

    /// Fits the model to the next states in `stats` (the transitions recorded with
    /// [`TransitionStats::record_next`]): fresh weights from `seed`'s first weight-init seed,
    /// then Adam on the mean per-slot cross-entropy over batches of up to `max_batch` pairs,
    /// for at least `min_steps` and until the running accuracy reaches `target_accuracy`, at
    /// most `max_steps`.
    pub fn fit(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        seed: u64,
    ) -> Result<FitReport, WorldModelError> {
        let start = Instant::now();
        if stats.is_empty() {
            return Err(WorldModelError::NoData);
        }
        self.vocabulary
            .insert_stats(stats, describe, &*self.embedder)?;
        let data = NextStateSet::from_stats(stats, &self.vocabulary, self.config.rho_epsilon);
        if data.len() == 0 {
            return Err(WorldModelError::NoNextStates);
        }
        // The host tables follow the trained weights at the end.
        self.reset_net(init_seeds(seed).next_u64());
        let inputs = self.vocab_inputs();
        let config = self.config.clone();
        let mut optimizer = burn_adam(&config);
        let mut sampler = BatchSampler::new(
            data.len(),
            config.max_batch,
            component_rng(seed, "world-model/generative-batches"),
        );
        // Every batch is the whole set when it fits in one: built once.
        let whole = (data.len() <= config.max_batch).then(|| {
            let all: Vec<u32> = (0..data.len() as u32).collect();
            self.batch(&data, &all)
        });
        let (mut steps, mut accuracy) = (0usize, None::<f64>);
        let mut loss;
        let s = config.accuracy_smoothing;
        let converged = loop {
            let indices = sampler.next_batch().to_vec();
            let (batch, distribution) = match &whole {
                Some(b) => b.clone(),
                None => self.batch(&data, &indices),
            };
            let (batch_loss, logits) = self.net.loss(inputs.clone(), &batch, distribution);
            loss = f64::from(host(batch_loss.clone())[0]);
            let grads = GradientsParams::from_grads(batch_loss.backward(), &self.net);
            self.net = optimizer.step(config.learning_rate, self.net.clone(), grads);
            steps += 1;
            let right = batch_accuracy(&host(logits), &data, &indices);
            let a = accuracy.map_or(right, |a| s * a + (1.0 - s) * right);
            accuracy = Some(a);
            if steps >= config.min_steps && a >= config.target_accuracy {
                break true;
            }
            if steps >= config.max_steps {
                break false;
            }
        };
        let weights = self.net.weights();
        self.rebuild_tables(weights);
        Ok(FitReport {
            steps,
            resets: 0,
            accuracy: accuracy.unwrap_or(0.0),
            loss,
            converged,
            pairs: data.len(),
            vocabulary: self.vocabulary.len(),
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Per slot of `state`, the probabilities of its next class: `Attribute(a)` for
    /// `a < num_attributes`, then gone. `None` when b's items are not in `state`.
    pub fn next_distribution(
        &self,
        state: &AbstractState,
        behaviour: &Behaviour,
    ) -> Option<Vec<Vec<f64>>> {
        let slots = self.slot_logits(&self.codes(state), state, behaviour)?;
        Some(slots.logits.iter().map(|z| softmax(z)).collect())
    }

    /// The modal next state argmax Pr(X′ | X, b) (each slot's most probable class) and its
    /// probability; `None` when b's items are not in `state`.
    pub fn predict_next(&self, state: &AbstractState, behaviour: &Behaviour) -> Option<Outcome> {
        let (classes, prob) = self.modal(&self.codes(state), state, behaviour)?;
        Some(Outcome {
            next: self.state_of(state, &classes),
            prob,
        })
    }

    /// Each slot's most probable class under `behaviour`, and the product of their
    /// probabilities; `codes` are `state`'s items' ([`codes`](Self::codes)).
    fn modal(
        &self,
        codes: &[Cow<'_, RowCode>],
        state: &AbstractState,
        behaviour: &Behaviour,
    ) -> Option<(Vec<usize>, f64)> {
        let slots = self.slot_logits(codes, state, behaviour)?;
        let mut prob = 1.0;
        let classes = slots
            .logits
            .iter()
            .map(|logits| {
                let p = softmax(logits);
                let class = argmax(&p);
                prob *= p[class];
                class
            })
            .collect();
        Some((classes, prob))
    }

    /// The state whose items are `state`'s with the attributes `classes` (gone ones left out).
    fn state_of(&self, state: &AbstractState, classes: &[usize]) -> AbstractState {
        let gone = self.vocabulary.num_attributes();
        let kept = state
            .items()
            .iter()
            .zip(classes)
            .filter(|&(_, &c)| c != gone);
        AbstractState::new(kept.map(|(item, &c)| item.with_attribute(Attribute(c as u8))))
    }

    /// The host codes of `state`'s items, in order.
    fn codes(&self, state: &AbstractState) -> Vec<Cow<'_, RowCode>> {
        state.items().iter().map(|&x| self.code(x)).collect()
    }

    /// The logits of every slot of `state` under `behaviour`; `codes` are `state`'s items'.
    fn slot_logits(
        &self,
        codes: &[Cow<'_, RowCode>],
        state: &AbstractState,
        behaviour: &Behaviour,
    ) -> Option<SlotLogits> {
        if !behaviour.applies_to(state) {
            return None;
        }
        let changes: Vec<_> = behaviour.changes().map(|c| self.code(c.target())).collect();
        let targets = target_slots(state, behaviour);
        let classes = self.vocabulary.num_attributes() + 1;
        let w = &self.tables.weights;
        // Attention of the behaviour's query (summed over its changes) over the items.
        let scores: Vec<f32> = codes
            .iter()
            .map(|k| changes.iter().map(|q| dot(&q.query, &k.key)).sum())
            .collect();
        let attention = softmax(&scores);
        let mut context: Vec<f64> = w.context.bias.iter().map(|&b| f64::from(b)).collect();
        let mut target: Vec<f64> = w.target.bias.iter().map(|&b| f64::from(b)).collect();
        for (a, code) in attention.iter().zip(codes) {
            for c in 0..classes {
                context[c] += a * f64::from(code.context[c]);
                target[c] += a * f64::from(code.target[c]);
            }
        }
        let mut logits: Vec<Vec<f32>> = codes
            .iter()
            .map(|code| {
                (0..classes)
                    .map(|c| code.item[c] + context[c] as f32)
                    .collect()
            })
            .collect();
        for (slot, change) in targets.iter().zip(&changes) {
            if let Some(slot) = *slot {
                for c in 0..classes {
                    logits[slot][c] += target[c] as f32 + change.change[c];
                }
            }
        }
        Some(SlotLogits { logits, targets })
    }

    /// The host code of `item`: from the tables, or computed now for an identity never met.
    fn code(&self, item: Item) -> Cow<'_, RowCode> {
        if let Some(code) = self.tables.get(item) {
            return Cow::Borrowed(code);
        }
        let text = match &self.describer {
            Some(describe) => describe(item.identity),
            None => format!("#{}", item.identity.0),
        };
        let vector = self.embedder.embed(&text);
        Cow::Owned(self.tables.code(&vector, item.attribute))
    }

    /// The host tables under `weights`, for every identity met so far: the fitted ones, then
    /// those only prepared, each with the vector it was met with.
    fn rebuild_tables(&mut self, weights: GenerativeWeights) {
        let old = std::mem::replace(
            &mut self.tables,
            Tables::new(weights, self.vocabulary.num_attributes()),
        );
        for (at, &identity) in self.vocabulary.identities().iter().enumerate() {
            let vector = self.vocabulary.text_vector(at).expect("frozen text");
            self.tables.insert(identity, vector.to_vec());
        }
        for (identity, vector) in old.identities {
            self.tables.insert(identity, vector);
        }
    }

    /// The `[V, d_in]` input vectors of the vocabulary rows.
    fn vocab_inputs(&self) -> Tensor<2> {
        let d_in = self.config.d_in();
        let mut x = Vec::with_capacity(self.vocabulary.len() * d_in);
        for row in 0..self.vocabulary.len() {
            let item = self.vocabulary.item(row);
            let at = self
                .vocabulary
                .identity_index(item.identity)
                .expect("a vocabulary row's identity");
            let vector = self.vocabulary.text_vector(at).expect("frozen text");
            x.extend(self.vocabulary.features(row, vector));
        }
        Tensor::from_data(
            TensorData::new(x, [self.vocabulary.len(), d_in]),
            &self.device,
        )
    }

    /// The pairs `indices` of `data` as a batch, with their target distributions.
    fn batch(&self, data: &NextStateSet, indices: &[u32]) -> (Batch, Tensor<3>) {
        let (size, slots, classes) = (indices.len(), data.slots, data.classes);
        let rows = self.vocabulary.len() as i64;
        let device = &self.device;
        let mut pair_index = Vec::with_capacity(size * slots);
        let mut second_index = Vec::with_capacity(size * slots);
        let mut second_weight = Vec::with_capacity(size);
        let mut item_index = Vec::with_capacity(size * slots);
        let mut change_index = Vec::with_capacity(size * slots);
        let mut pad = Vec::with_capacity(size * slots);
        let mut addressed = Vec::with_capacity(size * slots);
        let mut distribution = Vec::with_capacity(size * slots * classes);
        for &i in indices {
            let i = i as usize;
            let b = i64::from(data.behaviour_rows[i]);
            let second = data.second_rows[i];
            second_weight.push(if second.is_some() { 1.0f32 } else { 0.0 });
            for slot in i * slots..(i + 1) * slots {
                let item = i64::from(data.item_rows[slot]);
                pair_index.push(b * rows + item);
                second_index.push(i64::from(second.unwrap_or(0)) * rows + item);
                item_index.push(item);
                change_index.push(i64::from(data.change_rows[slot]));
                pad.push(data.pad[slot]);
                addressed.push(data.addressed[slot]);
            }
            distribution.extend_from_slice(
                &data.distribution[i * slots * classes..(i + 1) * slots * classes],
            );
        }
        let keep: Vec<f32> = pad.iter().map(|&p| if p { 0.0 } else { 1.0 }).collect();
        let second = second_weight.contains(&1.0).then(|| {
            (
                index_tensor(second_index, device),
                Tensor::from_data(TensorData::new(second_weight, [size, 1]), device),
            )
        });
        let batch = Batch {
            size,
            slots,
            pair_index: index_tensor(pair_index, device),
            second,
            item_index: index_tensor(item_index, device),
            change_index: index_tensor(change_index, device),
            pad: Tensor::from_data(TensorData::new(pad, [size, slots]), device),
            keep: Tensor::from_data(TensorData::new(keep, [size, slots]), device),
            addressed: Tensor::from_data(TensorData::new(addressed, [size, slots, 1]), device),
        };
        let distribution = Tensor::from_data(
            TensorData::new(distribution, [size, slots, classes]),
            device,
        );
        (batch, distribution)
    }
}

/// The fraction of the pairs `indices` on which the model agrees with ρ about success, from
/// the batch's `[size, slots, C]` logits: (f > 0.5) == (ρ > 0.5), f the probability that the
/// addressed items take the attributes b asks for (the attention model's accuracy).
fn batch_accuracy(logits: &[f32], data: &NextStateSet, indices: &[u32]) -> f64 {
    let (slots, classes) = (data.slots, data.classes);
    let right = indices
        .iter()
        .enumerate()
        .filter(|&(at, &i)| {
            let f: f64 = data.asked[i as usize]
                .iter()
                .map(|&(slot, class)| {
                    let from = (at * slots + slot) * classes;
                    softmax(&logits[from..from + classes])[class]
                })
                .product();
            (f > 0.5) == data.succeeded[i as usize]
        })
        .count();
    right as f64 / indices.len() as f64
}

/// softmax(z) in f64.
fn softmax(z: &[f32]) -> Vec<f64> {
    let max = z.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f64> = z.iter().map(|&v| f64::from(v - max).exp()).collect();
    let total: f64 = e.iter().sum();
    e.into_iter().map(|v| v / total).collect()
}

/// The index of the largest probability (the first on ties).
fn argmax(p: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in p.iter().enumerate() {
        if v > p[best] {
            best = i;
        }
    }
    best
}

impl SuccessModel for GenerativeModel {
    /// The probability that b's item takes its new attribute (for a two-item behaviour, the
    /// product of both items' probabilities); 0 when b's items are not in `state`.
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        let codes = self.codes(state);
        for behaviour in behaviours {
            let Some(slots) = self.slot_logits(&codes, state, behaviour) else {
                out.push(0.0);
                continue;
            };
            let mut prob = 1.0;
            for (slot, change) in slots.targets.iter().zip(behaviour.changes()) {
                if let Some(slot) = *slot {
                    prob *= softmax(&slots.logits[slot])[usize::from(change.to.0)];
                }
            }
            out.push(prob);
        }
    }

    /// The modal next state of each behaviour with Pr(X′ | X, b).
    fn outcomes(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        min_prob: f64,
        out: &mut Vec<Option<Outcome>>,
    ) {
        out.clear();
        let codes = self.codes(state);
        out.extend(behaviours.iter().map(|b| {
            let (classes, prob) = self.modal(&codes, state, b)?;
            let next = Outcome::is_edge(prob, min_prob).then(|| self.state_of(state, &classes))?;
            (&next != state).then_some(Outcome { next, prob })
        }));
    }
}

impl fmt::Debug for GenerativeModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GenerativeModel")
            .field("config", &self.config)
            .field("vocabulary_rows", &self.vocabulary.len())
            .field("init_seed", &self.init_seed)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{
        DOOR, IN_INVENTORY, IN_WORLD, KEY, NUM_ATTRIBUTES, PLAYER, USED, describe, rule,
        small_config,
    };
    use mead_abstraction::{HashedTextEmbedder, Identity, single_item_behaviours};

    fn model() -> GenerativeModel {
        let config = small_config();
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        GenerativeModel::new(config, NUM_ATTRIBUTES, embedder).unwrap()
    }

    /// The rule world's transitions with their next states: a successful behaviour gives
    /// Δ(X, b); using the door also takes the key away (a side effect Δ does not know).
    fn rule_data() -> TransitionStats {
        let mut stats = TransitionStats::new();
        for key in [IN_WORLD, IN_INVENTORY] {
            let x = AbstractState::new([
                Item::new(PLAYER, IN_WORLD),
                Item::new(KEY, key),
                Item::new(DOOR, IN_WORLD),
            ]);
            for b in single_item_behaviours(&x, NUM_ATTRIBUTES) {
                let success = rule(&x, &b);
                let mut next = if success {
                    x.apply(&b).unwrap()
                } else {
                    x.clone()
                };
                if success && b.to == USED {
                    next = AbstractState::new(
                        next.items().iter().copied().filter(|i| i.identity != KEY),
                    );
                }
                stats.record_next(&x, &b, &next, success);
            }
        }
        stats
    }

    #[test]
    fn each_items_next_class_probabilities_sum_to_one() {
        let mut m = model();
        let stats = rule_data();
        for fitted in [false, true] {
            if fitted {
                m.fit(&stats, &describe, 3).unwrap();
            }
            for e in stats.entries() {
                let dist = m.next_distribution(&e.state, &e.behaviour).unwrap();
                assert_eq!(dist.len(), e.state.len());
                for p in dist {
                    assert_eq!(p.len(), NUM_ATTRIBUTES + 1);
                    let total: f64 = p.iter().sum();
                    assert!((total - 1.0).abs() < 1e-9, "{total}");
                    assert!(p.iter().all(|&q| (0.0..=1.0).contains(&q)));
                }
            }
        }
    }

    #[test]
    fn a_fit_predicts_the_modal_next_state_side_effects_included() {
        let mut m = model();
        let stats = rule_data();
        let report = m.fit(&stats, &describe, 1).unwrap();
        assert!(report.converged, "{report:?}");
        for e in stats.entries() {
            let (observed, _) = &e.outcomes[0];
            let predicted = m.predict_next(&e.state, &e.behaviour).unwrap();
            assert_eq!(
                &predicted.next, observed,
                "{} under {}",
                e.state, e.behaviour
            );
            assert!(predicted.prob > 0.5);
            let f = m.success_prob(&e.state, &e.behaviour);
            assert_eq!(f > 0.5, e.counts.successes > 0, "{}", e.behaviour);
        }
        // The door's use: the key is gone from the modal state, which Δ(X, b) keeps.
        let x = AbstractState::new([
            Item::new(PLAYER, IN_WORLD),
            Item::new(KEY, IN_INVENTORY),
            Item::new(DOOR, IN_WORLD),
        ]);
        let open = Behaviour::new(Item::new(DOOR, IN_WORLD), USED);
        let mut out = Vec::new();
        m.outcomes(&x, &[open], 0.1, &mut out);
        let outcome = out[0].as_ref().expect("an edge");
        assert!(!outcome.next.items().iter().any(|i| i.identity == KEY));
        assert_ne!(Some(&outcome.next), x.apply(&open).as_ref());
    }

    #[test]
    fn the_burn_pair_table_logits_equal_the_host_forward() {
        let mut m = model();
        let stats = rule_data();
        m.fit(&stats, &describe, 2).unwrap();
        let data = NextStateSet::from_stats(&stats, &m.vocabulary, 1e-3);
        let indices: Vec<u32> = (0..data.len() as u32).collect();
        let (batch, _) = m.batch(&data, &indices);
        let burn = host(m.net.logits(m.vocab_inputs(), &batch));
        let classes = data.classes;
        let mut worst = 0.0f32;
        for (at, e) in stats.entries().iter().enumerate() {
            let slots = m
                .slot_logits(&m.codes(&e.state), &e.state, &e.behaviour)
                .unwrap();
            for (slot, z) in slots.logits.iter().enumerate() {
                let from = (at * data.slots + slot) * classes;
                for (a, b) in z.iter().zip(&burn[from..from + classes]) {
                    worst = worst.max((a - b).abs());
                }
            }
        }
        assert!(worst < 1e-4, "max |Δlogit| = {worst}");
    }

    #[test]
    fn an_identity_met_only_in_planning_keeps_its_description_after_a_refit() {
        let mut m = model();
        let stats = rule_data();
        m.fit(&stats, &describe, 1).unwrap();
        let boots = Item::new(Identity(6), IN_WORLD);
        m.prepare(&AbstractState::new([boots]), &describe);
        m.fit(&stats, &describe, 2).unwrap();
        let vector = m.embedder.embed(&describe(boots.identity));
        let expected = m.tables.code(&vector, IN_WORLD);
        let kept = m
            .tables
            .get(boots)
            .expect("a prepared identity keeps its rows");
        assert_eq!(kept.key, expected.key);
        assert_eq!(kept.item, expected.item);
    }

    #[test]
    fn fits_without_next_states_or_with_trainable_embeddings_are_refused() {
        let mut m = model();
        let mut stats = TransitionStats::new();
        let x = AbstractState::new([Item::new(KEY, IN_WORLD)]);
        stats.record(
            &x,
            &Behaviour::new(Item::new(KEY, IN_WORLD), IN_INVENTORY),
            true,
        );
        assert!(matches!(
            m.fit(&stats, &describe, 0),
            Err(WorldModelError::NoNextStates)
        ));
        let config = AttentionConfig {
            identity_embedding: IdentityEmbeddingKind::TrainableRandom,
            ..small_config()
        };
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        assert!(matches!(
            GenerativeModel::new(config, NUM_ATTRIBUTES, embedder.clone()),
            Err(WorldModelError::GenerativeEmbedding)
        ));
        let joint = AttentionConfig {
            pair_query: crate::PairQuery::Joint,
            ..small_config()
        };
        assert!(matches!(
            GenerativeModel::new(joint, NUM_ATTRIBUTES, embedder),
            Err(WorldModelError::GenerativePairQuery)
        ));
    }
}
