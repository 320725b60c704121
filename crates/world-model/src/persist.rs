//! Saving and loading a fitted attention model: a folder with the description and the weights.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::module::Module;
use mead_abstraction::IdentityEmbedder;
use serde::{Deserialize, Serialize};

use crate::{AttentionConfig, AttentionModel, IdentityEmbeddingKind, Vocabulary, WorldModelError};

/// The description file of a saved model: config, vocabulary and seeds, as JSON.
pub const MODEL_FILE: &str = "model.json";
/// The weights file of a saved model, in burn's burnpack format.
pub const WEIGHTS_FILE: &str = "weights.bpk";
/// The format tag written into [`MODEL_FILE`].
const FORMAT: &str = "mead-world-model/attention";
/// The format version written into [`MODEL_FILE`].
const VERSION: u32 = 1;

/// The contents of [`MODEL_FILE`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedModel {
    format: String,
    version: u32,
    config: AttentionConfig,
    init_seed: u64,
    vocabulary: Vocabulary,
}

impl AttentionModel {
    /// Saves the weights, vocabulary and config into the folder `dir` (created if missing):
    /// [`MODEL_FILE`] and [`WEIGHTS_FILE`]. Existing files of those names are replaced.
    /// The optimizer state is not saved: every fit starts by resetting it.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), WorldModelError> {
        let dir = dir.as_ref();
        fs::create_dir_all(dir).map_err(|source| WorldModelError::Io {
            action: "create the model folder",
            path: dir.to_path_buf(),
            source,
        })?;
        let saved = SavedModel {
            format: FORMAT.to_owned(),
            version: VERSION,
            config: self.config().clone(),
            init_seed: self.init_seed(),
            vocabulary: self.vocabulary().clone(),
        };
        let model_path = dir.join(MODEL_FILE);
        let json = serde_json::to_string(&saved).map_err(|source| WorldModelError::Json {
            path: model_path.clone(),
            source,
        })?;
        fs::write(&model_path, json).map_err(|source| WorldModelError::Io {
            action: "write",
            path: model_path,
            source,
        })?;
        let weights_path = dir.join(WEIGHTS_FILE);
        self.net()
            .clone()
            .save_file(&weights_path)
            .map_err(|e| WorldModelError::Weights {
                action: "save",
                path: weights_path,
                message: e.to_string(),
            })
    }

    /// Loads a model saved by [`save`](Self::save) from the folder `dir`. `embedder` embeds
    /// identities met later; for frozen text embeddings it must have the saved `identity_dim`
    /// (and should be the embedder the model was fitted with).
    pub fn load(
        dir: impl AsRef<Path>,
        embedder: Arc<dyn IdentityEmbedder>,
    ) -> Result<Self, WorldModelError> {
        let dir = dir.as_ref();
        let model_path = dir.join(MODEL_FILE);
        let json = fs::read_to_string(&model_path).map_err(|source| WorldModelError::Io {
            action: "read",
            path: model_path.clone(),
            source,
        })?;
        let saved: SavedModel =
            serde_json::from_str(&json).map_err(|source| WorldModelError::Json {
                path: model_path.clone(),
                source,
            })?;
        check(&saved, &model_path)?;
        let SavedModel {
            config,
            init_seed,
            vocabulary,
            ..
        } = saved;
        AttentionModel::check_parts(&config, vocabulary.num_attributes(), &*embedder)
            .map_err(|e| format_error(&model_path, e.to_string()))?;
        let mut model = AttentionModel::assemble(config, embedder, vocabulary, init_seed);
        let weights_path = dir.join(WEIGHTS_FILE);
        let net = model
            .net()
            .clone()
            .try_load_file(&weights_path)
            .map_err(|e| WorldModelError::Weights {
                action: "load",
                path: weights_path,
                message: e.to_string(),
            })?;
        model.set_net(net);
        Ok(model)
    }
}

/// Checks the format tag, version and the vocabulary's agreement with the config.
fn check(saved: &SavedModel, path: &Path) -> Result<(), WorldModelError> {
    if saved.format != FORMAT || saved.version != VERSION {
        return Err(format_error(
            path,
            format!(
                "expected format `{FORMAT}` version {VERSION}, found `{}` version {}",
                saved.format, saved.version
            ),
        ));
    }
    let (config, vocab) = (&saved.config, &saved.vocabulary);
    let vectors_ok = vocab.kind() == IdentityEmbeddingKind::TrainableRandom
        || (0..vocab.num_identities()).all(|i| vocab.text_vector(i).is_some());
    if vocab.identity_dim() != config.identity_dim
        || vocab.kind() != config.identity_embedding
        || !vectors_ok
    {
        return Err(format_error(
            path,
            "the vocabulary does not match the config (identity width, embedding kind or vectors)"
                .to_owned(),
        ));
    }
    Ok(())
}

fn format_error(path: &Path, reason: String) -> WorldModelError {
    WorldModelError::Format {
        path: PathBuf::from(path),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{NUM_ATTRIBUTES, describe, rule_stats, small_config};
    use mead_abstraction::HashedTextEmbedder;

    /// A fresh scratch folder, removed on drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir()
                .join(format!("mead-world-model-{name}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            Self(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn embedder() -> Arc<dyn IdentityEmbedder> {
        Arc::new(HashedTextEmbedder::new(16))
    }

    #[test]
    fn a_saved_model_loads_with_identical_predictions() {
        for kind in [
            IdentityEmbeddingKind::FrozenText,
            IdentityEmbeddingKind::TrainableRandom,
        ] {
            let scratch = Scratch::new(&format!("round-trip-{kind:?}"));
            let config = AttentionConfig {
                identity_embedding: kind,
                min_steps: 30,
                max_steps: 30,
                ..small_config()
            };
            let stats = rule_stats();
            let mut model = AttentionModel::new(config, NUM_ATTRIBUTES, embedder()).unwrap();
            model.fit(&stats, &describe, 1).unwrap();
            model.save(&scratch.0).unwrap();
            let mut loaded = AttentionModel::load(&scratch.0, embedder()).unwrap();
            assert_eq!(loaded.config(), model.config());
            assert_eq!(loaded.vocabulary(), model.vocabulary());
            assert_eq!(loaded.init_seed(), model.init_seed());
            let pairs: Vec<_> = stats
                .entries()
                .iter()
                .map(|e| (&e.state, &e.behaviour))
                .collect();
            assert_eq!(
                loaded.logits(&pairs, &describe),
                model.logits(&pairs, &describe)
            );
            let (a, b) = (model.compile(), loaded.compile());
            for (x, beh) in &pairs {
                assert_eq!(a.logits(x, &[**beh]), b.logits(x, &[**beh]));
            }
            // A loaded model trains on.
            let report = loaded.fit(&stats, &describe, 2).unwrap();
            assert_eq!(report.steps, 30);
        }
    }

    #[test]
    fn loading_a_missing_folder_names_the_path() {
        let scratch = Scratch::new("missing");
        let err = AttentionModel::load(&scratch.0, embedder()).unwrap_err();
        assert!(matches!(err, WorldModelError::Io { .. }));
        assert!(err.to_string().contains(MODEL_FILE), "{err}");
    }

    #[test]
    fn a_foreign_or_damaged_save_is_refused_with_its_path() {
        let scratch = Scratch::new("damaged");
        let model = AttentionModel::new(small_config(), NUM_ATTRIBUTES, embedder()).unwrap();
        model.save(&scratch.0).unwrap();
        let model_path = scratch.0.join(MODEL_FILE);
        let json = fs::read_to_string(&model_path).unwrap();
        fs::write(&model_path, json.replace("\"version\":1", "\"version\":9")).unwrap();
        let err = AttentionModel::load(&scratch.0, embedder()).unwrap_err();
        assert!(matches!(err, WorldModelError::Format { .. }), "{err}");
        assert!(err.to_string().contains("version 9"), "{err}");

        fs::write(&model_path, "{ not json").unwrap();
        let err = AttentionModel::load(&scratch.0, embedder()).unwrap_err();
        assert!(matches!(err, WorldModelError::Json { .. }), "{err}");
        assert!(err.to_string().contains(&model_path.display().to_string()));

        fs::write(&model_path, json).unwrap();
        fs::write(scratch.0.join(WEIGHTS_FILE), b"garbage").unwrap();
        let err = AttentionModel::load(&scratch.0, embedder()).unwrap_err();
        assert!(
            matches!(err, WorldModelError::Weights { action: "load", .. }),
            "{err}"
        );
    }

    #[test]
    fn a_save_with_another_embedder_width_is_refused() {
        let scratch = Scratch::new("width");
        let model = AttentionModel::new(small_config(), NUM_ATTRIBUTES, embedder()).unwrap();
        model.save(&scratch.0).unwrap();
        let err =
            AttentionModel::load(&scratch.0, Arc::new(HashedTextEmbedder::new(8))).unwrap_err();
        assert!(matches!(err, WorldModelError::Format { .. }), "{err}");
    }
}
