//! Saving and loading a learned object map: a folder with its description (format, version,
//! the task it was trained on, config, shapes, vocabularies) and its weights.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::map_learning::net::{MapDims, MapNet};
use crate::map_learning::{LearnedObjectMap, MapConfig, MapLearningError, MapVocab};
use mead_abstraction::MapInputShape;
use mead_abstraction::rng::component_rng;

/// The description file of a saved map, JSON.
pub const MAP_FILE: &str = "object_map.json";
/// The weights file of a saved map (burnpack).
pub const MAP_WEIGHTS_FILE: &str = "object_map.bpk";
const FORMAT: &str = "mead-low-level/object-map";
const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Saved {
    format: String,
    version: u32,
    task: String,
    config: MapConfig,
    shape: MapInputShape,
    num_actions: usize,
    vocab: MapVocab,
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> MapLearningError {
    let path = path.to_path_buf();
    move |source| MapLearningError::Io {
        action,
        path,
        source,
    }
}

fn format_error(path: &Path, reason: impl Into<String>) -> MapLearningError {
    MapLearningError::Format {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl LearnedObjectMap {
    /// Saves the map into the folder `dir` (created if missing; files of the same names are
    /// replaced), naming `task`, the task whose data trained it.
    pub fn save(&self, dir: impl AsRef<Path>, task: &str) -> Result<(), MapLearningError> {
        let dir = dir.as_ref();
        fs::create_dir_all(dir).map_err(io("create the map folder", dir))?;
        let weights = dir.join(MAP_WEIGHTS_FILE);
        self.net
            .clone()
            .save_file(&weights)
            .map_err(|e| format_error(&weights, format!("cannot save the weights: {e}")))?;
        let saved = Saved {
            format: FORMAT.into(),
            version: VERSION,
            task: task.into(),
            config: self.config.clone(),
            shape: self.dims.shape,
            num_actions: self.dims.actions - 1,
            vocab: self.vocab.clone(),
        };
        let path = dir.join(MAP_FILE);
        let json = serde_json::to_string_pretty(&saved).expect("plain data serialises");
        // The description last: with it written, the map is complete.
        fs::write(&path, json).map_err(io("write", &path))
    }

    /// Loads a map saved by [`save`](Self::save), with the task it was trained on. A file
    /// of another format or version, or weights that do not fit the description, are
    /// refused naming the file.
    pub fn load(dir: impl AsRef<Path>) -> Result<(Self, String), MapLearningError> {
        let dir = dir.as_ref();
        let path: PathBuf = dir.join(MAP_FILE);
        let json = fs::read_to_string(&path).map_err(io("read", &path))?;
        let saved: Saved =
            serde_json::from_str(&json).map_err(|e| format_error(&path, e.to_string()))?;
        if saved.format != FORMAT || saved.version != VERSION {
            return Err(format_error(
                &path,
                format!(
                    "expected format `{FORMAT}` version {VERSION}, found `{}` version {}",
                    saved.format, saved.version
                ),
            ));
        }
        saved
            .config
            .validate()
            .map_err(|e| format_error(&path, e.to_string()))?;
        let dims = MapDims::new(
            saved.shape,
            &saved.vocab,
            saved.num_actions,
            saved.config.slots,
        );
        let device = Device::flex();
        let mut rng = component_rng(0, "low-level/map/load");
        let blank = MapNet::init(&saved.config, &dims, &mut rng, &device);
        let weights = dir.join(MAP_WEIGHTS_FILE);
        let net = blank
            .try_load_file(&weights)
            .map_err(|e| format_error(&weights, format!("weights do not load: {e}")))?;
        let map = Self {
            config: saved.config,
            vocab: saved.vocab,
            dims,
            net,
            device,
        };
        Ok((map, saved.task))
    }
}
