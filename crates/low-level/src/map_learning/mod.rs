//! Supervised learning of the object-centric map (paper §4.4 and App. "Learning
//! Object-Centric Map"): labelled random-policy transitions ([`collect_map_data`]), the
//! network M_θ(S_{t−1}, A_t, S_t) → X̂_t trained on them by cross-entropy
//! ([`LearnedObjectMap::train`]), its accuracy ([`MapAccuracy`]), and saving and loading.
//!
//! A [`LearnedObjectMap`] is a [`MapPredictor`](mead_abstraction::MapPredictor), so
//! `mead_abstraction::LearnedMap` runs it as any task's object map and MEAD runs on it
//! unchanged.

mod checkpoint;
mod config;
mod data;
mod net;
mod train;

use std::path::PathBuf;

use mead_abstraction::{ConfigError, EnvError, MapInputShape};

pub use checkpoint::{MAP_FILE, MAP_WEIGHTS_FILE};
pub use config::{MapConfig, MapKind};
pub(crate) use data::check_shape;
pub use data::{MapData, MapSample, MapVocab, collect_map_data};
pub use train::{LearnedObjectMap, MapAccuracy, MapCurveRow};

/// Everything that can go wrong collecting data for, training, saving or loading a map.
#[derive(Debug, thiserror::Error)]
pub enum MapLearningError {
    /// A `[map]` value is out of range (the error names the key).
    #[error("invalid map config: {0}")]
    InvalidConfig(#[from] ConfigError),
    /// There is nothing to train on.
    #[error("the map's training data holds no sample")]
    NoData,
    /// An encoding does not have the shape the data claims.
    #[error("an encoding in the map's training data does not have shape {0:?}")]
    DataShape(MapInputShape),
    /// The environment refused a call while collecting data.
    #[error("collecting the map's data: {0}")]
    Env(#[from] EnvError),
    /// A file or folder could not be read or written.
    #[error("cannot {action} `{}`: {source}", path.display())]
    Io {
        /// What was attempted.
        action: &'static str,
        /// The path concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A saved map is not one this version can read.
    #[error("`{}` is not a saved object map of this version: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
