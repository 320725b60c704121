//! Fitting: Algorithm 1's inner loop, and the single training step in pair-table form.

use std::sync::OnceLock;
use std::time::Instant;

#[cfg(test)]
use burn::optim::GradientsParams;
#[cfg(test)]
use burn::tensor::Device;
#[cfg(test)]
use burn::tensor::activation::log_sigmoid;
use burn::tensor::{Tensor, TensorData};
use mead_abstraction::embedding::attribute_one_hot;
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{Attribute, Identity, TransitionStats};
use rand_chacha::rand_core::Rng;

use super::AttentionModel;
use crate::dataset::{BatchSampler, HeldRows, TrainingSet};
use crate::dense::Weights;
use crate::helper::Helper;
use crate::init::{init_seeds, random_identity_vector};
use crate::net::AttentionNet;
#[cfg(test)]
use crate::net::{PairBatch, VocabInputs, host};
use crate::pair_loss::PairLoss;
#[cfg(test)]
use crate::pair_loss::batch_loss;
use crate::progress::RunningAccuracy;
use crate::table_grad::{VocabParts, table_gradients};
use crate::{AttentionConfig, FitReport, IdentityEmbeddingKind, PairQuery, WorldModelError};

/// One fit's training data, the constant parts of the network's input, the batch sampler and
/// the host buffers of the pair-table loss.
struct Session {
    parts: VocabParts,
    /// The data on the rows it uses ([`TrainingSet::compact`]): the tables hold those rows
    /// only.
    data: TrainingSet,
    sampler: BatchSampler,
    loss: PairLoss,
    /// `[pairs]` whether a pair counts toward the accuracy
    /// ([`decided_z`](crate::AttentionConfig::decided_z)); `None`: every pair does.
    decided: Option<Vec<bool>>,
    /// The network's weights on the host as the last step left them (`None`: read them from
    /// the network, after a reset).
    weights: Option<Weights>,
    /// The second thread of the step, when the machine gives the fit one.
    helper: Option<Helper>,
    /// Set: steps run the plain burn form with burn's Adam instead (the reference of the
    /// tests).
    #[cfg(test)]
    reference: Option<Reference>,
}

/// The plain burn form's inputs, data on the whole vocabulary, and optimizer.
#[cfg(test)]
struct Reference {
    inputs: VocabInputs,
    data: TrainingSet,
    optimizer: burn::optim::ModuleOptimizer,
}

impl AttentionModel {
    /// Fits the model to `stats` from scratch: the inner loop of the paper's Algorithm 1.
    ///
    /// New identities are first added to the vocabulary (their text from `describe`, the
    /// object map's description). Then the weights and the optimizer are reset (unless
    /// [`reset_before_fit`](crate::AttentionConfig::reset_before_fit) is off: the ablation
    /// goes on from the last fit's), and Adam
    /// minimises the mean binary cross-entropy against the soft targets ρ(X, b) on batches of
    /// up to `max_batch` unique (X, b) pairs drawn uniformly (all pairs when there are fewer).
    /// Training runs for at least `min_steps` and until the running accuracy (on the pairs
    /// [`decided_z`](crate::AttentionConfig::decided_z) counts) reaches `target_accuracy`;
    /// at a local minimum (see [`AttentionConfig`](crate::AttentionConfig)) the weights are reset
    /// again; after `max_steps` it stops regardless. The running accuracy describes the
    /// current weights only: after a reset it starts from no evidence (a bias-corrected
    /// average), and the stop test waits until it has seen ⌈1/(1 − s)⌉ of their batches
    /// (s = [`accuracy_smoothing`](crate::AttentionConfig::accuracy_smoothing)), so a lucky
    /// first batch of fresh weights does not end the fit. Every random choice derives from
    /// `seed`.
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
        let data = self.prepare(stats, describe)?;
        let mut init_seeds = init_seeds(seed);
        let first_weights = init_seeds.next_u64();
        if self.config.reset_before_fit {
            self.reset(first_weights);
        }
        let session = self.session(data, stats, seed);
        let config = self.config.clone();
        let mut trainer = ModelTrainer {
            model: self,
            session,
            init_seeds,
        };
        let FitLoop {
            steps,
            resets,
            loss,
            accuracy,
            converged,
        } = fit_loop(&config, &mut trainer);
        trainer.model.sync(&mut trainer.session);
        let report = FitReport {
            steps,
            resets,
            accuracy,
            loss,
            converged,
            pairs: stats.len(),
            vocabulary: self.vocabulary.len(),
            seconds: start.elapsed().as_secs_f64(),
        };
        tracing::debug!(?report, "world model fitted");
        Ok(report)
    }

    /// Runs exactly `steps` optimizer steps on `stats` from the current weights, with no
    /// reset and no stopping test: the hook for benchmarks (steps per second) and for callers
    /// with their own schedule. Batches come from `seed`; the report's `accuracy` is the
    /// running accuracy over these steps and `resets` is 0.
    pub fn train_steps(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        steps: usize,
        seed: u64,
    ) -> Result<FitReport, WorldModelError> {
        let start = Instant::now();
        if stats.is_empty() {
            return Err(WorldModelError::NoData);
        }
        let data = self.prepare(stats, describe)?;
        let mut session = self.session(data, stats, seed);
        let (loss, running) = self.run_steps(&mut session, steps);
        Ok(FitReport {
            steps,
            resets: 0,
            accuracy: running.value(),
            loss,
            converged: running.value() >= self.config.target_accuracy,
            pairs: stats.len(),
            vocabulary: self.vocabulary.len(),
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// `steps` optimizer steps of `session`: the last batch's loss and the running accuracy.
    fn run_steps(&mut self, session: &mut Session, steps: usize) -> (f64, RunningAccuracy) {
        let mut running = RunningAccuracy::new(&self.config);
        for _ in 0..steps {
            running.observe(self.step(session));
        }
        self.sync(session);
        let loss = if steps > 0 {
            session.loss.last_loss()
        } else {
            f64::NAN
        };
        (loss, running)
    }

    /// [`train_steps`](Self::train_steps) in the plain burn form with burn's Adam (the
    /// reference of the tests): the last batch's loss.
    #[cfg(test)]
    fn reference_train_steps(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        steps: usize,
        seed: u64,
    ) -> f64 {
        let data = self.prepare(stats, describe).expect("valid test data");
        let mut session = self.session(data.clone(), stats, seed);
        session.reference = Some(Reference {
            inputs: self.vocab_inputs(&self.device, &data.joint),
            data,
            optimizer: super::burn_adam(&self.config),
        });
        self.run_steps(&mut session, steps).0
    }

    /// Grows the vocabulary (and the trainable table) to cover `stats`, and lays out the data.
    fn prepare(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
    ) -> Result<TrainingSet, WorldModelError> {
        let new = self
            .vocabulary
            .insert_stats(stats, describe, &*self.embedder)?;
        if new > 0 && self.config.identity_embedding == IdentityEmbeddingKind::TrainableRandom {
            // New identities join the trainable table at their initial random vectors.
            let dim = self.config.identity_dim;
            let mut table = self.inference().identity_table.clone().unwrap_or_default();
            let known = table.len() / dim;
            for &identity in &self.vocabulary.identities()[known..] {
                table.extend(random_identity_vector(self.init_seed, identity, dim));
            }
            let device = self.device.clone();
            self.net.set_identity_table(table, dim, &device);
            self.inference = OnceLock::new();
        }
        let data = TrainingSet::from_stats(stats, &self.vocabulary, self.config.rho_epsilon);
        Ok(match self.config.pair_query {
            PairQuery::Sum => data,
            PairQuery::Joint => data.join_pairs(self.vocabulary.len()),
        })
    }

    /// The tensors and sampler of one training run, on the vocabulary rows `data` uses.
    fn session(&self, data: TrainingSet, stats: &TransitionStats, seed: u64) -> Session {
        let sampler = BatchSampler::new(
            data.len(),
            self.config.max_batch,
            component_rng(seed, "world-model/batches"),
        );
        let (data, held) = data.compact();
        Session {
            parts: self.vocab_parts(&held, &data.joint),
            data,
            sampler,
            loss: PairLoss::default(),
            decided: decided_pairs(stats, self.config.decided_z, self.config.rho_epsilon),
            weights: None,
            helper: (self.threads >= 2).then(Helper::spawn),
            #[cfg(test)]
            reference: None,
        }
    }

    /// One Adam step on one batch; returns the batch's accuracy (its loss is
    /// [`PairLoss::last_loss`], computed when asked). The weights stay on the host in the
    /// session until [`sync`](Self::sync).
    fn step(&mut self, session: &mut Session) -> f64 {
        #[cfg(test)]
        if session.reference.is_some() {
            return self.reference_step(session);
        }
        let indices = session.sampler.next_batch();
        let mut weights = session.weights.take().unwrap_or_else(|| self.net.weights());
        let (parts, data, loss) = (&session.parts, &session.data, &mut session.loss);
        let helper = session.helper.as_ref();
        let grads = table_gradients(&weights, parts, data, indices, loss, helper);
        self.optimizer
            .step(self.config.learning_rate, &mut weights, grads, helper);
        session.weights = Some(weights);
        self.inference = OnceLock::new();
        let decided = session.decided.as_deref();
        batch_accuracy(
            &session.loss.logits,
            &session.loss.targets,
            indices,
            decided,
        )
    }

    /// Puts the session's weights into the network (after its last step).
    fn sync(&mut self, session: &mut Session) {
        if let Some(weights) = session.weights.take() {
            self.net = AttentionNet::from_weights(&weights, self.config.identity_dim, &self.device);
        }
    }

    /// The constant parts of the inputs of the held vocabulary rows (frozen text embeddings,
    /// tiled attribute one-hots, and the 0/1 matrix that spreads them over the rows) on the
    /// training device. With joint pairs (`joint` non-empty: rows from the vocabulary's size
    /// on are pairs) the identities and attributes come twice, as they are and through the
    /// pair permutation π, and a pair's row spreads its first change's identity and attribute
    /// and its second change's permuted ones: x(c₁) + π(x(c₂)).
    fn vocab_parts(&self, held: &HeldRows, joint: &[(u32, u32)]) -> VocabParts {
        let rows = &held.rows;
        let v = &self.vocabulary;
        let (n, dim, attrs) = (v.num_identities(), v.identity_dim(), v.num_attributes());
        let frozen = self.config.identity_embedding == IdentityEmbeddingKind::FrozenText;
        let pi = (!joint.is_empty()).then(|| crate::joint::permutation(dim));
        let copies = if pi.is_some() { 2 } else { 1 };
        // The hand-written step runs without the autodiff graph.
        let device = &self.config.backend.device();
        let matrix = |values: Vec<f32>, rows| {
            Tensor::from_data(TensorData::new(values, [rows, dim]), device)
        };
        // Each block's rows as they are, then (joint pairs) permuted.
        let twice = |block: Vec<f32>| match &pi {
            None => block,
            Some(pi) => {
                let permuted: Vec<f32> = block
                    .chunks(dim)
                    .flat_map(|row| crate::joint::permuted(row, pi))
                    .collect();
                [block, permuted].concat()
            }
        };
        let identities = frozen.then(|| {
            let vectors = (0..n).flat_map(|i| {
                v.text_vector(i)
                    .expect("frozen-text identities have a vector")
                    .iter()
                    .copied()
            });
            matrix(twice(vectors.collect()), copies * n)
        });
        let blocks = (0..attrs).flat_map(|a| {
            let a = u8::try_from(a).expect("at most 256 attributes");
            attribute_one_hot(Attribute(a), attrs, dim)
        });
        let (identity_columns, columns) = (copies * n, copies * (n + attrs));
        let mut spread = vec![0.0f32; rows.len() * columns];
        let vocabulary_rows = v.len();
        for (at, &r) in rows.iter().enumerate() {
            let line = &mut spread[at * columns..(at + 1) * columns];
            let (r, second) = match (r as usize).checked_sub(vocabulary_rows) {
                None => (r as usize, None),
                Some(k) => {
                    let (first, second) = joint[k];
                    (first as usize, Some(second as usize))
                }
            };
            line[r / attrs] = 1.0;
            line[identity_columns + r % attrs] = 1.0;
            if let Some(c) = second {
                line[n + c / attrs] += 1.0;
                line[identity_columns + attrs + c % attrs] += 1.0;
            }
        }
        VocabParts {
            identities,
            attributes: matrix(twice(blocks.collect()), copies * attrs),
            spread: Tensor::from_data(TensorData::new(spread, [rows.len(), columns]), device),
            num_identities: identity_columns,
            queries: held.queries,
            keys: held.keys,
        }
    }

    /// The plain burn form's step (the reference): the pair-table batch built as tensors,
    /// gathers, softmax and BCE on the graph.
    #[cfg(test)]
    fn reference_step(&mut self, session: &mut Session) -> f64 {
        let indices = session.sampler.next_batch().to_vec();
        let reference = session.reference.as_mut().expect("a reference session");
        let (loss, logits, rho) = self.reference_loss(&reference.inputs, &reference.data, &indices);
        let grads = GradientsParams::from_grads(loss.backward(), &self.net);
        self.net = reference
            .optimizer
            .step(self.config.learning_rate, self.net.clone(), grads);
        self.inference = OnceLock::new();
        let accuracy = batch_accuracy(&logits, &rho, &indices, session.decided.as_deref());
        (session.loss.logits, session.loss.targets) = (logits, rho);
        accuracy
    }

    /// The plain burn form's mean BCE of the pairs `indices` on the graph, with the logits
    /// and targets.
    #[cfg(test)]
    fn reference_loss(
        &self,
        inputs: &VocabInputs,
        data: &TrainingSet,
        indices: &[u32],
    ) -> (Tensor<1>, Vec<f32>, Vec<f32>) {
        let rows = self.vocabulary.len() + data.joint.len();
        let (batch, rho): (PairBatch, Vec<f32>) = data.batch(indices, rows, &self.device);
        let rho_tensor =
            Tensor::<1>::from_data(TensorData::new(rho.clone(), [rho.len()]), &self.device);
        let (s, vs) = self.net.tables(self.net.vocab_features(inputs));
        let z = self.net.pair_logits(s, vs, &batch);
        // BCE with logits on soft targets: (1 − ρ)·z − log σ(z).
        let loss = (rho_tensor.neg().add_scalar(1.0) * z.clone() - log_sigmoid(z.clone())).mean();
        (loss, host(z), rho)
    }

    /// The vocabulary rows' inputs as the plain pair-table forward takes them, on `device`,
    /// then (frozen text only) those of the `joint` pairs, x(c₁) + π(x(c₂)).
    #[cfg(test)]
    pub(super) fn vocab_inputs(&self, device: &Device, joint: &[(u32, u32)]) -> VocabInputs {
        let v = &self.vocabulary;
        let (rows, dim, attrs) = (v.len(), v.identity_dim(), v.num_attributes());
        match self.config.identity_embedding {
            IdentityEmbeddingKind::FrozenText => {
                let features = |row: usize| {
                    let text = v
                        .text_vector(row / attrs)
                        .expect("frozen-text identities have a vector");
                    v.features(row, text)
                };
                let mut x: Vec<f32> = (0..rows).flat_map(features).collect();
                let pi = crate::joint::permutation(dim);
                for &(first, second) in joint {
                    let (first, second) = (features(first as usize), features(second as usize));
                    x.extend(crate::joint::joint_features(&first, &second, &pi));
                }
                let rows = rows + joint.len();
                VocabInputs::Fixed(Tensor::from_data(
                    TensorData::new(x, [rows, 2 * dim]),
                    device,
                ))
            }
            IdentityEmbeddingKind::TrainableRandom => {
                let row_identity: Vec<i64> = (0..rows).map(|r| (r / attrs) as i64).collect();
                let block: Vec<f32> = (0..rows)
                    .flat_map(|r| attribute_one_hot(v.item(r).attribute, attrs, dim))
                    .collect();
                VocabInputs::Trainable {
                    row_identity: Tensor::from_data(TensorData::new(row_identity, [rows]), device),
                    attribute_block: Tensor::from_data(TensorData::new(block, [rows, dim]), device),
                }
            }
        }
    }
}

/// The two moves of the fit loop on a model, apart from the loop itself, so that the loop's
/// stopping and reset rules can be tested on scripted batch accuracies.
trait Trainer {
    /// One optimizer step; the batch's accuracy.
    fn step(&mut self) -> f64;
    /// The last step's batch loss.
    fn last_loss(&self) -> f64;
    /// Fresh random weights and a fresh optimizer.
    fn reset(&mut self);
}

/// The attention model as the fit loop trains it.
struct ModelTrainer<'a> {
    model: &'a mut AttentionModel,
    session: Session,
    init_seeds: ComponentRng,
}

impl Trainer for ModelTrainer<'_> {
    fn step(&mut self) -> f64 {
        self.model.step(&mut self.session)
    }

    fn last_loss(&self) -> f64 {
        self.session.loss.last_loss()
    }

    fn reset(&mut self) {
        self.model.reset(self.init_seeds.next_u64());
        self.session.weights = None;
    }
}

/// What the fit loop ends with.
#[derive(Debug)]
struct FitLoop {
    steps: usize,
    resets: usize,
    loss: f64,
    accuracy: f64,
    converged: bool,
}

/// Algorithm 1's inner loop from freshly reset weights (see [`AttentionModel::fit`]).
fn fit_loop(config: &AttentionConfig, trainer: &mut impl Trainer) -> FitLoop {
    let mut running = RunningAccuracy::new(config);
    let target = config.target_accuracy;
    let (mut steps, mut resets) = (0, 0);
    // The running accuracies of the fit's local minima so far.
    let mut plateaus: Vec<f64> = Vec::new();
    while steps < config.max_steps {
        let batch_accuracy = trainer.step();
        steps += 1;
        running.observe(batch_accuracy);
        if steps >= config.min_steps && running.reached(target) {
            break;
        }
        if steps < config.max_steps && running.at_local_minimum(target) {
            let accuracy = running.value();
            let again = plateaus
                .iter()
                .any(|&p| (p - accuracy).abs() < config.plateau_repeat_tolerance);
            if again && steps >= config.min_steps {
                tracing::debug!(
                    steps,
                    accuracy,
                    "world model at the same plateau after a reset: the data sets it, the fit ends"
                );
                break;
            }
            plateaus.push(accuracy);
            tracing::debug!(
                steps,
                accuracy,
                "world model at a local minimum: resetting the weights"
            );
            trainer.reset();
            running.restart();
            resets += 1;
        }
    }
    FitLoop {
        steps,
        resets,
        loss: if steps > 0 {
            trainer.last_loss()
        } else {
            f64::NAN
        },
        accuracy: running.value(),
        converged: steps >= config.min_steps && running.reached(target),
    }
}

/// The fraction of the batch's pairs (`indices`) where (f > 0.5) == (ρ > 0.5), of those
/// `decided` counts (all when `None`; 1 when it counts none).
fn batch_accuracy(logits: &[f32], rho: &[f32], indices: &[u32], decided: Option<&[bool]>) -> f64 {
    let (mut counted, mut correct) = (0usize, 0usize);
    for ((&z, &r), &i) in logits.iter().zip(rho).zip(indices) {
        if decided.is_none_or(|d| d[i as usize]) {
            counted += 1;
            correct += usize::from((z > 0.0) == (r > 0.5));
        }
    }
    if counted == 0 {
        1.0
    } else {
        correct as f64 / counted as f64
    }
}

/// Per entry of `stats`, whether its ρ lies more than `z` standard errors from ½:
/// |ρ − ½| > z·√(ρ(1 − ρ)/N) at smoothing `epsilon`; `None` when `z` is 0 (every pair counts).
fn decided_pairs(stats: &TransitionStats, z: f64, epsilon: f64) -> Option<Vec<bool>> {
    (z > 0.0).then(|| {
        stats
            .entries()
            .iter()
            .map(|e| {
                let rho = e.counts.rho(epsilon);
                let n = e.counts.total.max(1) as f64;
                (rho - 0.5).abs() > z * (rho * (1.0 - rho) / n).sqrt()
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::attention::sigmoid;
    use crate::testing::{
        DOOR, IN_INVENTORY, IN_WORLD, KEY, NUM_ATTRIBUTES, PLAYER, USED, describe, max_diff,
        random_pairs, rule, rule_stats, small_config, with_second_changes,
    };
    use crate::{AttentionConfig, BackendKind};
    use mead_abstraction::{AbstractState, Behaviour, HashedTextEmbedder, Item, SuccessModel};

    fn model(config: AttentionConfig) -> AttentionModel {
        let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
        AttentionModel::new(config, NUM_ATTRIBUTES, embedder).unwrap()
    }

    /// The fraction of the rule world's pairs the compiled model gets right.
    fn rule_accuracy(model: &AttentionModel) -> f64 {
        let compiled = model.compile();
        let stats = rule_stats();
        let correct = stats
            .entries()
            .iter()
            .filter(|e| {
                (compiled.success_prob(&e.state, &e.behaviour) > 0.5)
                    == rule(&e.state, &e.behaviour)
            })
            .count();
        correct as f64 / stats.len() as f64
    }

    #[test]
    fn fit_learns_the_key_and_door_rule() {
        // On every backend of the build (NdArray with `--features ndarray`).
        for backend in [BackendKind::Flex, BackendKind::Ndarray] {
            if !backend.is_built() {
                continue;
            }
            let mut m = model(AttentionConfig {
                backend,
                ..small_config()
            });
            let stats = rule_stats();
            let report = m.fit(&stats, &describe, 7).unwrap();
            assert!(report.converged, "{report:?}");
            assert!(
                report.accuracy >= 0.95 && report.steps <= 1500,
                "{report:?}"
            );
            assert_eq!((report.pairs, report.vocabulary), (stats.len(), 6 * 3));
            assert!(rule_accuracy(&m) >= 0.95, "{}", rule_accuracy(&m));
            // The use-the-door behaviour depends on the key being carried.
            let door = Behaviour::new(Item::new(DOOR, IN_WORLD), USED);
            let base = [Item::new(PLAYER, IN_WORLD), Item::new(DOOR, IN_WORLD)];
            let with = AbstractState::new(base.into_iter().chain([Item::new(KEY, IN_INVENTORY)]));
            let without = AbstractState::new(base.into_iter().chain([Item::new(KEY, IN_WORLD)]));
            let p = |x: &AbstractState| m.success_probs(x, &[door], &describe)[0];
            assert!(
                p(&with) > 0.5 && p(&without) < 0.5,
                "{} {}",
                p(&with),
                p(&without)
            );
            // The compiled tables agree with burn on the trained model too (to f32 precision of
            // logits that are now far from 0).
            let compiled = m.compile();
            let pairs: Vec<_> = stats
                .entries()
                .iter()
                .map(|e| (&e.state, &e.behaviour))
                .collect();
            for ((x, b), z) in pairs.iter().zip(m.logits(&pairs, &describe)) {
                let c = compiled.logits(x, &[**b])[0];
                assert!((c - z).abs() <= 1e-5 * z.abs().max(1.0), "{c} vs {z}");
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_fit() {
        let stats = rule_stats();
        let config = AttentionConfig {
            min_steps: 60,
            max_steps: 60,
            ..small_config()
        };
        let (mut a, mut b, mut c) = (model(config.clone()), model(config.clone()), model(config));
        let ra = a.fit(&stats, &describe, 3).unwrap();
        let rb = b.fit(&stats, &describe, 3).unwrap();
        let rc = c.fit(&stats, &describe, 4).unwrap();
        assert_eq!(
            (ra.steps, ra.loss, ra.accuracy),
            (rb.steps, rb.loss, rb.accuracy)
        );
        let pairs: Vec<_> = stats
            .entries()
            .iter()
            .map(|e| (&e.state, &e.behaviour))
            .collect();
        let (la, lb) = (a.logits(&pairs, &describe), b.logits(&pairs, &describe));
        assert_eq!(la, lb);
        assert_ne!(la, c.logits(&pairs, &describe));
        assert_ne!(ra.loss, rc.loss);
    }

    #[test]
    fn every_fit_starts_from_scratch() {
        let stats = rule_stats();
        let config = AttentionConfig {
            min_steps: 80,
            max_steps: 80,
            ..small_config()
        };
        let mut twice = model(config.clone());
        twice.fit(&stats, &describe, 1).unwrap();
        let second = twice.fit(&stats, &describe, 2).unwrap();
        let mut once = model(config);
        let only = once.fit(&stats, &describe, 2).unwrap();
        // Bit-identical: neither the weights nor Adam's moments survive a fit.
        assert_eq!((second.loss, second.accuracy), (only.loss, only.accuracy));
        let pairs: Vec<_> = stats
            .entries()
            .iter()
            .map(|e| (&e.state, &e.behaviour))
            .collect();
        assert_eq!(
            twice.logits(&pairs, &describe),
            once.logits(&pairs, &describe)
        );
    }

    #[test]
    fn without_the_reset_a_fit_goes_on_from_the_last() {
        let stats = rule_stats();
        let pairs: Vec<_> = stats
            .entries()
            .iter()
            .map(|e| (&e.state, &e.behaviour))
            .collect();
        // One fit to the rule, then a one-step fit: from the fitted weights it keeps the
        // rule; from fresh ones (the paper's reset) it is back at its initial guesses.
        let one_step = |reset_before_fit| {
            let mut m = model(AttentionConfig {
                reset_before_fit,
                ..small_config()
            });
            m.fit(&stats, &describe, 7).unwrap();
            let fitted = m.logits(&pairs, &describe);
            m.config.min_steps = 1;
            m.config.max_steps = 1;
            m.fit(&stats, &describe, 8).unwrap();
            (fitted, m.logits(&pairs, &describe), rule_accuracy(&m))
        };
        let (fitted, warm, warm_accuracy) = one_step(false);
        let (_, cold, cold_accuracy) = one_step(true);
        assert!(
            max_diff(&fitted, &warm) < 0.1,
            "{}",
            max_diff(&fitted, &warm)
        );
        assert!(
            max_diff(&fitted, &cold) > 1.0,
            "{}",
            max_diff(&fitted, &cold)
        );
        assert!(
            warm_accuracy >= 0.95 && cold_accuracy < 0.9,
            "{warm_accuracy} {cold_accuracy}"
        );
    }

    #[test]
    fn a_local_minimum_resets_the_weights() {
        // Two identities with the same description look identical to the model, and one
        // succeeds where the other fails: the accuracy is stuck at exactly 0.5, so with a short
        // patience the fit resets every 20 steps and gives up at max_steps.
        let twin = |id: u32| Item::new(Identity(id), IN_WORLD);
        let mut stats = TransitionStats::new();
        for (id, success) in [(8, true), (9, false)] {
            let x = AbstractState::new([twin(id)]);
            stats.record(&x, &Behaviour::new(twin(id), IN_INVENTORY), success);
        }
        let config = AttentionConfig {
            min_steps: 10,
            max_steps: 100,
            plateau_patience: 20,
            ..small_config()
        };
        let mut m = model(config);
        let report = m.fit(&stats, &|_| "twin".to_owned(), 5).unwrap();
        assert_eq!((report.steps, report.resets), (100, 4), "{report:?}");
        assert!(!report.converged);
        assert_eq!(report.accuracy, 0.5);
    }

    #[test]
    fn the_trainable_random_embedding_trains() {
        let config = AttentionConfig {
            identity_embedding: IdentityEmbeddingKind::TrainableRandom,
            ..small_config()
        };
        let mut m = model(config);
        let report = m
            .fit(
                &rule_stats(),
                &|_| panic!("random embeddings need no text"),
                11,
            )
            .unwrap();
        assert!(report.converged, "{report:?}");
        assert!(rule_accuracy(&m) >= 0.95);
        // The identity table moved away from its N(0, 1) start.
        let table = m.inference().identity_table.clone().unwrap();
        let start = random_identity_vector(m.init_seed(), m.vocabulary().identities()[0], 16);
        assert_ne!(table[..16], start[..]);
    }

    #[test]
    fn train_steps_runs_exactly_the_steps_asked_without_resetting() {
        let stats = rule_stats();
        let mut m = model(small_config());
        let pairs: Vec<_> = stats
            .entries()
            .iter()
            .map(|e| (&e.state, &e.behaviour))
            .collect();
        m.train_steps(&stats, &describe, 0, 0).unwrap();
        let before = m.logits(&pairs, &describe);
        let report = m.train_steps(&stats, &describe, 25, 0).unwrap();
        assert_eq!((report.steps, report.resets), (25, 0));
        assert!(report.loss.is_finite());
        assert_ne!(before, m.logits(&pairs, &describe));
    }

    /// Random pairs over seven identities, every other behaviour two-item, with mixed
    /// outcomes; a model of kind `kind` with `max_batch`, at the paper's sizes or (`small`)
    /// at identity width 64 and d_k 128 < d_hidden + 1.
    fn reference_setup(
        kind: IdentityEmbeddingKind,
        max_batch: usize,
        small: bool,
    ) -> (AttentionModel, TransitionStats) {
        let ids = [1, 2, 3, 4, 5, 6, 7];
        let pairs = with_second_changes(2, random_pairs(1, 300, &ids, 12), &ids);
        let mut stats = TransitionStats::new();
        for (i, (x, b)) in pairs.iter().enumerate() {
            stats.record(x, b, i % 3 == 0);
            if i % 5 == 0 {
                stats.record(x, b, true);
            }
        }
        // An identity seen with two of its attributes only: the rows of the others are in the
        // vocabulary but not in the data.
        let rare = Item::new(Identity(9), Attribute(0));
        let x = AbstractState::new([rare, Item::new(Identity(1), Attribute(0))]);
        stats.record(&x, &Behaviour::new(rare, Attribute(1)), true);
        let paper = AttentionConfig::default();
        let config = AttentionConfig {
            identity_embedding: kind,
            max_batch,
            identity_dim: if small { 64 } else { paper.identity_dim },
            d_k: if small { 128 } else { paper.d_k },
            ..paper
        };
        (model(config), stats)
    }

    #[test]
    fn the_fast_step_has_the_plain_forms_loss_and_gradients() {
        for (kind, small, pair_query) in [
            (IdentityEmbeddingKind::FrozenText, false, PairQuery::Sum),
            (
                IdentityEmbeddingKind::TrainableRandom,
                false,
                PairQuery::Sum,
            ),
            (IdentityEmbeddingKind::FrozenText, true, PairQuery::Sum),
            (IdentityEmbeddingKind::FrozenText, false, PairQuery::Joint),
            (IdentityEmbeddingKind::FrozenText, true, PairQuery::Joint),
        ] {
            let (mut m, stats) = reference_setup(kind, 2048, small);
            m.config.pair_query = pair_query;
            let data = m.prepare(&stats, &describe).unwrap();
            m.reset(7);
            // A few steps first, so that the weights are not the initial ones.
            let mut session = m.session(data.clone(), &stats, 0);
            m.run_steps(&mut session, 5);
            let all: Vec<u32> = (0..data.len() as u32).collect();
            for indices in [&all[..], &all[..97]] {
                let inputs = m.vocab_inputs(&m.device, &data.joint);
                let (loss, logits, rho) = m.reference_loss(&inputs, &data, indices);
                let reference_loss = batch_loss(&logits, &rho);
                let device_loss = f64::from(host(loss.clone())[0]);
                let reference = m.net.gradients(&mut loss.backward());
                let mut pair_loss = PairLoss::default();
                let (compact, held) = data.compact();
                let vocabulary_rows = m.vocabulary.len();
                let held_vocabulary = held
                    .rows
                    .iter()
                    .filter(|&&r| (r as usize) < vocabulary_rows);
                assert!(
                    held_vocabulary.count() < vocabulary_rows,
                    "the data leaves rows unused"
                );
                assert_eq!(
                    held.rows.len()
                        - held
                            .rows
                            .iter()
                            .filter(|&&r| (r as usize) < vocabulary_rows)
                            .count(),
                    data.joint.len(),
                    "every joint pair has a row"
                );
                assert!(
                    held.queries < held.rows.len() && held.keys < held.rows.len(),
                    "some rows are only queries and some only keys"
                );
                let parts = m.vocab_parts(&held, &compact.joint);
                let weights = m.net.weights();
                let fast =
                    table_gradients(&weights, &parts, &compact, indices, &mut pair_loss, None);
                // On two threads the step's arithmetic is the same, bit for bit.
                let mut two_threads = PairLoss::default();
                let helper = Helper::spawn();
                let shared = table_gradients(
                    &weights,
                    &parts,
                    &compact,
                    indices,
                    &mut two_threads,
                    Some(&helper),
                );
                assert_eq!(
                    shared.tensors(),
                    fast.tensors(),
                    "{kind:?}: two threads differ"
                );
                assert_eq!(two_threads.logits, pair_loss.logits);
                let fast_loss = pair_loss.last_loss();
                assert!(
                    (fast_loss - reference_loss).abs() < 1e-5
                        && (fast_loss - device_loss).abs() < 1e-5,
                    "{kind:?}: loss {fast_loss} vs {reference_loss} ({device_loss} on the device)"
                );
                assert_eq!(pair_loss.targets, rho);
                assert!(max_diff(&pair_loss.logits, &logits) < 1e-5);
                let (r, f) = (reference.tensors(), fast.tensors());
                assert_eq!(r.len(), f.len());
                assert_eq!(
                    r.len(),
                    if kind == IdentityEmbeddingKind::TrainableRandom {
                        13
                    } else {
                        12
                    }
                );
                for (i, (r, f)) in r.iter().zip(&f).enumerate() {
                    let diff = max_diff(r, f);
                    let scale = r.iter().fold(0.0f32, |m, x| m.max(x.abs()));
                    assert!(
                        diff < 1e-5,
                        "{kind:?}: weight tensor {i}: max |Δgrad| = {diff}"
                    );
                    // Every tensor has a gradient except the key bias, to which the softmax is
                    // blind (it shifts all of a behaviour's scores alike).
                    if i != 5 {
                        assert!(
                            scale > 1e-6,
                            "{kind:?} {pair_query:?} small {small}: weight tensor {i} has no gradient ({scale})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_short_fit_gives_the_plain_forms_logits() {
        for kind in [
            IdentityEmbeddingKind::FrozenText,
            IdentityEmbeddingKind::TrainableRandom,
        ] {
            // Sampled batches of 64 of the ~300 pairs, and whole ones.
            for max_batch in [64, 2048] {
                let (mut fast, stats) = reference_setup(kind, max_batch, false);
                let (mut plain, _) = reference_setup(kind, max_batch, false);
                let config = AttentionConfig {
                    learning_rate: 1e-3,
                    ..fast.config().clone()
                };
                fast.config = config.clone();
                plain.config = config;
                fast.train_steps(&stats, &describe, 0, 0).unwrap();
                plain.train_steps(&stats, &describe, 0, 0).unwrap();
                fast.reset(3);
                plain.reset(3);
                // Ten steps: the two forms round differently, and Adam (ε = 1e-8) turns a
                // rounding-sized gradient, like the key bias's, which is exactly zero in exact
                // arithmetic, into a full-size step; measured, the logits agree to 4e-6 after
                // 10 steps and 2e-5 after 20, then part (2e-2 after 50 whole batches) where
                // attention sits near a tie.
                let fast_loss = fast.train_steps(&stats, &describe, 10, 9).unwrap().loss;
                let plain_loss = plain.reference_train_steps(&stats, &describe, 10, 9);
                let pairs: Vec<_> = stats
                    .entries()
                    .iter()
                    .map(|e| (&e.state, &e.behaviour))
                    .collect();
                let (a, b) = (
                    fast.logits(&pairs, &describe),
                    plain.logits(&pairs, &describe),
                );
                let diff = max_diff(&a, &b);
                assert!(
                    diff < 1e-4,
                    "{kind:?}, batch {max_batch}: max |Δlogit| = {diff}"
                );
                assert!(
                    (fast_loss - plain_loss).abs() < 1e-5,
                    "{fast_loss} vs {plain_loss}"
                );
                // The fit moved the logits.
                let mut fresh = reference_setup(kind, max_batch, false).0;
                fresh.train_steps(&stats, &describe, 0, 0).unwrap();
                fresh.reset(3);
                assert!(max_diff(&a, &fresh.logits(&pairs, &describe)) > 1e-2);
            }
        }
    }

    /// Scripted batch accuracies: `before` until the first reset, then `after` (its last
    /// value repeated); counts the resets.
    struct Scripted {
        before: f64,
        after: Vec<f64>,
        resets: usize,
        since_reset: usize,
    }

    impl Trainer for Scripted {
        fn step(&mut self) -> f64 {
            if self.resets == 0 {
                self.before
            } else {
                self.since_reset += 1;
                let i = (self.since_reset - 1).min(self.after.len() - 1);
                self.after[i]
            }
        }

        fn last_loss(&self) -> f64 {
            0.0
        }

        fn reset(&mut self) {
            self.resets += 1;
            self.since_reset = 0;
        }
    }

    /// The fit loop on scripted batch accuracies (`before` until the first reset, then
    /// `after` step by step, its last value from there on), with `min_steps` 10 and a
    /// plateau patience of 50 steps.
    fn scripted_fit(
        max_steps: usize,
        repeat_tolerance: f64,
        before: f64,
        after: &[f64],
    ) -> FitLoop {
        let config = AttentionConfig {
            min_steps: 10,
            max_steps,
            plateau_patience: 50,
            plateau_repeat_tolerance: repeat_tolerance,
            ..AttentionConfig::default()
        };
        let mut trainer = Scripted {
            before,
            after: after.to_vec(),
            resets: 0,
            since_reset: 0,
        };
        fit_loop(&config, &mut trainer)
    }

    #[test]
    fn a_lucky_first_batch_after_a_reset_does_not_end_the_fit() {
        // Stuck at 0.5 until a reset at step 50, past min_steps; the fresh weights' first batch
        // is all right by luck, then they get 0.6.
        let end = scripted_fit(300, 0.0, 0.5, &[1.0, 0.6]);
        assert!(
            !end.converged && end.steps == 300 && end.accuracy < 0.7,
            "{end:?}"
        );
        assert!(end.resets >= 1, "{end:?}");
    }

    #[test]
    fn the_same_plateau_after_a_reset_ends_the_fit_when_asked() {
        // Stuck at 0.8 whatever the weights (stochastic outcomes): a local minimum, a reset,
        // the same plateau again.
        let on = scripted_fit(3000, 0.02, 0.8, &[0.8]);
        assert!(!on.converged && on.resets == 1, "{on:?}");
        assert!(on.steps < 3000 && on.steps >= 100, "{on:?}");
        // Off (the paper's loop): reset after reset, to the cap.
        let off = scripted_fit(3000, 0.0, 0.8, &[0.8]);
        assert!(
            !off.converged && off.steps == 3000 && off.resets > 1,
            "{off:?}"
        );
        // A different plateau after the reset is not the same one: the loop goes on.
        let end = scripted_fit(300, 0.02, 0.5, &[0.7]);
        assert!(end.resets >= 2 && end.steps < 300, "{end:?}");
    }

    #[test]
    fn fresh_weights_that_are_good_end_the_fit_after_a_horizon_of_batches() {
        // The same reset at step 50; the fresh weights get 0.97 on every batch: the fit ends
        // once the running accuracy has seen ⌈1/(1 − 0.99)⌉ = 100 of their batches.
        let end = scripted_fit(1000, 0.0, 0.5, &[0.97]);
        assert!(end.converged && end.resets == 1, "{end:?}");
        assert_eq!(end.steps, 50 + 100, "{end:?}");
        assert!((end.accuracy - 0.97).abs() < 1e-9, "{end:?}");
    }

    #[test]
    fn the_host_loss_is_bce_with_soft_targets() {
        let (logits, rho) = ([0.0, 2.0, -1.0], [0.5, 1.0, 0.9]);
        let (loss, accuracy) = (
            batch_loss(&logits, &rho),
            batch_accuracy(&logits, &rho, &[0, 1, 2], None),
        );
        let bce = |z: f64, r: f64| -(r * sigmoid(z).ln() + (1.0 - r) * (1.0 - sigmoid(z)).ln());
        let expected = (bce(0.0, 0.5) + bce(2.0, 1.0) + bce(-1.0, 0.9)) / 3.0;
        // The targets are f32, so 0.9 is 0.9 only to f32 precision.
        assert!((loss - expected).abs() < 1e-6, "{loss} vs {expected}");
        // z = 0 means f = 0.5, which is "not > 0.5", agreeing with ρ = 0.5.
        assert!((accuracy - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn only_pairs_their_data_decides_count_toward_the_accuracy() {
        let item = |id, a| Item::new(Identity(id), Attribute(a));
        let x = AbstractState::new([item(1, 0)]);
        let mut stats = TransitionStats::new();
        // Pair 0 succeeds once, pair 1 fails once (deterministic: both count); pair 2 has 2 of
        // 3 (ρ 0.67, 0.27 from ½ in standard errors of 0.27: undecided at z = 2); pair 3 has
        // 18 of 20 (0.4 from ½, standard error 0.067: decided).
        for (attribute, outcomes) in [
            (1, vec![true]),
            (2, vec![false]),
            (3, vec![true, true, false]),
            (4, [vec![true; 18], vec![false; 2]].concat()),
        ] {
            for outcome in outcomes {
                stats.record(
                    &x,
                    &Behaviour::new(item(1, 0), Attribute(attribute)),
                    outcome,
                );
            }
        }
        let decided = decided_pairs(&stats, 2.0, 1e-3).unwrap();
        assert_eq!(decided, [true, true, false, true]);
        assert_eq!(decided_pairs(&stats, 0.0, 1e-3), None);
        // Logits right on pairs 0 and 3, wrong on 1 and 2; batch order 2, 3, 0, 1.
        let (logits, rho) = ([-1.0, 3.0, 2.0, 1.0], [0.67, 0.9, 1.0, 0.0]);
        let indices = [2, 3, 0, 1];
        assert_eq!(batch_accuracy(&logits, &rho, &indices, None), 0.5);
        let on_decided = batch_accuracy(&logits, &rho, &indices, Some(&decided));
        assert!((on_decided - 2.0 / 3.0).abs() < 1e-12, "{on_decided}");
        // A batch of undecided pairs alone has nothing to get wrong.
        assert_eq!(batch_accuracy(&[-1.0], &[0.67], &[2], Some(&decided)), 1.0);
    }

    #[test]
    fn with_decided_pairs_a_fit_on_coin_flips_ends_at_min_steps() {
        // Every pair is a fair coin seen 4 times (2 of 4): none is decided, so the running
        // accuracy is 1 and the fit ends at min_steps; counting every pair, it runs on.
        let mut stats = TransitionStats::new();
        for (x, b) in random_pairs(5, 40, &[KEY.0, DOOR.0, PLAYER.0], 3) {
            for outcome in [true, false, true, false] {
                stats.record(&x, &b, outcome);
            }
        }
        let fit = |decided_z| {
            let mut m = model(AttentionConfig {
                min_steps: 20,
                max_steps: 400,
                decided_z,
                ..small_config()
            });
            m.fit(&stats, &describe, 3).unwrap()
        };
        let decided = fit(2.0);
        assert!(decided.converged && decided.steps == 20, "{decided:?}");
        let all = fit(0.0);
        assert!(all.steps > 20, "{all:?}");
    }
}
