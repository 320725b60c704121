//! Training the map network by cross-entropy on the hand-crafted map's labels with Adam
//! (paper App. "Learning Object-Centric Map"; the batch and learning rate are
//! [`MapConfig`]'s), its accuracy on held-out samples, and the trained map as a
//! [`MapPredictor`].

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Int, Tensor, TensorData};
use mead_abstraction::rng::component_rng;
use mead_abstraction::{
    AbstractState, Attribute, EncodedObs, Identity, Item, MapInputShape, MapPredictor,
};

use crate::dreamer::argmax;
use crate::dreamer::dist::read;
use crate::map_learning::net::{MapBatch, MapDims, MapNet};
use crate::map_learning::{MapConfig, MapData, MapLearningError, MapVocab, check_shape};
use crate::update::shuffle;

/// A trained object map: the network, its vocabularies and shapes.
#[derive(Debug)]
pub struct LearnedObjectMap {
    pub(crate) config: MapConfig,
    pub(crate) vocab: MapVocab,
    pub(crate) dims: MapDims,
    pub(crate) net: MapNet,
    pub(crate) device: Device,
}

/// One optimizer step of a map's training.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapCurveRow {
    /// The step, from 1.
    pub step: usize,
    /// The batch's cross-entropy (identities plus attributes, per slot).
    pub loss: f64,
}

/// How well a map reads a set of samples.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapAccuracy {
    /// Samples read.
    pub samples: usize,
    /// Items of the labels (the slots compared).
    pub items: usize,
    /// Share of label items whose slot has the right identity.
    pub identity: f64,
    /// Share of label items whose slot has the right attribute.
    pub attribute: f64,
    /// Share of samples whose whole abstract state is right.
    pub exact: f64,
    /// Per attribute a (index a): label items with attribute a, and of those the ones whose
    /// slot has the right identity and attribute.
    pub per_attribute: Vec<[usize; 2]>,
}

/// One sample as the network reads it: the observation before, the action (`None`: an
/// episode's first observation), the observation after.
type Reading<'a> = (&'a EncodedObs, Option<usize>, &'a EncodedObs);

/// The readings of `rows` of `data`.
fn readings<'a>(data: &'a MapData, rows: &[usize]) -> Vec<Reading<'a>> {
    rows.iter()
        .map(|&r| {
            let s = data.samples[r];
            (&data.obs[s.before], s.action, &data.obs[s.after])
        })
        .collect()
}

/// The samples of one batch, as the network's tensors.
fn batch(samples: &[Reading<'_>], vocab: &MapVocab, dims: &MapDims, device: &Device) -> MapBatch {
    let b = samples.len();
    let shape = dims.shape;
    let cells = shape.rows * shape.cols;
    let mut grids = vec![0i64; 2 * b * cells];
    let mut tokens = Vec::with_capacity(b * 2 * shape.tokens);
    let width = 2 * (shape.features + 2 * dims.inputs);
    let mut features = Vec::with_capacity(b * width);
    let mut actions = Vec::with_capacity(b);
    for (j, &(before, action, after)) in samples.iter().enumerate() {
        for (frame, obs) in [before, after].into_iter().enumerate() {
            let at = (frame * b + j) * cells;
            for (g, &c) in grids[at..at + cells].iter_mut().zip(&obs.grid) {
                *g = vocab.input_row(c);
            }
        }
        for obs in [before, after] {
            tokens.extend(obs.tokens.iter().map(|&t| vocab.input_row(t)));
        }
        for obs in [before, after] {
            features.extend_from_slice(&obs.features);
        }
        for obs in [before, after] {
            // Which categories the grid shows, then which the grid or the tokens show.
            let at = features.len();
            features.resize(at + 2 * dims.inputs, 0.0);
            for &c in &obs.grid {
                let row = vocab.input_row(c) as usize;
                features[at + row] = 1.0;
                features[at + dims.inputs + row] = 1.0;
            }
            for &t in &obs.tokens {
                features[at + dims.inputs + vocab.input_row(t) as usize] = 1.0;
            }
        }
        actions.push(action.map_or(dims.actions - 1, |a| a.min(dims.actions - 2)) as i64);
    }
    let int = |v: Vec<i64>| {
        let n = v.len();
        Tensor::<1, Int>::from_data(TensorData::new(v, [n]), device)
    };
    MapBatch {
        grids: int(grids),
        tokens: int(tokens),
        features: Tensor::from_data(TensorData::new(features, [b, width]), device),
        actions: int(actions),
        size: b,
    }
}

/// The slot classes of a label: its items in canonical order, then empty slots.
fn slot_classes(label: &AbstractState, vocab: &MapVocab, slots: usize) -> Vec<(usize, usize)> {
    let mut classes: Vec<(usize, usize)> = label
        .items()
        .iter()
        .take(slots)
        .map(|i| (vocab.identity_class(i.identity), i.attribute.0 as usize + 1))
        .collect();
    classes.resize(slots, (0, 0));
    classes
}

/// One-hot targets of a batch's labels, `[B, slots, classes]` for identities and attributes.
fn targets(
    data: &MapData,
    rows: &[usize],
    vocab: &MapVocab,
    dims: &MapDims,
    device: &Device,
) -> (Tensor<3>, Tensor<3>) {
    let (b, n) = (rows.len(), dims.slots);
    let mut id = vec![0.0f32; b * n * dims.identities];
    let mut at = vec![0.0f32; b * n * dims.attributes];
    for (j, &r) in rows.iter().enumerate() {
        let label = data.label(&data.samples[r]);
        for (slot, (i, a)) in slot_classes(label, vocab, n).into_iter().enumerate() {
            id[(j * n + slot) * dims.identities + i] = 1.0;
            at[(j * n + slot) * dims.attributes + a.min(dims.attributes - 1)] = 1.0;
        }
    }
    (
        Tensor::from_data(TensorData::new(id, [b, n, dims.identities]), device),
        Tensor::from_data(TensorData::new(at, [b, n, dims.attributes]), device),
    )
}

/// The argmax of each row of `width` values (of its values after the first, with
/// `skip_first`).
fn argmaxes(values: &[f32], width: usize, skip_first: bool) -> Vec<usize> {
    let from = usize::from(skip_first);
    values
        .chunks(width)
        .map(|row| from + argmax(&row[from..]))
        .collect()
}

impl LearnedObjectMap {
    /// Trains a map on `data` (encodings of `shape`, over `num_actions` actions and
    /// `attributes` attributes), seeded by `seed`; `on_step` sees every step's loss.
    pub fn train(
        config: &MapConfig,
        data: &MapData,
        shape: MapInputShape,
        num_actions: usize,
        attributes: usize,
        seed: u64,
        mut on_step: impl FnMut(&MapCurveRow),
    ) -> Result<(Self, Vec<MapCurveRow>), MapLearningError> {
        config.validate()?;
        if data.samples.is_empty() {
            return Err(MapLearningError::NoData);
        }
        if !check_shape(data, shape) {
            return Err(MapLearningError::DataShape(shape));
        }
        let vocab = MapVocab::of(data, attributes);
        let dims = MapDims::new(shape, &vocab, num_actions, config.slots);
        let device = Device::flex().autodiff();
        let mut init = component_rng(seed, "low-level/map/init");
        let mut net = MapNet::init(config, &dims, &mut init, &device);
        let mut optimizer = AdamConfig::new().with_epsilon(1e-8).init();
        let mut rng = component_rng(seed, "low-level/map/batches");
        let n = data.samples.len();
        let size = config.batch_size.min(n);
        let mut order: Vec<usize> = (0..n).collect();
        let mut cursor = n;
        let mut curve = Vec::with_capacity(config.steps);
        for step in 1..=config.steps {
            if cursor + size > n {
                // A fresh shuffle each pass over the data.
                shuffle(&mut order, &mut rng);
                cursor = 0;
            }
            let rows = &order[cursor..cursor + size];
            cursor += size;
            let (id_target, attr_target) = targets(data, rows, &vocab, &dims, &device);
            let (id_logits, attr_logits) =
                net.forward(batch(&readings(data, rows), &vocab, &dims, &device), &dims);
            let per_slot = (size * config.slots) as f64;
            let loss = (log_softmax(id_logits, 2) * id_target).sum().neg()
                + (log_softmax(attr_logits, 2) * attr_target).sum().neg();
            let loss = loss.div_scalar(per_slot);
            let row = MapCurveRow {
                step,
                loss: f64::from(read(loss.clone().detach())[0]),
            };
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optimizer.step(config.learning_rate, net, grads);
            on_step(&row);
            curve.push(row);
        }
        let map = Self {
            config: config.clone(),
            vocab,
            dims,
            net: net.valid(),
            device: Device::flex(),
        };
        Ok((map, curve))
    }

    /// The predicted states of `samples`.
    fn predict_all(&self, samples: &[Reading<'_>]) -> Vec<AbstractState> {
        let (id, attr) = self.net.forward(
            batch(samples, &self.vocab, &self.dims, &self.device),
            &self.dims,
        );
        let ids = argmaxes(&read(id), self.dims.identities, false);
        let attrs = argmaxes(&read(attr), self.dims.attributes, true);
        ids.chunks(self.dims.slots)
            .zip(attrs.chunks(self.dims.slots))
            .map(|(ids, attrs)| {
                ids.iter()
                    .zip(attrs)
                    .filter(|&(&i, _)| i > 0)
                    .map(|(&i, &a)| {
                        Item::new(
                            Identity(self.vocab.identities[i - 1]),
                            Attribute((a - 1) as u8),
                        )
                    })
                    .collect()
            })
            .collect()
    }

    /// The map's accuracy on every sample of `data`.
    pub fn accuracy(&self, data: &MapData) -> MapAccuracy {
        let mut acc = MapAccuracy {
            per_attribute: vec![[0, 0]; self.vocab.attributes],
            ..MapAccuracy::default()
        };
        let (mut id_right, mut attr_right, mut exact) = (0usize, 0usize, 0usize);
        let all: Vec<usize> = (0..data.samples.len()).collect();
        for rows in all.chunks(1024) {
            let predictions = self.predict_all(&readings(data, rows));
            for (&r, predicted) in rows.iter().zip(predictions) {
                let label = data.label(&data.samples[r]);
                exact += usize::from(&predicted == label);
                for (slot, truth) in label.items().iter().enumerate() {
                    acc.items += 1;
                    let a = (truth.attribute.0 as usize).min(self.vocab.attributes - 1);
                    acc.per_attribute[a][0] += 1;
                    if let Some(p) = predicted.items().get(slot) {
                        id_right += usize::from(p.identity == truth.identity);
                        attr_right += usize::from(p.attribute == truth.attribute);
                        acc.per_attribute[a][1] += usize::from(p == truth);
                    }
                }
            }
        }
        acc.samples = data.samples.len();
        let share = |k: usize, of: usize| k as f64 / of.max(1) as f64;
        acc.identity = share(id_right, acc.items);
        acc.attribute = share(attr_right, acc.items);
        acc.exact = share(exact, acc.samples);
        acc
    }

    /// The config it was trained with.
    pub fn config(&self) -> &MapConfig {
        &self.config
    }

    /// Its vocabularies.
    pub fn vocab(&self) -> &MapVocab {
        &self.vocab
    }
}

impl MapPredictor for LearnedObjectMap {
    fn shape(&self) -> MapInputShape {
        self.dims.shape
    }

    fn num_actions(&self) -> usize {
        self.dims.actions - 1
    }

    fn predict(
        &self,
        before: &EncodedObs,
        action: Option<usize>,
        after: &EncodedObs,
    ) -> AbstractState {
        self.predict_all(&[(before, action, after)]).remove(0)
    }
}
