//! [`EnvConfig`]: the environment settings of an experiment (the `[env]` section): the real
//! game's bridge, the behaviours' reach, and the files of a crafting world of your own.

use std::path::PathBuf;
use std::time::Duration;

use mead_abstraction::ConfigError;
use mead_abstraction::config::check_positive;
use serde::{Deserialize, Serialize};

use crate::minihack::nle::NleConfig;

/// The environment settings; `Default` is the project's (every field says its default).
/// Read from TOML or JSON, missing keys take the defaults and unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// The Python with `nle` and `minihack` for the `minihack-real/...` tasks; absent finds
    /// one ($MEAD_PYTHON, else the project's `.venv-minihack`, else `python3`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub python: Option<PathBuf>,
    /// Seconds the bridge may take to start the game (60).
    pub start_timeout_s: f64,
    /// Seconds one reset or step may take before the episode counts as lost (20).
    pub step_timeout_s: f64,
    /// Items one behaviour changes: 1 (the paper's default) or 2 (paper App. "Multi-Item
    /// Behaviours"; scripted for the crafting tasks only).
    pub behaviour_items: u8,
    /// The task file of a crafting world of your own (`task = "crafting/custom"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spawn_file: Option<PathBuf>,
    /// The recipe file of that world; absent takes the canonical rules.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recipes_file: Option<PathBuf>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        let bridge = NleConfig::default();
        Self {
            python: None,
            start_timeout_s: bridge.start_timeout.as_secs_f64(),
            step_timeout_s: bridge.step_timeout.as_secs_f64(),
            behaviour_items: 1,
            spawn_file: None,
            recipes_file: None,
        }
    }
}

impl EnvConfig {
    /// Checks every field's range, and that a named Python exists; the error names the key.
    /// (Whether the options suit the task is [`TaskSpec::check`](crate::TaskSpec::check)'s.)
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("start_timeout_s", self.start_timeout_s, 86_400.0)?;
        check_positive("step_timeout_s", self.step_timeout_s, 86_400.0)?;
        if !(1..=2).contains(&self.behaviour_items) {
            return Err(ConfigError::new(
                "behaviour_items",
                format!("must be 1 or 2, got {}", self.behaviour_items),
            ));
        }
        if let Some(python) = &self.python
            && !python.exists()
        {
            return Err(ConfigError::new(
                "python",
                format!("names {}, which does not exist", python.display()),
            ));
        }
        Ok(())
    }

    /// The bridge settings.
    pub fn bridge(&self) -> NleConfig {
        NleConfig {
            python: self.python.clone(),
            start_timeout: Duration::from_secs_f64(self.start_timeout_s),
            step_timeout: Duration::from_secs_f64(self.step_timeout_s),
            ..NleConfig::default()
        }
    }
}
