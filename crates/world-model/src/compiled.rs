//! The fitted attention model compiled to plain Rust tables, for planners.

use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use mead_abstraction::embedding::item_features;
use mead_abstraction::{AbstractState, Behaviour, Identity, IdentityEmbedder, Item, SuccessModel};

use crate::attention::sigmoid;
use crate::dense::{RowTables, Weights, dot};
use crate::joint::{joint_features, permutation};
use crate::vocab::fresh_identity_vector;
use crate::{IdentityEmbeddingKind, PairQuery, Vocabulary};

/// A shared description function (the object map's `describe`), for identities a
/// [`CompiledModel`] meets without an [`extend`](CompiledModel::extend).
pub type Describer = Arc<dyn Fn(Identity) -> String + Send + Sync>;

/// The scores of joint pairs against every row, by the pair's two rows.
type JointScores = HashMap<(usize, usize), Arc<Vec<f32>>>;

/// Below this, the exp-table's denominator has underflowed and the scores are redone exactly.
const TINY: f32 = 1e-30;

/// A fitted [`AttentionModel`](crate::AttentionModel) as plain Rust: no burn type inside, and
/// f(X, b) in microseconds.
///
/// Everything after the shared MLP is bilinear in (Q, K) and linear in V, so for vocabulary
/// rows the model is two tables: the V × V scores `S[b, j] = q_b·k_j/√d_k` and the V values
/// `vs[j] = out(v_j)`. Then
/// `logit(X, b) = Σ_j softmax_j(S[b, item_j]) · vs[item_j] + bias` over the items of X
/// (duplicates count), and the softmax is read from a precomputed E = exp(S − row max), so a
/// call is lookups and multiply-adds. A two-item behaviour b = {c₁, c₂} queries with
/// q(c₁) + q(c₂) (paper App. "Multi-Item Behaviours"; Q is linear), so its scores are
/// S[c₁, j] + S[c₂, j], attended with one exact softmax; with
/// [`PairQuery::Joint`](crate::PairQuery::Joint) its query is that of the joint input
/// x(c₁) + π(x(c₂)), its scores against every row computed on first use and kept. The raw weights are kept too: [`extend`](Self::extend)
/// adds the rows and columns of a new identity (all its attributes) by running the MLP and
/// projections in plain Rust, and an identity that was never added is embedded on the fly
/// for each call (correct, just slower). Its description comes from the
/// [`Describer`](Self::with_describer) if one is set; without one it falls back to the
/// identity's number ("#42"), with a warning, which is only right for the trainable-random
/// embedding (whose unseen identities need no description). An attribute outside the
/// vocabulary panics, as it does in
/// [`attribute_one_hot`](mead_abstraction::embedding::attribute_one_hot): it is a programmer
/// error, not a data error.
pub struct CompiledModel {
    weights: Weights,
    kind: IdentityEmbeddingKind,
    num_attributes: usize,
    identity_dim: usize,
    init_seed: u64,
    embedder: Arc<dyn IdentityEmbedder>,
    describer: Option<Describer>,
    warned: AtomicBool,
    identities: Vec<Identity>,
    /// Each identity's vector, in row order (for joint pair inputs).
    vectors: Vec<Vec<f32>>,
    index: HashMap<Identity, u32, BuildHasherDefault<IdentityHasher>>,
    /// How two-item behaviours query, and π of the joint input (empty for the sum).
    pair_query: PairQuery,
    pi: Vec<usize>,
    /// The score rows (against all V rows) of the joint pairs met so far, by their two rows;
    /// emptied when rows are added.
    joint_scores: Mutex<JointScores>,
    /// V rows of keys and queries.
    rows: Vec<RowTables>,
    /// vs: the V values through the output layer (bias left out).
    values: Vec<f32>,
    /// S, behaviour-major: `scores[b * V + j]`.
    scores: Vec<f32>,
    /// exp(S[b, j] − max_j S[b, j]).
    exp_scores: Vec<f32>,
    out_bias: f32,
}

impl CompiledModel {
    /// The tables of `vocabulary` under `weights`.
    pub(crate) fn new(
        weights: Weights,
        vocabulary: &Vocabulary,
        embedder: Arc<dyn IdentityEmbedder>,
        init_seed: u64,
        pair_query: PairQuery,
    ) -> Self {
        let dim = vocabulary.identity_dim();
        let mut model = Self {
            out_bias: weights.out_bias(),
            kind: vocabulary.kind(),
            num_attributes: vocabulary.num_attributes(),
            identity_dim: dim,
            init_seed,
            embedder,
            describer: None,
            warned: AtomicBool::new(false),
            identities: Vec::new(),
            vectors: Vec::new(),
            index: HashMap::default(),
            pair_query,
            pi: match pair_query {
                PairQuery::Sum => Vec::new(),
                PairQuery::Joint => permutation(dim),
            },
            joint_scores: Mutex::default(),
            rows: Vec::new(),
            values: Vec::new(),
            scores: Vec::new(),
            exp_scores: Vec::new(),
            weights,
        };
        for (at, &identity) in vocabulary.identities().iter().enumerate() {
            let vector = match model.kind {
                IdentityEmbeddingKind::FrozenText => vocabulary.text_vector(at),
                IdentityEmbeddingKind::TrainableRandom => model.weights.table_row(at, dim),
            }
            .expect("every vocabulary identity has a vector")
            .to_vec();
            model.push_identity(identity, &vector);
        }
        model.rebuild_scores(0);
        model
    }

    /// Sets the description function for identities met without an [`extend`](Self::extend).
    pub fn with_describer(mut self, describer: Describer) -> Self {
        self.describer = Some(describer);
        self
    }

    /// As [`with_describer`](Self::with_describer), in place.
    pub fn set_describer(&mut self, describer: Describer) {
        self.describer = Some(describer);
    }

    /// Adds `identity` with every attribute as new rows and columns of the tables (its text
    /// from `describe`, or its initial random vector for the trainable-random embedding).
    /// Returns false, changing nothing, if it is already known.
    pub fn extend(&mut self, identity: Identity, describe: &dyn Fn(Identity) -> String) -> bool {
        if self.index.contains_key(&identity) {
            return false;
        }
        let before = self.rows.len();
        let vector = self.fresh_vector(identity, describe);
        self.push_identity(identity, &vector);
        self.rebuild_scores(before);
        true
    }

    /// Whether `identity` has rows in the tables.
    pub fn contains(&self, identity: Identity) -> bool {
        self.index.contains_key(&identity)
    }

    /// The identities with rows, in row order.
    pub fn identities(&self) -> &[Identity] {
        &self.identities
    }

    /// The number of table rows V (identities × attributes).
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    /// The size of the attribute vocabulary.
    pub fn num_attributes(&self) -> usize {
        self.num_attributes
    }

    /// The logits of f(state, b) for each behaviour, into `out` (cleared first).
    ///
    /// # Panics
    ///
    /// If an attribute is outside the vocabulary (a programmer error).
    pub fn logits_into(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f32>) {
        out.clear();
        self.for_each_logit(state, behaviours, |z| out.push(z));
    }

    /// Calls `emit` with each behaviour's logit, in order.
    fn for_each_logit(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        mut emit: impl FnMut(f32),
    ) {
        let v = self.rows.len();
        let mut item_rows = Vec::with_capacity(state.len());
        for &item in state.items() {
            match self.row(item) {
                Some(row) => item_rows.push(row),
                None => {
                    // Some item is unknown: compute this state the slow way.
                    self.slow_logits(state, behaviours, &mut emit);
                    return;
                }
            }
        }
        for behaviour in behaviours {
            let Some(b) = self.row(behaviour.target()) else {
                self.slow_logits(state, std::slice::from_ref(behaviour), &mut emit);
                continue;
            };
            if item_rows.is_empty() {
                emit(self.out_bias);
                continue;
            }
            if let Some(second) = behaviour.second_target() {
                let Some(c) = self.row(second) else {
                    self.slow_logits(state, std::slice::from_ref(behaviour), &mut emit);
                    continue;
                };
                if self.pair_query == PairQuery::Joint {
                    let scores = self.joint_scores(b, c);
                    let pairs = item_rows.iter().map(|&j| (scores[j], self.values[j]));
                    emit(attend(pairs) + self.out_bias);
                    continue;
                }
                // A two-item query q(c₁) + q(c₂) scores S[c₁, j] + S[c₂, j].
                let (first, second) = (&self.scores[b * v..], &self.scores[c * v..]);
                let pairs = item_rows
                    .iter()
                    .map(|&j| (first[j] + second[j], self.values[j]));
                emit(attend(pairs) + self.out_bias);
                continue;
            }
            let exps = &self.exp_scores[b * v..(b + 1) * v];
            let (mut num, mut den) = (0.0f32, 0.0f32);
            for &j in &item_rows {
                let e = exps[j];
                num += e * self.values[j];
                den += e;
            }
            if den > TINY {
                emit(num / den + self.out_bias);
            } else {
                let scores = &self.scores[b * v..(b + 1) * v];
                let pairs = item_rows.iter().map(|&j| (scores[j], self.values[j]));
                emit(attend(pairs) + self.out_bias);
            }
        }
    }

    /// The logits of f(state, b) for each behaviour.
    pub fn logits(&self, state: &AbstractState, behaviours: &[Behaviour]) -> Vec<f32> {
        let mut out = Vec::with_capacity(behaviours.len());
        self.logits_into(state, behaviours, &mut out);
        out
    }

    /// The row of a known item.
    fn row(&self, item: Item) -> Option<usize> {
        let attribute = usize::from(item.attribute.0);
        if attribute >= self.num_attributes {
            return None;
        }
        self.index
            .get(&item.identity)
            .map(|&at| at as usize * self.num_attributes + attribute)
    }

    /// The scores against every row of the joint pair of known rows `b` and `c` (its scaled
    /// query · each row's key), computed once.
    fn joint_scores(&self, b: usize, c: usize) -> Arc<Vec<f32>> {
        let mut cache = self
            .joint_scores
            .lock()
            .expect("the joint-score cache is never poisoned");
        let attrs = self.num_attributes;
        let features = |row: usize| {
            let attribute = mead_abstraction::Attribute((row % attrs) as u8);
            item_features(&self.vectors[row / attrs], attribute, attrs)
        };
        Arc::clone(cache.entry((b, c)).or_insert_with(|| {
            let x = joint_features(&features(b), &features(c), &self.pi);
            let query = self.weights.row_tables(&x).0.query;
            Arc::new(self.rows.iter().map(|row| dot(&query, &row.key)).collect())
        }))
    }

    /// Appends an identity's rows (without touching the score tables).
    fn push_identity(&mut self, identity: Identity, vector: &[f32]) {
        let at = u32::try_from(self.identities.len()).expect("fewer than 2³² identities");
        self.identities.push(identity);
        self.vectors.push(vector.to_vec());
        self.index.insert(identity, at);
        for attribute in 0..self.num_attributes {
            let attribute = mead_abstraction::Attribute(attribute as u8);
            let x = item_features(vector, attribute, self.num_attributes);
            let (tables, value) = self.weights.row_tables(&x);
            self.rows.push(tables);
            self.values.push(value);
        }
    }

    /// Recomputes S and E after rows `known..` were added (the old block of S is kept).
    fn rebuild_scores(&mut self, known: usize) {
        // The joint pairs' score rows lack the new rows' columns.
        self.joint_scores
            .get_mut()
            .expect("the joint-score cache is never poisoned")
            .clear();
        let v = self.rows.len();
        let mut scores = vec![0.0; v * v];
        for b in 0..v {
            for j in 0..v {
                scores[b * v + j] = if b < known && j < known {
                    self.scores[b * known + j]
                } else {
                    dot(&self.rows[b].query, &self.rows[j].key)
                };
            }
        }
        let mut exp_scores = vec![0.0; v * v];
        for b in 0..v {
            let row = &scores[b * v..(b + 1) * v];
            let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            for (e, &s) in exp_scores[b * v..(b + 1) * v].iter_mut().zip(row) {
                *e = (s - max).exp();
            }
        }
        self.scores = scores;
        self.exp_scores = exp_scores;
    }

    /// The identity vector of an identity without rows.
    fn fresh_vector(&self, identity: Identity, describe: &dyn Fn(Identity) -> String) -> Vec<f32> {
        fresh_identity_vector(
            self.kind,
            identity,
            describe,
            &*self.embedder,
            self.init_seed,
            self.identity_dim,
        )
    }

    /// The description of an identity without rows.
    fn describe(&self, identity: Identity) -> String {
        match &self.describer {
            Some(describe) => describe(identity),
            None => {
                if !self.warned.swap(true, Ordering::Relaxed) {
                    tracing::warn!(
                        %identity,
                        "compiled world model met an identity it was not extended with and has no describer: \
                         describing it by its number"
                    );
                }
                identity.to_string()
            }
        }
    }

    /// The logits computed from per-item tables, for states or behaviours with unknown rows.
    /// Rows the tables lack are computed once per call and forgotten afterwards.
    fn slow_logits(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        emit: &mut impl FnMut(f32),
    ) {
        let mut fresh = FreshRows::default();
        let items: Vec<RowRef> = state.items().iter().map(|&x| fresh.find(self, x)).collect();
        for behaviour in behaviours {
            if let (PairQuery::Joint, Some(second)) = (self.pair_query, behaviour.second_target()) {
                let x = joint_features(
                    &fresh.features(self, behaviour.target()),
                    &fresh.features(self, second),
                    &self.pi,
                );
                let query = self.weights.row_tables(&x).0.query;
                let pairs: Vec<(f32, f32)> = items
                    .iter()
                    .map(|&item| {
                        let key = &fresh.tables(self, item).key;
                        (dot(&query, key), fresh.value(self, item))
                    })
                    .collect();
                emit(attend(pairs.iter().copied()) + self.out_bias);
                continue;
            }
            let queries: Vec<RowRef> = behaviour
                .changes()
                .map(|c| fresh.find(self, c.target()))
                .collect();
            let pairs: Vec<(f32, f32)> = items
                .iter()
                .map(|&item| {
                    let (tables, value) = (fresh.tables(self, item), fresh.value(self, item));
                    let score = queries
                        .iter()
                        .map(|&q| dot(&fresh.tables(self, q).query, &tables.key))
                        .sum();
                    (score, value)
                })
                .collect();
            emit(attend(pairs.iter().copied()) + self.out_bias);
        }
    }
}

/// Where a row's tables are: in the compiled tables, or computed for this call.
#[derive(Clone, Copy, Debug)]
enum RowRef {
    Known(usize),
    Fresh(usize),
}

/// Rows computed on the fly during one call, with the identity vectors they came from.
#[derive(Default)]
struct FreshRows {
    vectors: Vec<(Identity, Vec<f32>)>,
    rows: Vec<(Item, RowTables, f32)>,
}

impl FreshRows {
    /// The row of `item`, computing it if the model lacks it.
    fn find(&mut self, model: &CompiledModel, item: Item) -> RowRef {
        if let Some(row) = model.row(item) {
            return RowRef::Known(row);
        }
        if let Some(at) = self.rows.iter().position(|(x, _, _)| *x == item) {
            return RowRef::Fresh(at);
        }
        let x = self.features(model, item);
        let (tables, value) = model.weights.row_tables(&x);
        self.rows.push((item, tables, value));
        RowRef::Fresh(self.rows.len() - 1)
    }

    /// The input vector of `item`: its identity's vector (the model's, or computed for this
    /// call) and its attribute block.
    fn features(&mut self, model: &CompiledModel, item: Item) -> Vec<f32> {
        let known = model
            .index
            .get(&item.identity)
            .map(|&at| &model.vectors[at as usize]);
        let vector = match known {
            Some(vector) => vector,
            None => match self.vectors.iter().position(|(id, _)| *id == item.identity) {
                Some(at) => &self.vectors[at].1,
                None => {
                    let vector = model.fresh_vector(item.identity, &|id| model.describe(id));
                    self.vectors.push((item.identity, vector));
                    &self.vectors[self.vectors.len() - 1].1
                }
            },
        };
        item_features(vector, item.attribute, model.num_attributes)
    }

    fn tables<'a>(&'a self, model: &'a CompiledModel, row: RowRef) -> &'a RowTables {
        match row {
            RowRef::Known(at) => &model.rows[at],
            RowRef::Fresh(at) => &self.rows[at].1,
        }
    }

    fn value(&self, model: &CompiledModel, row: RowRef) -> f32 {
        match row {
            RowRef::Known(at) => model.values[at],
            RowRef::Fresh(at) => self.rows[at].2,
        }
    }
}

/// Σ_j softmax_j(s_j) · v_j over (score, value) pairs; 0 for none.
fn attend(pairs: impl Iterator<Item = (f32, f32)> + Clone) -> f32 {
    let max = pairs
        .clone()
        .map(|(s, _)| s)
        .fold(f32::NEG_INFINITY, f32::max);
    if max == f32::NEG_INFINITY {
        return 0.0;
    }
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (s, value) in pairs {
        let e = f64::from(s - max).exp();
        num += e * f64::from(value);
        den += e;
    }
    (num / den) as f32
}

impl SuccessModel for CompiledModel {
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        self.for_each_logit(state, behaviours, |z| out.push(sigmoid(f64::from(z))));
    }
}

impl Clone for CompiledModel {
    fn clone(&self) -> Self {
        Self {
            weights: self.weights.clone(),
            kind: self.kind,
            num_attributes: self.num_attributes,
            identity_dim: self.identity_dim,
            init_seed: self.init_seed,
            embedder: Arc::clone(&self.embedder),
            describer: self.describer.clone(),
            warned: AtomicBool::new(self.warned.load(Ordering::Relaxed)),
            identities: self.identities.clone(),
            vectors: self.vectors.clone(),
            index: self.index.clone(),
            pair_query: self.pair_query,
            pi: self.pi.clone(),
            joint_scores: Mutex::new(
                self.joint_scores
                    .lock()
                    .expect("the joint-score cache is never poisoned")
                    .clone(),
            ),
            rows: self.rows.clone(),
            values: self.values.clone(),
            scores: self.scores.clone(),
            exp_scores: self.exp_scores.clone(),
            out_bias: self.out_bias,
        }
    }
}

impl fmt::Debug for CompiledModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CompiledModel")
            .field("identities", &self.identities)
            .field("rows", &self.rows.len())
            .field("kind", &self.kind)
            .finish_non_exhaustive()
    }
}

/// A fast hasher for identities (u32 keys): one multiply, Fx style.
#[derive(Clone, Copy, Debug, Default)]
struct IdentityHasher(u64);

impl Hasher for IdentityHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.write_u64(u64::from(n));
    }

    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{NUM_ATTRIBUTES, describe, random_pairs, stats_of, with_second_changes};
    use crate::{AttentionConfig, AttentionModel};
    use mead_abstraction::{Attribute, HashedTextEmbedder};

    /// A paper-sized model with random weights whose vocabulary holds identities `ids`.
    fn model(kind: IdentityEmbeddingKind, ids: &[u32]) -> AttentionModel {
        model_of(
            AttentionConfig {
                identity_embedding: kind,
                ..AttentionConfig::default()
            },
            ids,
        )
    }

    /// A model of `config` with random weights whose vocabulary holds identities `ids`.
    fn model_of(config: AttentionConfig, ids: &[u32]) -> AttentionModel {
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        let mut m = AttentionModel::new(config, NUM_ATTRIBUTES, embedder).unwrap();
        let grow = random_pairs(9, 50, ids, 4);
        m.train_steps(&stats_of(&grow), &describe, 0, 0).unwrap();
        m.reset(17);
        m
    }

    /// Max |Δlogit| between the compiled model and the burn forward on `pairs`.
    fn max_diff(
        m: &AttentionModel,
        c: &CompiledModel,
        pairs: &[(AbstractState, Behaviour)],
    ) -> f32 {
        let refs: Vec<_> = pairs.iter().map(|(x, b)| (x, b)).collect();
        let burn = m.logits(&refs, &describe);
        pairs
            .iter()
            .zip(burn)
            .map(|((x, b), z)| (c.logits(x, std::slice::from_ref(b))[0] - z).abs())
            .fold(0.0, f32::max)
    }

    const KINDS: [IdentityEmbeddingKind; 2] = [
        IdentityEmbeddingKind::FrozenText,
        IdentityEmbeddingKind::TrainableRandom,
    ];

    #[test]
    fn the_compiled_model_agrees_with_the_burn_forward() {
        for kind in KINDS {
            let ids = [1, 2, 3, 4, 5, 6];
            let m = model(kind, &ids);
            let c = m.compile();
            assert_eq!(c.rows(), 6 * NUM_ATTRIBUTES);
            let pairs = random_pairs(2, 300, &ids, 14);
            let diff = max_diff(&m, &c, &pairs);
            assert!(diff < 1e-5, "{kind:?}: max |Δlogit| = {diff}");
        }
    }

    #[test]
    fn two_item_behaviours_agree_with_the_burn_forward() {
        for kind in KINDS {
            let ids = [1, 2, 3, 4, 5, 6];
            let m = model(kind, &ids);
            let c = m.compile().with_describer(Arc::new(describe));
            let pairs = with_second_changes(5, random_pairs(4, 300, &ids, 14), &ids);
            assert!(pairs.iter().any(|(_, b)| b.is_two_item()));
            let diff = max_diff(&m, &c, &pairs);
            assert!(diff < 1e-5, "{kind:?}: max |Δlogit| = {diff}");
            // Identities outside the tables take the slow path, with the same answer.
            let fresh = with_second_changes(6, random_pairs(7, 100, &[1, 2, 50], 6), &[3, 60]);
            let diff = max_diff(&m, &c, &fresh);
            assert!(diff < 1e-5, "{kind:?} unknown: max |Δlogit| = {diff}");
        }
    }

    #[test]
    fn joint_pairs_agree_with_the_burn_forward() {
        let joint = AttentionConfig {
            pair_query: PairQuery::Joint,
            ..AttentionConfig::default()
        };
        let ids = [1, 2, 3, 4, 5, 6];
        let m = model_of(joint, &ids);
        let c = m.compile().with_describer(Arc::new(describe));
        let pairs = with_second_changes(5, random_pairs(4, 300, &ids, 14), &ids);
        let diff = max_diff(&m, &c, &pairs);
        assert!(diff < 1e-5, "max |Δlogit| = {diff}");
        let fresh = with_second_changes(6, random_pairs(7, 100, &[1, 2, 50], 6), &[3, 60]);
        let diff = max_diff(&m, &c, &fresh);
        assert!(diff < 1e-5, "unknown: max |Δlogit| = {diff}");
        // The same weights under the sum query answer pairs otherwise, singles alike.
        let sum = CompiledModel::new(
            c.weights.clone(),
            m.vocabulary(),
            Arc::clone(m.embedder()),
            m.init_seed(),
            PairQuery::Sum,
        );
        let (mut parted, mut singles) = (0, 0);
        for (x, b) in &pairs {
            let (j, s) = (
                c.logits(x, std::slice::from_ref(b)),
                sum.logits(x, std::slice::from_ref(b)),
            );
            if b.is_two_item() {
                parted += usize::from((j[0] - s[0]).abs() > 1e-4);
            } else {
                assert_eq!(j, s);
                singles += 1;
            }
        }
        assert!(singles > 0 && parted > 0);
    }

    #[test]
    fn an_identity_added_after_compiling_agrees_with_the_burn_forward() {
        for kind in KINDS {
            let m = model(kind, &[1, 2, 3]);
            let mut c = m.compile();
            assert!(c.extend(Identity(40), &describe));
            assert!(
                !c.extend(Identity(40), &describe),
                "a second extend changes nothing"
            );
            assert!(c.contains(Identity(40)) && c.rows() == 4 * NUM_ATTRIBUTES);
            let pairs = random_pairs(3, 300, &[1, 2, 3, 40], 10);
            let diff = max_diff(&m, &c, &pairs);
            assert!(diff < 1e-5, "{kind:?}: max |Δlogit| = {diff}");
        }
    }

    #[test]
    fn an_unknown_identity_is_computed_on_the_fly() {
        for kind in KINDS {
            let m = model(kind, &[1, 2, 3]);
            let c = m.compile().with_describer(Arc::new(describe));
            let pairs = random_pairs(4, 300, &[1, 2, 3, 50, 51], 10);
            let diff = max_diff(&m, &c, &pairs);
            assert!(diff < 1e-5, "{kind:?}: max |Δlogit| = {diff}");
            assert!(
                !c.contains(Identity(50)),
                "answering does not grow the tables"
            );
        }
    }

    #[test]
    fn without_a_describer_an_unknown_identity_still_gets_an_answer() {
        let m = model(IdentityEmbeddingKind::FrozenText, &[1, 2]);
        let c = m.compile();
        let item = Item::new(Identity(77), Attribute(0));
        let x = AbstractState::new([item, Item::new(Identity(1), Attribute(1))]);
        let p = c.success_prob(&x, &Behaviour::new(item, Attribute(2)));
        assert!((0.0..=1.0).contains(&p));
        // It is described by its number.
        let by_number = |id: Identity| id.to_string();
        let refs = [(&x, &Behaviour::new(item, Attribute(2)))];
        let z = m.logits(&refs, &by_number)[0];
        assert!((c.logits(&x, &[Behaviour::new(item, Attribute(2))])[0] - z).abs() < 1e-5);
    }

    #[test]
    fn success_probabilities_are_the_sigmoid_of_the_logits_and_duplicates_count() {
        let m = model(IdentityEmbeddingKind::FrozenText, &[1, 2, 3]);
        let c = m.compile();
        let a = Item::new(Identity(1), Attribute(0));
        let b = Item::new(Identity(2), Attribute(1));
        let behaviours = [
            Behaviour::new(a, Attribute(1)),
            Behaviour::new(b, Attribute(2)),
        ];
        let once = AbstractState::new([a, b]);
        let twice = AbstractState::new([a, a, b]);
        let mut probs = Vec::new();
        c.success_probs(&once, &behaviours, &mut probs);
        let logits = c.logits(&once, &behaviours);
        for (p, z) in probs.iter().zip(&logits) {
            assert!((p - 1.0 / (1.0 + (-f64::from(*z)).exp())).abs() < 1e-12);
        }
        assert_ne!(logits, c.logits(&twice, &behaviours));
        let empty = c.logits(&AbstractState::default(), &behaviours);
        assert_eq!(
            empty,
            [c.out_bias, c.out_bias],
            "an empty state attends to nothing"
        );
    }

    #[test]
    fn attention_is_exact_when_the_exp_table_underflows() {
        // Scores 200 apart: exp(−200) underflows in f32, the softmax does not.
        let z = attend([(-1000.0f32, 1.0f32), (-1200.0, 5.0)].into_iter());
        assert!((z - 1.0).abs() < 1e-6);
        let z = attend([(0.0f32, 1.0f32), (0.0, 3.0)].into_iter());
        assert!((z - 2.0).abs() < 1e-6);
        assert_eq!(attend(std::iter::empty()), 0.0);
    }

    #[test]
    fn a_compiled_model_can_be_shared_between_threads() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<CompiledModel>();
    }
}
