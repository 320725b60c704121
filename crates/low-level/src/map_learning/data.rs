//! The learned map's training data: labelled transitions of a uniform random policy, and
//! the vocabularies read from them.

use std::collections::BTreeSet;

use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{
    ABSENT_TOKEN, AbstractState, EncodedObs, Identity, MapInputShape, MapLearningEnv,
};
use rand_chacha::rand_core::Rng;

use crate::map_learning::MapLearningError;

/// One training sample: the observation before, the action (`None`: an episode's first
/// observation, then `before == after`), the observation after; the label is the
/// hand-crafted map's state of `after`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapSample {
    /// Index of the observation before, into [`MapData::obs`].
    pub before: usize,
    /// The primitive action.
    pub action: Option<usize>,
    /// Index of the observation after.
    pub after: usize,
}

/// Labelled transitions: every observation once, with its label, and the samples over them.
#[derive(Clone, Debug, Default)]
pub struct MapData {
    /// The encodings, in collection order.
    pub obs: Vec<EncodedObs>,
    /// The hand-crafted map's state of each observation.
    pub labels: Vec<AbstractState>,
    /// The samples, in collection order.
    pub samples: Vec<MapSample>,
}

impl MapData {
    /// The first `n` samples (and everything they read).
    pub fn head(&self, n: usize) -> MapData {
        let samples = self.samples[..n.min(self.samples.len())].to_vec();
        let last = samples.iter().map(|s| s.after + 1).max().unwrap_or(0);
        MapData {
            obs: self.obs[..last].to_vec(),
            labels: self.labels[..last].to_vec(),
            samples,
        }
    }

    /// The label of a sample.
    pub fn label(&self, sample: &MapSample) -> &AbstractState {
        &self.labels[sample.after]
    }
}

/// Collects `samples` labelled samples from `env` under its data policy: episodes from seeds
/// drawn from the stream of `seed` (which also drives the policy), each episode's first
/// observation one sample and every primitive step one more.
pub fn collect_map_data(
    env: &mut dyn MapLearningEnv,
    samples: usize,
    seed: u64,
) -> Result<MapData, MapLearningError> {
    let mut rng: ComponentRng = component_rng(seed, "low-level/map-data");
    let mut data = MapData::default();
    let mut done = true;
    while data.samples.len() < samples {
        let before = data.obs.len().saturating_sub(1);
        let action = if done {
            env.reset(rng.next_u64())?;
            None
        } else {
            let a = env.act(&mut rng);
            done = env.step(a)?;
            Some(a)
        };
        if action.is_none() {
            done = false;
        }
        data.obs.push(env.encoded().clone());
        data.labels.push(env.label().clone());
        let after = data.obs.len() - 1;
        data.samples.push(MapSample {
            before: if action.is_some() { before } else { after },
            action,
            after,
        });
    }
    Ok(data)
}

/// The categories a map is trained with: input categories (glyphs) to embedding rows, and
/// the identities its slots can name.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MapVocab {
    /// The input categories seen in training, sorted; row `i + 1` embeds `inputs[i]`, row 0
    /// every other category and an empty token.
    pub inputs: Vec<u32>,
    /// The identities seen in training labels, sorted; slot class `i + 1` is `identities[i]`,
    /// class 0 an empty slot.
    pub identities: Vec<u32>,
    /// The number of attributes; attribute class `a + 1` is `Attribute(a)`, class 0 an
    /// empty slot's.
    pub attributes: usize,
}

impl MapVocab {
    /// The vocabularies of `data`, over `attributes` attributes.
    pub fn of(data: &MapData, attributes: usize) -> Self {
        let mut inputs = BTreeSet::new();
        for obs in &data.obs {
            inputs.extend(obs.grid.iter().chain(&obs.tokens).copied());
        }
        inputs.remove(&ABSENT_TOKEN);
        let identities: BTreeSet<u32> = data
            .labels
            .iter()
            .flat_map(|s| s.items().iter().map(|i| i.identity.0))
            .collect();
        Self {
            inputs: inputs.into_iter().collect(),
            identities: identities.into_iter().collect(),
            attributes,
        }
    }

    /// The embedding row of an input category.
    pub fn input_row(&self, category: u32) -> i64 {
        self.inputs
            .binary_search(&category)
            .map_or(0, |i| i as i64 + 1)
    }

    /// The slot class of an identity (0 if unseen).
    pub fn identity_class(&self, identity: Identity) -> usize {
        self.identities
            .binary_search(&identity.0)
            .map_or(0, |i| i + 1)
    }

    /// Identity classes, the empty slot's included.
    pub fn identity_classes(&self) -> usize {
        self.identities.len() + 1
    }

    /// Attribute classes, the empty slot's included.
    pub fn attribute_classes(&self) -> usize {
        self.attributes + 1
    }
}

/// Checks that every encoding has `shape` (what a map network needs).
pub(crate) fn check_shape(data: &MapData, shape: MapInputShape) -> bool {
    data.obs.iter().all(|o| {
        o.grid.len() == shape.rows * shape.cols
            && o.tokens.len() == shape.tokens
            && o.features.len() == shape.features
    })
}
