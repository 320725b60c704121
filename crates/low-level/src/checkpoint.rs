//! Saving and loading a PPO learner: a folder with the description and the weights.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use serde::{Deserialize, Serialize};

use crate::{Ppo, PpoConfig, PpoError};

/// The description file of a saved learner: config and shapes, as JSON.
pub const PPO_FILE: &str = "ppo.json";
/// The weights file of a saved learner (actor and critic), in burn's burnpack format.
pub const PPO_WEIGHTS_FILE: &str = "weights.bpk";
/// The format tag written into [`PPO_FILE`].
const FORMAT: &str = "mead-low-level/ppo";
/// The format version written into [`PPO_FILE`].
const VERSION: u32 = 1;

/// The contents of [`PPO_FILE`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedPpo {
    format: String,
    version: u32,
    config: PpoConfig,
    obs_dim: usize,
    num_actions: usize,
    updates: usize,
    env_steps: u64,
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> PpoError {
    let path = path.to_path_buf();
    move |source| PpoError::Io {
        action,
        path,
        source,
    }
}

impl Ppo {
    /// Saves the network weights, the config and the shapes into the folder `dir` (created if
    /// missing): [`PPO_FILE`] and [`PPO_WEIGHTS_FILE`]. Existing files of those names are
    /// replaced. Adam's moments and the random streams are not saved.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), PpoError> {
        let dir = dir.as_ref();
        fs::create_dir_all(dir).map_err(io("create the checkpoint folder", dir))?;
        let saved = SavedPpo {
            format: FORMAT.to_owned(),
            version: VERSION,
            config: self.config().clone(),
            obs_dim: self.obs_dim(),
            num_actions: self.num_actions(),
            updates: self.updates(),
            env_steps: self.env_steps(),
        };
        let path = dir.join(PPO_FILE);
        let json = serde_json::to_string_pretty(&saved).map_err(|source| PpoError::Json {
            path: path.clone(),
            source,
        })?;
        fs::write(&path, json).map_err(io("write", &path))?;
        let weights = dir.join(PPO_WEIGHTS_FILE);
        self.net()
            .clone()
            .save_file(&weights)
            .map_err(|e| PpoError::Weights {
                action: "save",
                path: weights,
                message: e.to_string(),
            })
    }

    /// Loads a learner saved by [`save`](Self::save) from the folder `dir`. Its random streams
    /// restart from `seed`, and Adam starts with fresh moments; the update and step counters
    /// continue from the saved ones.
    pub fn load(dir: impl AsRef<Path>, seed: u64) -> Result<Self, PpoError> {
        let dir = dir.as_ref();
        let path = dir.join(PPO_FILE);
        let json = fs::read_to_string(&path).map_err(io("read", &path))?;
        let saved: SavedPpo = serde_json::from_str(&json).map_err(|source| PpoError::Json {
            path: path.clone(),
            source,
        })?;
        if saved.format != FORMAT || saved.version != VERSION {
            return Err(format_error(
                &path,
                format!(
                    "expected format `{FORMAT}` version {VERSION}, found `{}` version {}",
                    saved.format, saved.version
                ),
            ));
        }
        let mut ppo = Ppo::new(saved.config, saved.obs_dim, saved.num_actions, seed)
            .map_err(|e| format_error(&path, e.to_string()))?;
        let weights = dir.join(PPO_WEIGHTS_FILE);
        let net = ppo
            .net()
            .clone()
            .try_load_file(&weights)
            .map_err(|e| PpoError::Weights {
                action: "load",
                path: weights,
                message: e.to_string(),
            })?;
        ppo.set_net(net);
        ppo.set_counters(saved.updates, saved.env_steps);
        Ok(ppo)
    }

    /// Takes the network (policy and value) of the learner saved in `dir`, keeping this
    /// learner's config, optimizer and counters: transfer. The saved network must have this
    /// one's observation size and number of actions.
    pub fn load_network(&mut self, dir: impl AsRef<Path>) -> Result<(), PpoError> {
        let saved = Self::load(dir.as_ref(), self.seed())?;
        let (theirs, ours) = (
            (saved.obs_dim(), saved.num_actions()),
            (self.obs_dim(), self.num_actions()),
        );
        if theirs != ours {
            return Err(format_error(
                &dir.as_ref().join(PPO_FILE),
                format!(
                    "its network sees {} inputs and {} actions, this learner's {} and {}",
                    theirs.0, theirs.1, ours.0, ours.1
                ),
            ));
        }
        self.set_net(saved.net().clone());
        Ok(())
    }
}

fn format_error(path: &Path, reason: String) -> PpoError {
    PpoError::Format {
        path: PathBuf::from(path),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probes::ObsActionReward;
    use crate::{PpoConfig, SyncVecEnv};

    /// A fresh scratch folder, removed on drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir =
                std::env::temp_dir().join(format!("mead-low-level-{name}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            Self(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn config() -> PpoConfig {
        PpoConfig {
            n_steps: 8,
            hidden_sizes: vec![16],
            ..PpoConfig::default()
        }
    }

    #[test]
    fn a_loaded_learner_gives_identical_action_probabilities_and_values() {
        let scratch = Scratch::new("round-trip");
        let mut ppo = Ppo::new(config(), 1, 2, 3).unwrap();
        let mut env = SyncVecEnv::from_fn(4, 1, |_| ObsActionReward::default());
        ppo.train(&mut env, 64, |_| {}).unwrap();
        ppo.save(&scratch.0).unwrap();
        let loaded = Ppo::load(&scratch.0, 99).unwrap();
        assert_eq!(loaded.config(), ppo.config());
        assert_eq!((loaded.updates(), loaded.env_steps()), (2, 64));
        let obs = [1.0f32, -1.0, 0.5];
        let masks = [true, true, true, true, false, true];
        assert_eq!(
            loaded.evaluate(&obs, &masks).unwrap(),
            ppo.evaluate(&obs, &masks).unwrap()
        );
        // An untrained learner differs, so the comparison above is not trivial.
        let fresh = Ppo::new(config(), 1, 2, 3).unwrap();
        assert_ne!(
            fresh.evaluate(&obs, &masks).unwrap(),
            ppo.evaluate(&obs, &masks).unwrap()
        );
    }

    #[test]
    fn a_transferred_network_acts_as_the_saved_one_and_keeps_its_own_counters() {
        let scratch = Scratch::new("transfer");
        let mut ppo = Ppo::new(config(), 1, 2, 3).unwrap();
        let mut env = SyncVecEnv::from_fn(4, 1, |_| ObsActionReward::default());
        ppo.train(&mut env, 64, |_| {}).unwrap();
        ppo.save(&scratch.0).unwrap();
        let mut fresh = Ppo::new(config(), 1, 2, 5).unwrap();
        fresh.load_network(&scratch.0).unwrap();
        let obs = [1.0f32, -1.0, 0.5];
        let masks = [true, true, true, true, false, true];
        assert_eq!(
            fresh.evaluate(&obs, &masks).unwrap(),
            ppo.evaluate(&obs, &masks).unwrap()
        );
        assert_eq!((fresh.updates(), fresh.env_steps()), (0, 0));
        let mut other = Ppo::new(config(), 2, 2, 5).unwrap();
        let err = other.load_network(&scratch.0).unwrap_err().to_string();
        assert!(
            err.contains("1 inputs") && err.contains("learner's 2"),
            "{err}"
        );
    }

    #[test]
    fn a_foreign_or_damaged_checkpoint_is_refused_with_its_path() {
        let scratch = Scratch::new("damaged");
        let err = Ppo::load(&scratch.0, 0).unwrap_err();
        assert!(matches!(err, PpoError::Io { .. }), "{err}");
        assert!(err.to_string().contains(PPO_FILE), "{err}");

        Ppo::new(config(), 1, 2, 3)
            .unwrap()
            .save(&scratch.0)
            .unwrap();
        let path = scratch.0.join(PPO_FILE);
        let json = fs::read_to_string(&path).unwrap();
        fs::write(&path, json.replace("\"version\": 1", "\"version\": 7")).unwrap();
        let err = Ppo::load(&scratch.0, 0).unwrap_err();
        assert!(err.to_string().contains("version 7"), "{err}");

        fs::write(&path, "{ not json").unwrap();
        let err = Ppo::load(&scratch.0, 0).unwrap_err();
        assert!(matches!(err, PpoError::Json { .. }), "{err}");

        fs::write(&path, json).unwrap();
        fs::write(scratch.0.join(PPO_WEIGHTS_FILE), b"garbage").unwrap();
        let err = Ppo::load(&scratch.0, 0).unwrap_err();
        assert!(
            matches!(err, PpoError::Weights { action: "load", .. }),
            "{err}"
        );
    }
}
