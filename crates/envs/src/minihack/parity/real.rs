//! The real game's numbers: the data file `crates/envs/data/minihack/parity-real.json`, which
//! `cargo xtask measure-real` writes (`xtask/python/measure_real.py`), parsed into typed rows.

use serde::{Deserialize, Deserializer};

use crate::minihack::expert::DirRule;
use crate::minihack::task::Task;

/// The data file, compiled in.
pub const REAL_JSON: &str = include_str!("../../../data/minihack/parity-real.json");

/// Why the real-game data cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RealDataError {
    /// The text is not the data file's JSON.
    #[error("the real-game data file does not parse: {0}")]
    Parse(#[from] serde_json::Error),
    /// A row the parity table needs is absent.
    #[error("the real-game data file has no {0} row (re-measure with `cargo xtask measure-real`)")]
    Missing(String),
}

/// Everything measured on the real game.
#[derive(Clone, Debug, Deserialize)]
pub struct RealData {
    /// The uniformly random policy.
    pub random: RandomGroup,
    /// The scripted experts.
    pub expert: ExpertGroup,
    /// Single uses of the wand and the horn.
    pub bolt: BoltGroup,
    /// Seeded resets.
    pub reset: ResetGroup,
}

/// What every group records about how it was measured (the file holds more: seeds, counts).
#[derive(Clone, Debug, Deserialize)]
pub struct Settings {
    /// The versions of Python and the real game's packages.
    pub versions: Versions,
    /// Wall-clock seconds the group took.
    pub wall_s: f64,
}

/// Package versions.
#[derive(Clone, Debug, Deserialize)]
pub struct Versions {
    /// Python.
    pub python: String,
    /// `nle` (NetHack 3.6.6 inside).
    pub nle: String,
    /// `minihack`.
    pub minihack: String,
    /// `gymnasium`.
    pub gymnasium: String,
    /// `numpy`.
    pub numpy: String,
}

/// The random-policy group.
#[derive(Clone, Debug, Deserialize)]
pub struct RandomGroup {
    /// How it was measured.
    pub settings: Settings,
    /// One row per task.
    pub tasks: Vec<RandomRow>,
}

/// A uniformly random policy on one task.
#[derive(Clone, Debug, Deserialize)]
pub struct RandomRow {
    /// The task.
    #[serde(deserialize_with = "task")]
    pub task: Task,
    /// Episodes played.
    pub episodes: u32,
    /// Steps over all episodes.
    pub steps: u64,
    /// Fraction whose last reward was positive.
    pub success: f64,
    /// Fraction that died.
    pub death: f64,
    /// Fraction that reached the step limit.
    pub time_limit: f64,
    /// Fraction that ended on the task's event without reward (LevitateFreeze: froze without
    /// levitating).
    pub ended_no_reward: f64,
    /// Mean episode length.
    pub mean_len: f64,
    /// Mean return.
    pub mean_return: f64,
    /// Fraction of all steps that took no game time.
    pub no_time_fraction: f64,
    /// Mean flint stones thrown per episode.
    pub mean_flint_thrown: f64,
}

/// The expert group.
#[derive(Clone, Debug, Deserialize)]
pub struct ExpertGroup {
    /// How it was measured.
    pub settings: Settings,
    /// One row per task and direction rule.
    pub rows: Vec<ExpertRow>,
}

/// A scripted expert on one task with one direction rule.
#[derive(Clone, Debug, Deserialize)]
pub struct ExpertRow {
    /// The task.
    #[serde(deserialize_with = "task")]
    pub task: Task,
    /// How freezes are aimed.
    #[serde(deserialize_with = "rule")]
    pub rule: DirRule,
    /// Seeds tried.
    pub attempts: u32,
    /// Episodes played (attempts where the expert saw what it needs at reset).
    pub episodes: u32,
    /// Successful episodes.
    pub successes: u32,
    /// Fraction of played episodes that succeeded.
    pub success: f64,
    /// Fraction that died.
    pub death: f64,
    /// Fraction that reached the step limit.
    pub time_limit: f64,
    /// Mean steps of the successful episodes (none without a success).
    pub mean_steps_to_success: Option<f64>,
}

/// The bolt group.
#[derive(Clone, Debug, Deserialize)]
pub struct BoltGroup {
    /// How it was measured.
    pub settings: Settings,
    /// The wand and the horn.
    pub tools: Vec<BoltTool>,
}

/// Single uses of one tool from a uniform cell in a uniform direction.
#[derive(Clone, Debug, Deserialize)]
pub struct BoltTool {
    /// The task (Freeze-Wand or Freeze-Horn).
    #[serde(deserialize_with = "task")]
    pub task: Task,
    /// "wand" or "horn".
    pub tool: String,
    /// Trials.
    pub trials: u32,
    /// Fraction that succeeded.
    pub success: f64,
    /// Fraction that died.
    pub death: f64,
    /// Success by direction kind and cells ahead.
    pub by_distance: ByDistance,
}

/// Success by the number of room cells ahead, d = 0..7.
#[derive(Clone, Debug, Deserialize)]
pub struct ByDistance {
    /// Uses in N, E, S or W.
    pub orthogonal: Vec<BoltCell>,
    /// Uses in a diagonal.
    pub diagonal: Vec<BoltCell>,
}

/// The uses with d cells ahead.
#[derive(Clone, Debug, Deserialize)]
pub struct BoltCell {
    /// Room cells between the hero and the stone.
    pub d: usize,
    /// Trials.
    pub trials: u32,
    /// Fraction that succeeded (none without a trial).
    pub success: Option<f64>,
}

/// The reset group.
#[derive(Clone, Debug, Deserialize)]
pub struct ResetGroup {
    /// How it was measured.
    pub settings: Settings,
    /// One row per measured task.
    pub tasks: Vec<ResetRow>,
}

/// Seeded resets of one task.
#[derive(Clone, Debug, Deserialize)]
pub struct ResetRow {
    /// The task.
    #[serde(deserialize_with = "task")]
    pub task: Task,
    /// Resets.
    pub resets: u32,
    /// Fraction whose task object lay under the hero.
    pub object_under_start: f64,
    /// Starting flint stones.
    pub flint: Counts,
    /// Starting rocks.
    pub rocks: Counts,
}

/// A measured count's mean and histogram.
#[derive(Clone, Debug, Deserialize)]
pub struct Counts {
    /// The mean.
    pub mean: f64,
    /// (value, resets with it), by value.
    pub histogram: Vec<(u32, u32)>,
}

fn task<'de, D: Deserializer<'de>>(d: D) -> Result<Task, D::Error> {
    let name = String::deserialize(d)?;
    Task::from_name(&name).ok_or_else(|| serde::de::Error::custom(format!("unknown task {name:?}")))
}

fn rule<'de, D: Deserializer<'de>>(d: D) -> Result<DirRule, D::Error> {
    let name = String::deserialize(d)?;
    match name.as_str() {
        "best" => Ok(DirRule::Best),
        "random-diagonal" => Ok(DirRule::RandomDiagonal),
        "uniform" => Ok(DirRule::Uniform),
        _ => Err(serde::de::Error::custom(format!(
            "unknown direction rule {name:?}"
        ))),
    }
}

impl RealData {
    /// The compiled-in data file.
    pub fn embedded() -> Result<Self, RealDataError> {
        Self::parse(REAL_JSON)
    }

    /// Parses a data file's text.
    pub fn parse(text: &str) -> Result<Self, RealDataError> {
        Ok(serde_json::from_str(text)?)
    }

    /// The random-policy row of `task`.
    pub fn random_row(&self, task: Task) -> Result<&RandomRow, RealDataError> {
        self.random
            .tasks
            .iter()
            .find(|r| r.task == task)
            .ok_or_else(|| RealDataError::Missing(format!("random {}", task.slug())))
    }

    /// The reset row of `task`.
    pub fn reset_row(&self, task: Task) -> Result<&ResetRow, RealDataError> {
        self.reset
            .tasks
            .iter()
            .find(|r| r.task == task)
            .ok_or_else(|| RealDataError::Missing(format!("reset {}", task.slug())))
    }

    /// The bolt rows of `task`.
    pub fn bolt_tool(&self, task: Task) -> Result<&BoltTool, RealDataError> {
        self.bolt
            .tools
            .iter()
            .find(|r| r.task == task)
            .ok_or_else(|| RealDataError::Missing(format!("bolt {}", task.slug())))
    }

    /// The groups' settings, named.
    pub fn settings(&self) -> [(&'static str, &Settings); 4] {
        [
            ("random", &self.random.settings),
            ("expert", &self.expert.settings),
            ("bolt", &self.bolt.settings),
            ("reset", &self.reset.settings),
        ]
    }
}
