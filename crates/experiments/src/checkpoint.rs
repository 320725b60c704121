//! Checkpoints: after every round a run folder keeps, in `checkpoint/`, what is needed to
//! continue elsewhere (the agent's data, counters, random streams and model), under a
//! versioned header naming the task, the config's hash and the round.
//!
//! A new checkpoint is written beside the old one and swapped in by renames, so a run killed
//! while writing keeps the previous round's.

use std::fs;
use std::path::{Path, PathBuf};

use mead_abstraction::rng::fnv1a64;
use mead_agents::RoundAgent;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::config::ExperimentConfig;

/// The checkpoint folder of a run folder.
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// The header file inside it.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";
/// Where the next checkpoint is written before it is swapped in.
const WRITING_DIR: &str = "checkpoint.writing";
/// Where the previous checkpoint waits while the next one is swapped in.
const PREVIOUS_DIR: &str = "checkpoint.previous";
/// The header's format tag.
const FORMAT: &str = "mead-checkpoint";
/// The header's version.
const VERSION: u32 = 1;

/// The header of a checkpoint: what run and round it is of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointHeader {
    /// The format tag, `mead-checkpoint`.
    pub format: String,
    /// The format version.
    pub version: u32,
    /// The task id the agent ran on.
    pub task: String,
    /// The agent kind (`[agent] kind`).
    pub agent: String,
    /// The success model (`[agent] model`).
    pub model: String,
    /// FNV-1a of the resolved config (`config.toml`), as 16 hex digits.
    pub config_hash: String,
    /// The seed.
    pub seed: u64,
    /// The last round the checkpoint includes (0: a fine-tuning run's zero-shot round).
    pub round: u32,
    /// Exploration frames so far.
    pub frames: u64,
    /// Whether loading continues the run exactly (otherwise a resume replays its rounds).
    pub resumable: bool,
}

/// The hash of a resolved config, as the header writes it.
pub fn config_hash(config: &ExperimentConfig) -> String {
    format!("{:016x}", fnv1a64(config.to_toml().as_bytes()))
}

fn io(path: &Path, e: std::io::Error) -> ExperimentError {
    ExperimentError::io(path, e)
}

/// Writes the checkpoint of `agent` after `round` into the run folder `run`.
pub(crate) fn write_checkpoint(
    run: &Path,
    config: &ExperimentConfig,
    seed: u64,
    round: u32,
    frames: u64,
    agent: &dyn RoundAgent,
) -> Result<(), ExperimentError> {
    let writing = run.join(WRITING_DIR);
    if writing.exists() {
        fs::remove_dir_all(&writing).map_err(|e| io(&writing, e))?;
    }
    fs::create_dir_all(&writing).map_err(|e| io(&writing, e))?;
    agent.save(&writing)?;
    let header = CheckpointHeader {
        format: FORMAT.into(),
        version: VERSION,
        task: config.task.clone(),
        agent: config.agents.agent.kind.clone(),
        model: config.agents.agent.model.clone(),
        config_hash: config_hash(config),
        seed,
        round,
        frames,
        resumable: agent.resumable(),
    };
    let path = writing.join(CHECKPOINT_FILE);
    let json = serde_json::to_string_pretty(&header).expect("a header serializes");
    fs::write(&path, json).map_err(|e| io(&path, e))?;
    let current = run.join(CHECKPOINT_DIR);
    let previous = run.join(PREVIOUS_DIR);
    if previous.exists() {
        fs::remove_dir_all(&previous).map_err(|e| io(&previous, e))?;
    }
    if current.exists() {
        fs::rename(&current, &previous).map_err(|e| io(&current, e))?;
    }
    fs::rename(&writing, &current).map_err(|e| io(&writing, e))?;
    if previous.exists() {
        fs::remove_dir_all(&previous).map_err(|e| io(&previous, e))?;
    }
    Ok(())
}

/// The checkpoint folder of the run folder `run` and its header, if it has one (the previous
/// one, when a run died while swapping in the next).
pub fn find_checkpoint(run: &Path) -> Result<Option<(PathBuf, CheckpointHeader)>, ExperimentError> {
    for name in [CHECKPOINT_DIR, PREVIOUS_DIR] {
        let dir = run.join(name);
        if dir.join(CHECKPOINT_FILE).exists() {
            let header = read_header(&dir)?;
            return Ok(Some((dir, header)));
        }
    }
    Ok(None)
}

/// The header of the checkpoint folder `dir`, its format and version checked.
pub fn read_header(dir: &Path) -> Result<CheckpointHeader, ExperimentError> {
    let path = dir.join(CHECKPOINT_FILE);
    let text = fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    let header: CheckpointHeader =
        serde_json::from_str(&text).map_err(|e| ExperimentError::Results {
            path: path.clone(),
            message: format!("not a checkpoint header: {e}"),
        })?;
    if header.format != FORMAT || header.version != VERSION {
        return Err(ExperimentError::Results {
            path,
            message: format!(
                "{:?} version {}; this build reads {FORMAT:?} version {VERSION}",
                header.format, header.version
            ),
        });
    }
    Ok(header)
}

impl CheckpointHeader {
    /// Checks that the checkpoint is of this run (task, agent, model, config and seed), for
    /// resuming; the error names both sides.
    pub fn check_same_run(
        &self,
        dir: &Path,
        config: &ExperimentConfig,
        seed: u64,
    ) -> Result<(), ExperimentError> {
        let agent = &config.agents.agent;
        let pairs = [
            ("task", self.task.clone(), config.task.clone()),
            ("agent", self.agent.clone(), agent.kind.clone()),
            ("model", self.model.clone(), agent.model.clone()),
            ("seed", self.seed.to_string(), seed.to_string()),
            ("config hash", self.config_hash.clone(), config_hash(config)),
        ];
        let differs: Vec<String> = pairs
            .iter()
            .filter(|(_, theirs, ours)| theirs != ours)
            .map(|(what, theirs, ours)| format!("{what} {theirs:?} (this run: {ours:?})"))
            .collect();
        if differs.is_empty() {
            return Ok(());
        }
        Err(ExperimentError::Results {
            path: dir.to_path_buf(),
            message: format!(
                "the checkpoint is of another run: {} (task {:?}, round {})",
                differs.join(", "),
                self.task,
                self.round
            ),
        })
    }
}
