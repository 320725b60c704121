//! Fitting: Algorithm 1's inner loop, and the single training step in pair-table form.

use std::sync::OnceLock;
use std::time::Instant;

use burn::optim::GradientsParams;
use burn::tensor::activation::log_sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use mead_abstraction::embedding::attribute_one_hot;
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{Identity, TransitionStats};
use rand_chacha::rand_core::Rng;

use super::{AttentionModel, to_vec};
use crate::dataset::{BatchSampler, TrainingSet};
use crate::init::{init_seeds, random_identity_vector};
use crate::net::{PairBatch, VocabInputs};
use crate::progress::RunningAccuracy;
use crate::{AttentionConfig, FitReport, IdentityEmbeddingKind, WorldModelError};

/// One fit's training data as tensors, plus the batch sampler.
struct Session {
    inputs: VocabInputs,
    data: TrainingSet,
    sampler: BatchSampler,
    /// The whole set as one batch, when it fits in `max_batch` (built once).
    full_batch: Option<(PairBatch, Tensor<1>, Vec<f32>)>,
}

impl AttentionModel {
    /// Fits the model to `stats` from scratch: the inner loop of the paper's Algorithm 1.
    ///
    /// New identities are first added to the vocabulary (their text from `describe`, the
    /// object map's description). Then the weights and the optimizer are reset, and Adam
    /// minimises the mean binary cross-entropy against the soft targets ρ(X, b) on batches of
    /// up to `max_batch` unique (X, b) pairs drawn uniformly (all pairs when there are fewer).
    /// Training runs for at least `min_steps` and until the running accuracy reaches
    /// `target_accuracy`; at a local minimum (see [`AttentionConfig`](crate::AttentionConfig)) the weights are reset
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
        self.reset(init_seeds.next_u64());
        let session = self.session(data, seed);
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
        let mut session = self.session(data, seed);
        let mut running = RunningAccuracy::new(&self.config);
        let mut loss = f64::NAN;
        for _ in 0..steps {
            let (batch_loss, batch_accuracy) = self.step(&mut session);
            loss = batch_loss;
            running.observe(batch_accuracy);
        }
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
        Ok(TrainingSet::from_stats(
            stats,
            &self.vocabulary,
            self.config.rho_epsilon,
        ))
    }

    /// The tensors and sampler of one training run.
    fn session(&self, data: TrainingSet, seed: u64) -> Session {
        let sampler = BatchSampler::new(
            data.len(),
            self.config.max_batch,
            component_rng(seed, "world-model/batches"),
        );
        let full_batch = sampler.is_full_batch().then(|| {
            let indices: Vec<u32> = (0..data.len() as u32).collect();
            self.batch_tensors(&data, &indices)
        });
        Session {
            inputs: self.vocab_inputs(&self.device),
            data,
            sampler,
            full_batch,
        }
    }

    /// The pairs `indices` as a pair-table batch on the training device, with targets.
    fn batch_tensors(
        &self,
        data: &TrainingSet,
        indices: &[u32],
    ) -> (PairBatch, Tensor<1>, Vec<f32>) {
        let (batch, rho) = data.batch(indices, self.vocabulary.len(), &self.device);
        let rho_tensor = Tensor::from_data(TensorData::new(rho.clone(), [rho.len()]), &self.device);
        (batch, rho_tensor, rho)
    }

    /// One Adam step on one batch; returns the batch's (loss, accuracy).
    fn step(&mut self, session: &mut Session) -> (f64, f64) {
        let sampled;
        let (batch, rho, rho_host) = match &session.full_batch {
            Some(full) => full,
            None => {
                let indices = session.sampler.next_batch().to_vec();
                sampled = self.batch_tensors(&session.data, &indices);
                &sampled
            }
        };
        let (s, vs) = self.net.tables(self.net.vocab_features(&session.inputs));
        let z = self.net.pair_logits(s, vs, batch);
        // BCE with logits on soft targets: (1 − ρ)·z − log σ(z).
        let loss = (rho.clone().neg().add_scalar(1.0) * z.clone() - log_sigmoid(z.clone())).mean();
        let logits = to_vec(z);
        let grads = GradientsParams::from_grads(loss.backward(), &self.net);
        self.net = self
            .optimizer
            .step(self.config.learning_rate, self.net.clone(), grads);
        self.inference = OnceLock::new();
        batch_loss_and_accuracy(&logits, rho_host)
    }

    /// The vocabulary rows' inputs as the pair-table forward takes them, on `device`.
    pub(super) fn vocab_inputs(&self, device: &Device) -> VocabInputs {
        let v = &self.vocabulary;
        let (rows, dim, attrs) = (v.len(), v.identity_dim(), v.num_attributes());
        match self.config.identity_embedding {
            IdentityEmbeddingKind::FrozenText => {
                let mut x = Vec::with_capacity(rows * 2 * dim);
                for row in 0..rows {
                    let text = v
                        .text_vector(row / attrs)
                        .expect("frozen-text identities have a vector");
                    x.extend(v.features(row, text));
                }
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
    /// One optimizer step; the batch's (loss, accuracy).
    fn step(&mut self) -> (f64, f64);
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
    fn step(&mut self) -> (f64, f64) {
        self.model.step(&mut self.session)
    }

    fn reset(&mut self) {
        self.model.reset(self.init_seeds.next_u64());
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
    let (mut steps, mut resets, mut loss) = (0, 0, f64::NAN);
    while steps < config.max_steps {
        let (batch_loss, batch_accuracy) = trainer.step();
        steps += 1;
        loss = batch_loss;
        running.observe(batch_accuracy);
        if steps >= config.min_steps && running.reached(target) {
            break;
        }
        if steps < config.max_steps && running.at_local_minimum(target) {
            tracing::debug!(
                steps,
                accuracy = running.value(),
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
        loss,
        accuracy: running.value(),
        converged: steps >= config.min_steps && running.reached(target),
    }
}

/// Mean BCE-with-logits against the soft targets, and the fraction of pairs where
/// (f > 0.5) == (ρ > 0.5).
fn batch_loss_and_accuracy(logits: &[f32], rho: &[f32]) -> (f64, f64) {
    let n = logits.len().max(1) as f64;
    let mut loss = 0.0;
    let mut correct = 0usize;
    for (&z, &r) in logits.iter().zip(rho) {
        let (z, r) = (f64::from(z), f64::from(r));
        // softplus(−z) = −log σ(z), computed stably.
        let softplus = (-z).max(0.0) + (-z.abs()).exp().ln_1p();
        loss += (1.0 - r) * z + softplus;
        correct += usize::from((z > 0.0) == (r > 0.5));
    }
    (loss / n, correct as f64 / n)
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::AttentionConfig;
    use crate::attention::sigmoid;
    use crate::testing::{
        DOOR, IN_INVENTORY, IN_WORLD, KEY, NUM_ATTRIBUTES, PLAYER, USED, describe, rule,
        rule_stats, small_config,
    };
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
        let mut m = model(small_config());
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

    /// Scripted batch accuracies: `before` until the first reset, then `after` (its last
    /// value repeated); counts the resets.
    struct Scripted {
        before: f64,
        after: Vec<f64>,
        resets: usize,
        since_reset: usize,
    }

    impl Trainer for Scripted {
        fn step(&mut self) -> (f64, f64) {
            let accuracy = if self.resets == 0 {
                self.before
            } else {
                self.since_reset += 1;
                let i = (self.since_reset - 1).min(self.after.len() - 1);
                self.after[i]
            };
            (0.0, accuracy)
        }

        fn reset(&mut self) {
            self.resets += 1;
            self.since_reset = 0;
        }
    }

    #[test]
    fn a_lucky_first_batch_after_a_reset_does_not_end_the_fit() {
        // Stuck at 0.5 until a reset at step 50, past min_steps; the fresh weights' first batch
        // is all right by luck, then they get 0.6.
        let config = AttentionConfig {
            min_steps: 10,
            max_steps: 300,
            plateau_patience: 50,
            ..AttentionConfig::default()
        };
        let mut trainer = Scripted {
            before: 0.5,
            after: vec![1.0, 0.6],
            resets: 0,
            since_reset: 0,
        };
        let end = fit_loop(&config, &mut trainer);
        assert!(
            !end.converged && end.steps == 300 && end.accuracy < 0.7,
            "{end:?}"
        );
        assert!(end.resets >= 1, "{end:?}");
    }

    #[test]
    fn fresh_weights_that_are_good_end_the_fit_after_a_horizon_of_batches() {
        // The same reset at step 50; the fresh weights get 0.97 on every batch: the fit ends
        // once the running accuracy has seen ⌈1/(1 − 0.99)⌉ = 100 of their batches.
        let config = AttentionConfig {
            min_steps: 10,
            max_steps: 1000,
            plateau_patience: 50,
            ..AttentionConfig::default()
        };
        let mut trainer = Scripted {
            before: 0.5,
            after: vec![0.97],
            resets: 0,
            since_reset: 0,
        };
        let end = fit_loop(&config, &mut trainer);
        assert!(end.converged && end.resets == 1, "{end:?}");
        assert_eq!(end.steps, 50 + 100, "{end:?}");
        assert!((end.accuracy - 0.97).abs() < 1e-9, "{end:?}");
    }

    #[test]
    fn the_host_loss_is_bce_with_soft_targets() {
        let (loss, accuracy) = batch_loss_and_accuracy(&[0.0, 2.0, -1.0], &[0.5, 1.0, 0.9]);
        let bce = |z: f64, r: f64| -(r * sigmoid(z).ln() + (1.0 - r) * (1.0 - sigmoid(z)).ln());
        let expected = (bce(0.0, 0.5) + bce(2.0, 1.0) + bce(-1.0, 0.9)) / 3.0;
        // The targets are f32, so 0.9 is 0.9 only to f32 precision.
        assert!((loss - expected).abs() < 1e-6, "{loss} vs {expected}");
        // z = 0 means f = 0.5, which is "not > 0.5", agreeing with ρ = 0.5.
        assert!((accuracy - 2.0 / 3.0).abs() < 1e-12);
    }
}
