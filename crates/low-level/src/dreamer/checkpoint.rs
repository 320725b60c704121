//! Saving and loading a Dreamer learner: a folder with its description (config, shapes,
//! counters) and the weights of the world model, the actor and the critic.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use serde::{Deserialize, Serialize};

use crate::dreamer::{Dreamer, DreamerConfig, DreamerError};

/// The description file of a saved learner, JSON.
pub const DREAMER_FILE: &str = "dreamer.json";
/// The world model's weights (burnpack).
pub const WORLD_MODEL_FILE: &str = "world_model.bpk";
/// The actor's weights.
pub const ACTOR_FILE: &str = "actor.bpk";
/// The critic's weights.
pub const CRITIC_FILE: &str = "critic.bpk";
const FORMAT: &str = "mead-low-level/dreamer";
const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Saved {
    format: String,
    version: u32,
    config: DreamerConfig,
    obs_dim: usize,
    num_actions: usize,
    train_steps: u64,
    policy_steps: u64,
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> DreamerError {
    let path = path.to_path_buf();
    move |source| DreamerError::Io {
        action,
        path,
        source,
    }
}

fn save_module<M: Module>(module: &M, path: PathBuf) -> Result<(), DreamerError> {
    module
        .clone()
        .save_file(&path)
        .map_err(|e| DreamerError::Weights {
            action: "save",
            path,
            message: e.to_string(),
        })
}

fn load_module<M: Module>(module: &M, path: PathBuf) -> Result<M, DreamerError> {
    module
        .clone()
        .try_load_file(&path)
        .map_err(|e| DreamerError::Weights {
            action: "load",
            path,
            message: e.to_string(),
        })
}

fn read_saved(dir: &Path) -> Result<(Saved, PathBuf), DreamerError> {
    let path = dir.join(DREAMER_FILE);
    let json = fs::read_to_string(&path).map_err(io("read", &path))?;
    let saved: Saved = serde_json::from_str(&json).map_err(|e| DreamerError::Format {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    if saved.format != FORMAT || saved.version != VERSION {
        return Err(DreamerError::Format {
            reason: format!(
                "expected format `{FORMAT}` version {VERSION}, found `{}` version {}",
                saved.format, saved.version
            ),
            path,
        });
    }
    Ok((saved, path))
}

impl Dreamer {
    /// Saves the weights, the config, the shapes and the counters into the folder `dir`
    /// (created if missing; files of the same names are replaced). Adam's moments, the
    /// replay and the random streams are not saved.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), DreamerError> {
        let dir = dir.as_ref();
        fs::create_dir_all(dir).map_err(io("create the checkpoint folder", dir))?;
        let saved = Saved {
            format: FORMAT.into(),
            version: VERSION,
            config: self.config.clone(),
            obs_dim: self.dims.obs,
            num_actions: self.dims.actions,
            train_steps: self.train_steps(),
            policy_steps: self.policy_steps(),
        };
        let path = dir.join(DREAMER_FILE);
        let json = serde_json::to_string_pretty(&saved).expect("plain data serialises");
        fs::write(&path, json).map_err(io("write", &path))?;
        save_module(&self.wm, dir.join(WORLD_MODEL_FILE))?;
        save_module(&self.actor, dir.join(ACTOR_FILE))?;
        save_module(&self.critic, dir.join(CRITIC_FILE))
    }

    /// Loads a learner saved by [`save`](Self::save); its random streams restart from
    /// `seed`, Adam and the replay start empty, the slow critic from the critic.
    pub fn load(dir: impl AsRef<Path>, seed: u64) -> Result<Self, DreamerError> {
        let dir = dir.as_ref();
        let (saved, path) = read_saved(dir)?;
        let mut dreamer = Dreamer::new(saved.config, saved.obs_dim, saved.num_actions, seed)
            .map_err(|e| DreamerError::Format {
                path,
                reason: e.to_string(),
            })?;
        dreamer.wm = load_module(&dreamer.wm, dir.join(WORLD_MODEL_FILE))?;
        dreamer.actor = load_module(&dreamer.actor, dir.join(ACTOR_FILE))?;
        dreamer.critic = load_module(&dreamer.critic, dir.join(CRITIC_FILE))?;
        dreamer.slow = dreamer.critic.valid();
        dreamer.set_counters(saved.train_steps, saved.policy_steps);
        Ok(dreamer)
    }

    /// Takes the world model (encoder, RSSM, decoder, reward and continue heads) of the
    /// learner saved in `dir`, keeping this learner's actor, critic, optimizers and counters:
    /// Dreamer's transfer, as the seed paper ran it. The saved learner must have this one's
    /// observation size, actions and model shape; the error names both.
    pub fn load_world_model(&mut self, dir: impl AsRef<Path>) -> Result<(), DreamerError> {
        let dir = dir.as_ref();
        let (saved, path) = read_saved(dir)?;
        let shape = |c: &DreamerConfig, obs: usize, actions: usize| {
            (c.size, c.stoch, c.classes, c.bins, c.encoder, obs, actions)
        };
        let theirs = shape(&saved.config, saved.obs_dim, saved.num_actions);
        let ours = shape(&self.config, self.dims.obs, self.dims.actions);
        if theirs != ours {
            return Err(DreamerError::Format {
                path,
                reason: format!(
                    "the saved world model is (size, stoch, classes, bins, encoder, obs_dim, actions) = {theirs:?}, this learner's {ours:?}"
                ),
            });
        }
        self.wm = load_module(&self.wm, dir.join(WORLD_MODEL_FILE))?;
        self.weights_changed();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use mead_abstraction::rng::component_rng;

    use super::*;
    use crate::SetAttentionConfig;
    use crate::dreamer::{ActMode, DreamerSize};

    fn config(size: DreamerSize) -> DreamerConfig {
        DreamerConfig {
            size,
            stoch: 4,
            classes: 4,
            bins: 15,
            encoder: SetAttentionConfig {
                slots: 2,
                d_model: 8,
                heads: 2,
                layers: 1,
                ff_dim: 8,
            },
            ..DreamerConfig::default()
        }
    }

    fn actions(dreamer: &Dreamer) -> Vec<usize> {
        let obs = [1.0, 0.5, 1.0, 0.0, 0.0, 0.0];
        let mut filter = dreamer.filter(1);
        let mut rng = component_rng(0, "t");
        (0..5)
            .flat_map(|t| {
                dreamer
                    .act(
                        &mut filter,
                        &obs,
                        &[true; 3],
                        &[t == 0],
                        ActMode::Sample,
                        &mut rng,
                    )
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn a_saved_learner_loads_back_and_a_world_model_of_another_shape_is_refused() {
        let dir = std::env::temp_dir().join(format!("mead-dreamer-ckpt-{}", std::process::id()));
        let a = Dreamer::new(config(DreamerSize::Tiny), 6, 3, 1).unwrap();
        a.save(&dir).unwrap();
        let b = Dreamer::load(&dir, 1).unwrap();
        assert_eq!(actions(&a), actions(&b));
        assert_eq!(b.config(), a.config());
        // Another learner of the same shape takes the world model.
        let mut c = Dreamer::new(config(DreamerSize::Tiny), 6, 3, 2).unwrap();
        c.load_world_model(&dir).unwrap();
        // A different size, or another action count, is refused, naming both shapes.
        let mut d = Dreamer::new(config(DreamerSize::Xs), 6, 3, 2).unwrap();
        let err = d.load_world_model(&dir).unwrap_err().to_string();
        assert!(err.contains("Tiny") && err.contains("Xs"), "{err}");
        let mut e = Dreamer::new(config(DreamerSize::Tiny), 6, 4, 2).unwrap();
        let err = e.load_world_model(&dir).unwrap_err().to_string();
        assert!(err.contains(", 3)") && err.contains(", 4)"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
