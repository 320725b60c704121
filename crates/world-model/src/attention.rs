//! The discriminative attention model f_θ(X, b) and its fitting loop (paper §3.1, App.
//! "Model Fitting", Algorithm 1, and "Model Architecture").

use std::fmt;
use std::sync::{Arc, OnceLock};

use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::embedding::item_features;
use mead_abstraction::{
    AbstractState, Behaviour, Identity, IdentityEmbedder, Item, TransitionStats,
};

use crate::adam::Adam;
use crate::dataset::TrainingSet;
use crate::dense::Weights;
use crate::net::{AttentionNet, DirectBatch, host};
use crate::vocab::fresh_identity_vector;
use crate::{
    AttentionConfig, CompiledModel, IdentityEmbeddingKind, PairQuery, StepShape, Vocabulary,
    WorldModelError,
};

/// The paper's world model: a small key-query attention network over the item set that
/// predicts the probability that behaviour b succeeds from abstract state X.
///
/// Items and the behaviour b = (α, ξ′) are embedded as [`Vocabulary`] rows, passed through one
/// shared 2-layer ReLU MLP, then the behaviour's query attends over the items' keys and
/// values (standard softmax(QKᵀ/√d_k)·V; the paper's printed formula misplaces a parenthesis)
/// and a linear layer gives the logit. Training runs on burn's Flex CPU backend in the
/// "pair-table" form, exact and much faster than the direct form: per step the network runs on
/// the V vocabulary rows only, S = QKᵀ/√d_k is a V × V table, and each (X, b) pair gathers
/// scalars from it. The step is factored further, exactly (only the floating-point order
/// differs): the first layer runs on the distinct identities and attributes, S comes from a
/// (d_hidden + 1)² middle matrix instead of two V × d_k projections, the pairs' gathers,
/// softmax and loss run on the host in one pass with their gradient fed back into burn's
/// autodiff, and Adam runs fused on the host (burn's update, operation for operation). On a
/// machine of two or more cores a helper thread runs the products that do not wait on each
/// other, and half of Adam, beside the calling thread ([`threads`](Self::threads)).
///
/// For planning, [`compile`](Self::compile) the fitted model into a [`CompiledModel`], which
/// answers in microseconds without burn. For benchmarks, [`train_steps`](Self::train_steps)
/// runs a fixed number of optimizer steps and [`logits`](Self::logits) is the burn forward.
///
/// Initial weights are drawn on the host from ChaCha streams rather than from burn's
/// process-global backend seed, so fits on several threads stay reproducible.
pub struct AttentionModel {
    config: AttentionConfig,
    embedder: Arc<dyn IdentityEmbedder>,
    vocabulary: Vocabulary,
    /// The training device: Flex with autodiff.
    device: Device,
    net: AttentionNet,
    optimizer: Adam,
    init_seed: u64,
    /// The threads a fit computes on (two: a helper runs half the step's products).
    threads: usize,
    /// The inference copy (`valid()`, plain device), made once per change of the weights.
    inference: OnceLock<Inference>,
}

/// A plain-device copy of the network, for the burn inference paths.
struct Inference {
    net: AttentionNet,
    identity_table: Option<Vec<f32>>,
}

impl AttentionModel {
    /// An untrained model over `num_attributes` attributes whose identity embeddings come from
    /// `embedder` (frozen-text kind; its dimension must be `config.identity_dim`).
    pub fn new(
        config: AttentionConfig,
        num_attributes: usize,
        embedder: Arc<dyn IdentityEmbedder>,
    ) -> Result<Self, WorldModelError> {
        Self::check_parts(&config, num_attributes, &*embedder)?;
        let vocabulary = Vocabulary::new(
            num_attributes,
            config.identity_dim,
            config.identity_embedding,
        );
        Ok(Self::assemble(config, embedder, vocabulary, 0))
    }

    /// Checks that a config, an attribute count and an embedder can make a model.
    pub(crate) fn check_parts(
        config: &AttentionConfig,
        num_attributes: usize,
        embedder: &dyn IdentityEmbedder,
    ) -> Result<(), WorldModelError> {
        config.validate()?;
        if !(1..=256).contains(&num_attributes) {
            return Err(WorldModelError::NumAttributes(num_attributes));
        }
        if config.identity_embedding == IdentityEmbeddingKind::FrozenText
            && embedder.dim() != config.identity_dim
        {
            return Err(WorldModelError::EmbedderDimension {
                expected: config.identity_dim,
                found: embedder.dim(),
            });
        }
        Ok(())
    }

    /// A model with fresh weights at `init_seed` over an existing vocabulary.
    pub(crate) fn assemble(
        config: AttentionConfig,
        embedder: Arc<dyn IdentityEmbedder>,
        vocabulary: Vocabulary,
        init_seed: u64,
    ) -> Self {
        let device = config.backend.device().autodiff();
        let weights = Weights::init(&config, init_seed, table_identities(&vocabulary));
        let net = AttentionNet::from_weights(&weights, config.identity_dim, &device);
        let optimizer = Adam::new(&config);
        Self {
            config,
            embedder,
            vocabulary,
            device,
            net,
            optimizer,
            init_seed,
            threads: crate::fit_threads(),
            inference: OnceLock::new(),
        }
    }

    /// The threads this model's fits compute on: [`fit_threads`](crate::fit_threads) unless
    /// [`set_threads`](Self::set_threads) said otherwise.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Sets the threads of the fits (1: all on the calling thread; 2 or more: a helper thread
    /// beside it). The fitted numbers are the same either way, bit for bit.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &AttentionConfig {
        &self.config
    }

    /// The (identity, attribute) rows met so far.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocabulary
    }

    /// The identity embedder.
    pub fn embedder(&self) -> &Arc<dyn IdentityEmbedder> {
        &self.embedder
    }

    /// The weight-init seed of the current weights (the last reset).
    pub fn init_seed(&self) -> u64 {
        self.init_seed
    }

    /// The sizes of one optimizer step on `stats` (for cost accounting, see [`StepShape`]),
    /// once the model has fitted or trained on them (so that its vocabulary covers them):
    /// batches of up to `max_batch` pairs, slots for the longest state.
    pub fn step_shape(&self, stats: &TransitionStats) -> StepShape {
        let (data, held) =
            TrainingSet::from_stats(stats, &self.vocabulary, self.config.rho_epsilon).compact();
        StepShape {
            identities: self.vocabulary.num_identities(),
            attributes: self.vocabulary.num_attributes(),
            rows: held.rows.len(),
            queries: held.queries,
            keys: held.keys,
            slots: data.slots,
            identity_dim: self.config.identity_dim,
            d_hidden: self.config.d_hidden,
            d_k: self.config.d_k,
            batch: stats.len().min(self.config.max_batch),
            trainable_identities: self.config.identity_embedding
                == IdentityEmbeddingKind::TrainableRandom,
        }
    }

    /// The number of trainable scalars.
    pub fn num_params(&self) -> usize {
        self.net.num_params()
    }

    /// Re-initialises every weight (and the trainable identity table) from `init_seed`, and
    /// the optimizer with them: Adam's moments are keyed by parameter, so both must go.
    pub fn reset(&mut self, init_seed: u64) {
        let weights = Weights::init(&self.config, init_seed, table_identities(&self.vocabulary));
        self.net = AttentionNet::from_weights(&weights, self.config.identity_dim, &self.device);
        self.optimizer = Adam::new(&self.config);
        self.init_seed = init_seed;
        self.inference = OnceLock::new();
    }

    /// The burn forward in direct form for any (X, b) pairs, X padded to the longest state:
    /// the logits of f_θ. Identities outside the vocabulary are embedded on the fly (text of
    /// `describe`, or their initial random vector). For tests and benchmarks; planners use
    /// [`compile`](Self::compile).
    ///
    /// # Panics
    ///
    /// If an attribute is outside the vocabulary (a programmer error).
    pub fn logits(
        &self,
        pairs: &[(&AbstractState, &Behaviour)],
        describe: &dyn Fn(Identity) -> String,
    ) -> Vec<f32> {
        if pairs.is_empty() {
            return Vec::new();
        }
        let inference = self.inference();
        let d_in = self.config.d_in();
        let b = pairs.len();
        let n = pairs.iter().map(|(x, _)| x.len()).max().unwrap_or(0).max(1);
        let mut items = vec![0.0; b * n * d_in];
        let mut behaviour = Vec::with_capacity(b * d_in);
        let mut second = Vec::new();
        let mut second_weight = Vec::with_capacity(b);
        let mut pad = vec![true; b * n];
        let joint = (self.config.pair_query == PairQuery::Joint)
            .then(|| crate::joint::permutation(self.config.identity_dim));
        for (i, (state, beh)) in pairs.iter().enumerate() {
            for (slot, &item) in state.items().iter().enumerate() {
                let at = (i * n + slot) * d_in;
                items[at..at + d_in].copy_from_slice(&self.features(item, describe, inference));
                pad[i * n + slot] = false;
            }
            let first = self.features(beh.target(), describe, inference);
            match (beh.second_target(), &joint) {
                // A joint pair is one input: x(c₁) + π(x(c₂)).
                (Some(t), Some(pi)) => {
                    let x = crate::joint::joint_features(
                        &first,
                        &self.features(t, describe, inference),
                        pi,
                    );
                    behaviour.extend(x);
                    second.resize(second.len() + d_in, 0.0);
                    second_weight.push(0.0);
                }
                (Some(t), None) => {
                    behaviour.extend(first);
                    second.extend(self.features(t, describe, inference));
                    second_weight.push(1.0f32);
                }
                (None, _) => {
                    behaviour.extend(first);
                    second.resize(second.len() + d_in, 0.0);
                    second_weight.push(0.0);
                }
            }
        }
        let keep: Vec<f32> = pad.iter().map(|&p| if p { 0.0 } else { 1.0 }).collect();
        let device = self.config.backend.device();
        let batch = DirectBatch {
            items: Tensor::from_data(TensorData::new(items, [b, n, d_in]), &device),
            behaviour: Tensor::from_data(TensorData::new(behaviour, [b, d_in]), &device),
            pad: Tensor::from_data(TensorData::new(pad, [b, 1, n]), &device),
            keep: Tensor::from_data(TensorData::new(keep, [b, 1, n]), &device),
            second: second_weight.contains(&1.0).then(|| {
                (
                    Tensor::from_data(TensorData::new(second, [b, d_in]), &device),
                    Tensor::from_data(TensorData::new(second_weight, [b, 1]), &device),
                )
            }),
        };
        host(inference.net.direct_logits(&batch))
    }

    /// f_θ(X, b) for each behaviour, by the burn direct forward ([`logits`](Self::logits)).
    pub fn success_probs(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        describe: &dyn Fn(Identity) -> String,
    ) -> Vec<f64> {
        let pairs: Vec<_> = behaviours.iter().map(|b| (state, b)).collect();
        self.logits(&pairs, describe)
            .into_iter()
            .map(|z| sigmoid(f64::from(z)))
            .collect()
    }

    /// The fitted model as plain Rust for planning: V × V score table, V output values and
    /// the raw weights, built without burn on the hot path (see [`CompiledModel`]).
    pub fn compile(&self) -> CompiledModel {
        let inference = self.inference();
        let weights = inference.net.weights();
        CompiledModel::new(
            weights,
            &self.vocabulary,
            Arc::clone(&self.embedder),
            self.init_seed,
            self.config.pair_query,
        )
    }

    /// The pair-table forward on the inference copy (pairs must be inside the vocabulary).
    #[cfg(test)]
    pub(crate) fn pair_table_logits(&self, pairs: &[(&AbstractState, &Behaviour)]) -> Vec<f32> {
        let inference = self.inference();
        let device = Device::flex();
        let data =
            TrainingSet::from_pairs(pairs.iter().map(|&(x, b)| (x, b, 0.0)), &self.vocabulary);
        let indices: Vec<u32> = (0..data.len() as u32).collect();
        let (batch, _) = data.batch(&indices, self.vocabulary.len(), &device);
        let inputs = self.vocab_inputs(&device, &[]);
        let (s, vs) = inference.net.tables(inference.net.vocab_features(&inputs));
        host(inference.net.pair_logits(s, vs, &batch))
    }

    /// The autodiff network (for saving).
    pub(crate) fn net(&self) -> &AttentionNet {
        &self.net
    }

    /// Replaces the network (after loading), with a fresh optimizer.
    pub(crate) fn set_net(&mut self, net: AttentionNet) {
        self.net = net;
        self.optimizer = Adam::new(&self.config);
        self.inference = OnceLock::new();
    }

    /// The inference copy, made on first use after a change of the weights.
    fn inference(&self) -> &Inference {
        self.inference.get_or_init(|| {
            let net = self.net.valid();
            let identity_table = net.weights().identity_table;
            Inference {
                net,
                identity_table,
            }
        })
    }

    /// The input vector of `item` for the direct forward.
    fn features(
        &self,
        item: Item,
        describe: &dyn Fn(Identity) -> String,
        inference: &Inference,
    ) -> Vec<f32> {
        let dim = self.config.identity_dim;
        let attrs = self.vocabulary.num_attributes();
        let known = self
            .vocabulary
            .identity_index(item.identity)
            .and_then(|at| match self.config.identity_embedding {
                IdentityEmbeddingKind::FrozenText => self.vocabulary.text_vector(at),
                IdentityEmbeddingKind::TrainableRandom => inference
                    .identity_table
                    .as_ref()
                    .and_then(|t| t.get(at * dim..(at + 1) * dim)),
            });
        match known {
            Some(vector) => item_features(vector, item.attribute, attrs),
            None => {
                let vector = fresh_identity_vector(
                    self.config.identity_embedding,
                    item.identity,
                    describe,
                    &*self.embedder,
                    self.init_seed,
                    dim,
                );
                item_features(&vector, item.attribute, attrs)
            }
        }
    }
}

impl fmt::Debug for AttentionModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AttentionModel")
            .field("config", &self.config)
            .field("vocabulary_rows", &self.vocabulary.len())
            .field("init_seed", &self.init_seed)
            .finish_non_exhaustive()
    }
}

/// The identities of the trainable table, if the config has one and the vocabulary is not empty.
fn table_identities(vocabulary: &Vocabulary) -> Option<&[Identity]> {
    (vocabulary.kind() == IdentityEmbeddingKind::TrainableRandom && !vocabulary.is_empty())
        .then(|| vocabulary.identities())
}

/// burn's Adam with the config's betas and ε (burn's default ε is 1e-5, the paper's 1e-8): the
/// generative model's optimizer, and that of the attention model's reference steps in the
/// tests.
pub(crate) fn burn_adam(config: &AttentionConfig) -> burn::optim::ModuleOptimizer {
    burn::optim::AdamConfig::new()
        .with_beta_1(config.adam_betas.0 as f32)
        .with_beta_2(config.adam_betas.1 as f32)
        .with_epsilon(config.adam_eps as f32)
        .init()
}

/// The logistic function.
pub(crate) fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

mod fit;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{
        NUM_ATTRIBUTES, describe, max_diff, random_pairs, small_config, stats_of,
        with_second_changes,
    };
    use mead_abstraction::{HashedTextEmbedder, TransitionStats};

    fn model(config: AttentionConfig) -> AttentionModel {
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        AttentionModel::new(config, NUM_ATTRIBUTES, embedder).unwrap()
    }

    fn refs(pairs: &[(AbstractState, Behaviour)]) -> Vec<(&AbstractState, &Behaviour)> {
        pairs.iter().map(|(x, b)| (x, b)).collect()
    }

    #[test]
    fn the_pair_table_and_the_direct_forward_agree() {
        for kind in [
            IdentityEmbeddingKind::FrozenText,
            IdentityEmbeddingKind::TrainableRandom,
        ] {
            let config = AttentionConfig {
                identity_embedding: kind,
                ..AttentionConfig::default()
            };
            let mut m = model(config);
            let ids = [1, 2, 3, 4, 5, 6, 7];
            let pairs = with_second_changes(2, random_pairs(1, 200, &ids, 12), &ids);
            m.train_steps(&stats_of(&pairs), &describe, 0, 0).unwrap();
            m.reset(99);
            let direct = m.logits(&refs(&pairs), &describe);
            let pair = m.pair_table_logits(&refs(&pairs));
            let diff = max_diff(&direct, &pair);
            assert!(diff < 1e-5, "{kind:?}: max |Δlogit| = {diff}");
            assert!(
                direct.iter().any(|&z| z.abs() > 1e-3),
                "the logits are not trivial"
            );
        }
    }

    #[test]
    fn bad_inputs_are_refused_with_typed_errors() {
        let mut m = model(small_config());
        assert!(matches!(
            m.fit(&TransitionStats::new(), &describe, 0),
            Err(WorldModelError::NoData)
        ));
        let wrong = AttentionModel::new(small_config(), 3, Arc::new(HashedTextEmbedder::new(300)));
        assert!(matches!(
            wrong,
            Err(WorldModelError::EmbedderDimension {
                expected: 16,
                found: 300
            })
        ));
        let none = AttentionModel::new(small_config(), 0, Arc::new(HashedTextEmbedder::new(16)));
        assert!(matches!(none, Err(WorldModelError::NumAttributes(0))));
    }

    #[test]
    fn a_model_can_move_to_another_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<AttentionModel>();
    }

    #[test]
    fn the_paper_model_has_the_paper_shape() {
        let m = model(AttentionConfig::default());
        // (600·128 + 128) + (128·128 + 128) + 3·(128·256 + 256) + (256 + 1)
        assert_eq!(m.num_params(), 76_928 + 16_512 + 3 * 33_024 + 257);
    }
}
