//! [`MapConfig`]: where the object map comes from, and how a learned one is trained (paper
//! App. "Learning Object-Centric Map"); the `[map]` section of an experiment file.

use std::path::PathBuf;

use mead_abstraction::config::{check_count, check_positive};
use mead_abstraction::{ConfigError, DataPolicy};
use serde::{Deserialize, Serialize};

/// Where the object map M comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapKind {
    /// The environment family's hand-crafted map (the default).
    #[default]
    HandCrafted,
    /// A network M_θ(S_{t−1}, A_t, S_t) → X̂_t trained by supervised learning on transitions
    /// of a random policy labelled by the hand-crafted map, before MEAD starts.
    Learned,
}

/// The map's settings; every field but `kind` applies to a learned map.
///
/// `Default` is the paper's where it says and we can afford it (100k transitions, Adam) and
/// this project's choice elsewhere (see each field).
/// Read from TOML or JSON, missing keys take the defaults and unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapConfig {
    /// The hand-crafted or a learned map.
    pub kind: MapKind,
    /// A map trained by an earlier run (the folder it was saved in); absent trains one in
    /// the run folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// The task whose random-policy transitions train the map; absent is the run's own task
    /// (the paper trains on Freeze-Horn).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub data_task: Option<String>,
    /// How the data is collected: uniformly random behaviours run by the scripted policies
    /// (`"random_behaviours"`, the default) or uniformly random primitive actions
    /// (`"random_actions"`).
    pub policy: DataPolicy,
    /// Labelled samples collected (100 000); each episode's first observation is one of them.
    pub transitions: usize,
    /// The share of them trained on (1): the first samples, in collection order.
    pub data_fraction: f64,
    /// Further samples, from other episodes, that measure the map's accuracy (10 000).
    pub test_transitions: usize,
    /// Adam steps (2 000).
    pub steps: usize,
    /// Samples per step (512; the paper's 4 096 under-fits within a CPU budget, see
    /// `docs/object-map-learning.md`).
    pub batch_size: usize,
    /// Adam's learning rate (1e-3; the paper's is 3e-4, at batch 4 096).
    pub learning_rate: f64,
    /// Item slots the map predicts (32): a state with more items loses its last ones.
    pub slots: usize,
    /// Width of the glyph and action embeddings (8).
    pub embed_dim: usize,
    /// Channels of the three 3 × 3 convolutions (16, 32, 32; the last two of stride 2).
    pub channels: [usize; 3],
    /// Width of the hidden layers (128).
    pub hidden: usize,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            kind: MapKind::HandCrafted,
            path: None,
            data_task: None,
            policy: DataPolicy::RandomBehaviours,
            transitions: 100_000,
            data_fraction: 1.0,
            test_transitions: 10_000,
            steps: 2000,
            batch_size: 512,
            learning_rate: 1e-3,
            slots: 32,
            embed_dim: 8,
            channels: [16, 32, 32],
            hidden: 128,
        }
    }
}

impl MapConfig {
    /// Checks every field's range; the error names the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("transitions", self.transitions as u64, 1, 100_000_000)?;
        if !(self.data_fraction > 0.0 && self.data_fraction <= 1.0) {
            return Err(ConfigError::new(
                "data_fraction",
                format!("must be a number in (0, 1], got {}", self.data_fraction),
            ));
        }
        check_count(
            "test_transitions",
            self.test_transitions as u64,
            1,
            100_000_000,
        )?;
        check_count("steps", self.steps as u64, 1, 10_000_000)?;
        check_count("batch_size", self.batch_size as u64, 1, 1 << 20)?;
        check_positive("learning_rate", self.learning_rate, 1.0)?;
        check_count("slots", self.slots as u64, 1, 256)?;
        check_count("embed_dim", self.embed_dim as u64, 1, 1024)?;
        for (i, &c) in self.channels.iter().enumerate() {
            check_count(&format!("channels[{i}]"), c as u64, 1, 1024)?;
        }
        check_count("hidden", self.hidden as u64, 1, 8192)?;
        if self.kind == MapKind::HandCrafted && self.path.is_some() {
            return Err(ConfigError::new(
                "path",
                "names a learned map, but `kind` is \"hand_crafted\"",
            ));
        }
        Ok(())
    }

    /// Whether every field is the default (the section is then left out of a written
    /// config).
    pub fn is_default(&self) -> bool {
        self == &Self::default()
    }

    /// The samples trained on: `data_fraction` of `transitions`, at least one.
    pub fn train_samples(&self) -> usize {
        ((self.transitions as f64 * self.data_fraction).round() as usize).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_are_named() {
        MapConfig::default().validate().unwrap();
        let d = MapConfig::default;
        for (config, key) in [
            (
                MapConfig {
                    data_fraction: 0.0,
                    ..d()
                },
                "data_fraction",
            ),
            (MapConfig { steps: 0, ..d() }, "steps"),
            (
                MapConfig {
                    channels: [16, 0, 32],
                    ..d()
                },
                "channels[1]",
            ),
            (
                MapConfig {
                    path: Some("m".into()),
                    ..d()
                },
                "path",
            ),
        ] {
            let err = config.validate().unwrap_err().to_string();
            assert!(err.contains(key), "{key}: {err}");
        }
        assert_eq!(
            MapConfig {
                data_fraction: 0.25,
                ..d()
            }
            .train_samples(),
            25_000
        );
    }
}
