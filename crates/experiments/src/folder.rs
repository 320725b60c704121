//! Run folders: `runs/<name>/<seed>/`, appended one round at a time so that a run killed
//! mid-way loses nothing already written, and never overwritten silently.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::ExperimentError;
use crate::lock::{FolderLock, LOCK_FILE};
use crate::provenance::{PROVENANCE_FILE, Provenance};
use crate::tensorboard::EventFile;

/// The resolved config of the run.
pub const CONFIG_FILE: &str = "config.toml";
/// One JSON object per round (deterministic: same config and seed, same file).
pub const METRICS_FILE: &str = "metrics.jsonl";
/// One JSON object per round with wall-clock times (not deterministic, so kept apart).
pub const TIMING_FILE: &str = "timing.jsonl";
/// One row per evaluation episode.
pub const EPISODES_FILE: &str = "episodes.csv";
/// The learned world graph (Graphviz DOT), written after the last round.
pub const GRAPH_FILE: &str = "world_graph.dot";
/// The world graph drawn as SVG, when Graphviz's `dot` is on the PATH.
pub const GRAPH_SVG_FILE: &str = "world_graph.svg";
/// Present once the run has finished.
pub const DONE_FILE: &str = "done";

/// The header of `episodes.csv`.
pub const EPISODES_HEADER: &str =
    "round,frames,episode,seed,success,return,episode_frames,abstract_steps,unplanned_steps";

/// What to do with a run folder that already exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch it.
    Refuse,
    /// Continue it: replay the written rounds (checking they come out the same) and go on.
    Resume,
    /// Delete it and start again.
    Restart,
}

/// The state a run folder was found in.
#[derive(Clone, Debug, PartialEq)]
pub enum Found {
    /// Nothing there yet.
    Fresh,
    /// A finished run.
    Done,
    /// A started run with these complete metric lines.
    Partial(Vec<String>),
}

/// An open run folder.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    metrics: File,
    timing: File,
    episodes: File,
    events: EventFile,
    /// Held while the folder is open: no other process runs this seed meanwhile.
    _lock: FolderLock,
    /// Metric lines already on disk (a resumed run must reproduce them).
    pub written: Vec<String>,
}

fn io(path: &Path, e: std::io::Error) -> ExperimentError {
    ExperimentError::io(path, e)
}

/// The complete lines of a file (a trailing line cut by a crash is dropped).
fn complete_lines(path: &Path) -> Result<Vec<String>, ExperimentError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text = fs::read_to_string(path).map_err(|e| io(path, e))?;
    let mut lines: Vec<String> = text.split_inclusive('\n').map(str::to_owned).collect();
    if lines.last().is_some_and(|l| !l.ends_with('\n')) {
        lines.pop();
    }
    Ok(lines.into_iter().map(|l| l.trim_end().to_owned()).collect())
}

/// Rewrites `path` with only its complete lines (dropping a line cut by a crash).
fn truncate_to_complete(path: &Path) -> Result<usize, ExperimentError> {
    let lines = complete_lines(path)?;
    if path.exists() {
        let mut text = lines.join("\n");
        if !lines.is_empty() {
            text.push('\n');
        }
        fs::write(path, text).map_err(|e| io(path, e))?;
    }
    Ok(lines.len())
}

impl RunFolder {
    /// What is in `dir`.
    pub fn inspect(dir: &Path) -> Result<Found, ExperimentError> {
        if !dir.exists() {
            return Ok(Found::Fresh);
        }
        if dir.join(DONE_FILE).exists() {
            return Ok(Found::Done);
        }
        let lines = complete_lines(&dir.join(METRICS_FILE))?;
        if lines.is_empty() && !dir.join(CONFIG_FILE).exists() {
            return Ok(Found::Fresh);
        }
        Ok(Found::Partial(lines))
    }

    /// Whether the run in `dir` was started with `config`, whichever seeds each names (a
    /// seed's folder is run with that seed alone). The saved file is read as a config, so
    /// keys added since with their defaults do not count as a difference; a missing or
    /// unreadable file is another config.
    pub fn holds_config(dir: &Path, config: &crate::ExperimentConfig) -> bool {
        let path = dir.join(CONFIG_FILE);
        let Ok(text) = fs::read_to_string(&path) else {
            return false;
        };
        crate::ExperimentConfig::from_str_with(&text, &path.display().to_string(), &[]).is_ok_and(
            |mut saved| {
                saved.seeds.clone_from(&config.seeds);
                saved == *config
            },
        )
    }

    /// Opens `dir` for a run with the resolved config `config`, following `existing` when the
    /// folder has a run already. Refuses a folder whose config differs unless restarting.
    ///
    /// The folder is locked while open: a second process opening it meanwhile is refused,
    /// naming the first.
    pub fn open(dir: &Path, config: &str, existing: Existing) -> Result<Self, ExperimentError> {
        let found = Self::inspect(dir)?;
        let lock = FolderLock::take(dir)?;
        let mut written = Vec::new();
        match (&found, existing) {
            (Found::Fresh, _) => {}
            (_, Existing::Restart) => {
                // Everything but the lock just taken.
                for entry in fs::read_dir(dir).map_err(|e| io(dir, e))? {
                    let path = entry.map_err(|e| io(dir, e))?.path();
                    if path.file_name().is_some_and(|n| n == LOCK_FILE) {
                        continue;
                    }
                    if path.is_dir() {
                        fs::remove_dir_all(&path)
                    } else {
                        fs::remove_file(&path)
                    }
                    .map_err(|e| io(&path, e))?;
                }
            }
            (Found::Done, _) => {
                return Err(ExperimentError::Exists(format!(
                    "{} holds a finished run; pass --restart to run it again",
                    dir.display()
                )));
            }
            (Found::Partial(lines), Existing::Refuse) => {
                return Err(ExperimentError::Exists(format!(
                    "{} holds a run stopped after {} rounds; pass --resume to continue it or --restart to start again",
                    dir.display(),
                    lines.len()
                )));
            }
            (Found::Partial(lines), Existing::Resume) => {
                let on_disk = fs::read_to_string(dir.join(CONFIG_FILE)).unwrap_or_default();
                if on_disk != config {
                    return Err(ExperimentError::Exists(format!(
                        "{} was started with another config; resume with the same config, or pass --restart",
                        dir.display()
                    )));
                }
                written = lines.clone();
            }
        }
        fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let config_path = dir.join(CONFIG_FILE);
        fs::write(&config_path, config).map_err(|e| io(&config_path, e))?;
        for file in [METRICS_FILE, TIMING_FILE, EPISODES_FILE] {
            truncate_to_complete(&dir.join(file))?;
        }
        // Keep only as many timing and episode rows as there are complete metric rounds.
        let rounds = written.len();
        let mut timing = complete_lines(&dir.join(TIMING_FILE))?;
        timing.truncate(rounds);
        fs::write(
            dir.join(TIMING_FILE),
            timing.iter().map(|l| format!("{l}\n")).collect::<String>(),
        )
        .map_err(|e| io(dir, e))?;
        let events = EventFile::rebuild(dir, &written, &timing)?;
        let episodes = complete_lines(&dir.join(EPISODES_FILE))?;
        let keep: Vec<&String> = episodes
            .iter()
            .filter(|l| {
                l.as_str() == EPISODES_HEADER
                    || l.split(',')
                        .next()
                        .and_then(|r| r.parse::<usize>().ok())
                        .is_some_and(|r| r <= rounds)
            })
            .collect();
        let mut text: String = keep.iter().map(|l| format!("{l}\n")).collect();
        if text.is_empty() {
            text = format!("{EPISODES_HEADER}\n");
        }
        fs::write(dir.join(EPISODES_FILE), text).map_err(|e| io(dir, e))?;
        let append = |name: &str| {
            let path = dir.join(name);
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)
                .map_err(|e| io(&path, e))
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            metrics: append(METRICS_FILE)?,
            timing: append(TIMING_FILE)?,
            episodes: append(EPISODES_FILE)?,
            events,
            _lock: lock,
            written,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn append(file: &mut File, path: &Path, text: &str) -> Result<(), ExperimentError> {
        file.write_all(text.as_bytes())
            .and_then(|()| file.flush())
            .and_then(|()| file.sync_data())
            .map_err(|e| io(path, e))
    }

    /// Appends one round: its metrics line, its timing line and its episode rows (and the
    /// round's TensorBoard event).
    pub fn append_round(
        &mut self,
        metrics: &str,
        timing: &str,
        episodes: &str,
    ) -> Result<(), ExperimentError> {
        let dir = self.dir.clone();
        // Episodes and timing first: the metrics line marks the round as complete.
        Self::append(&mut self.episodes, &dir.join(EPISODES_FILE), episodes)?;
        Self::append(
            &mut self.timing,
            &dir.join(TIMING_FILE),
            &format!("{timing}\n"),
        )?;
        Self::append(
            &mut self.metrics,
            &dir.join(METRICS_FILE),
            &format!("{metrics}\n"),
        )?;
        self.events.append_round(metrics, timing)
    }

    /// Writes a file of the run (e.g. the world graph).
    pub fn write(&self, name: &str, text: &str) -> Result<(), ExperimentError> {
        let path = self.dir.join(name);
        fs::write(&path, text).map_err(|e| io(&path, e))
    }

    /// Appends the code this process runs to the folder's provenance lines, with the rounds
    /// already written before it started.
    pub fn record_provenance(&self, provenance: &Provenance) -> Result<(), ExperimentError> {
        let path = self.dir.join(PROVENANCE_FILE);
        let line = serde_json::json!({
            "commit": provenance.commit,
            "dirty": provenance.dirty,
            "rounds_before": self.written.len(),
        });
        OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| writeln!(f, "{line}"))
            .map_err(|e| io(&path, e))
    }

    /// Marks the run finished.
    pub fn finish(&self) -> Result<(), ExperimentError> {
        self.write(DONE_FILE, "")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mead-folder-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_folder_holds_its_config_whichever_seeds_each_names() {
        let dir = temp("holds");
        let text = "name = \"x\"\ntask = \"minihack/freeze-wand\"\nseeds = [0, 1, 2]\n";
        let config = crate::ExperimentConfig::from_str_with(text, "x.toml", &[]).unwrap();
        assert!(!RunFolder::holds_config(&dir, &config), "no folder yet");
        fs::create_dir_all(&dir).unwrap();
        let mut one = config.clone();
        one.seeds = vec![1];
        fs::write(dir.join(CONFIG_FILE), one.to_toml()).unwrap();
        assert!(RunFolder::holds_config(&dir, &config));
        let other =
            crate::ExperimentConfig::from_str_with(text, "x.toml", &["agent.k=16".into()]).unwrap();
        assert!(!RunFolder::holds_config(&dir, &other));
        fs::write(dir.join(CONFIG_FILE), "not toml [").unwrap();
        assert!(!RunFolder::holds_config(&dir, &config));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_existing_run_is_refused_unless_resumed_or_restarted() {
        let dir = temp("refuse");
        let mut f = RunFolder::open(&dir, "a = 1\n", Existing::Refuse).unwrap();
        f.append_round("{\"round\":1}", "{}", "").unwrap();
        drop(f);
        let err = RunFolder::open(&dir, "a = 1\n", Existing::Refuse)
            .unwrap_err()
            .to_string();
        assert!(err.contains("--resume"), "{err}");
        let f = RunFolder::open(&dir, "a = 1\n", Existing::Resume).unwrap();
        assert_eq!(f.written, ["{\"round\":1}"]);
        // While it is open, no other opening: not even a restart.
        for existing in [Existing::Resume, Existing::Restart] {
            let err = RunFolder::open(&dir, "a = 1\n", existing)
                .unwrap_err()
                .to_string();
            assert!(err.contains("is being run by process"), "{err}");
        }
        assert!(dir.join(METRICS_FILE).exists());
        f.finish().unwrap();
        drop(f);
        let err = RunFolder::open(&dir, "a = 1\n", Existing::Resume)
            .unwrap_err()
            .to_string();
        assert!(err.contains("finished"), "{err}");
        let mut f = RunFolder::open(&dir, "a = 1\n", Existing::Restart).unwrap();
        assert!(f.written.is_empty());
        f.append_round("{\"round\":1}", "{}", "").unwrap();
        drop(f);
        let err = RunFolder::open(&dir, "a = 2\n", Existing::Resume)
            .unwrap_err()
            .to_string();
        assert!(err.contains("another config"), "{err}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_line_cut_by_a_crash_is_dropped_and_the_rest_kept() {
        let dir = temp("crash");
        let mut f = RunFolder::open(&dir, "a = 1\n", Existing::Refuse).unwrap();
        f.append_round("{\"round\":1}", "{}", "1,2500,0,9,true,1,5,3,0\n")
            .unwrap();
        drop(f);
        let mut metrics = OpenOptions::new()
            .append(true)
            .open(dir.join(METRICS_FILE))
            .unwrap();
        metrics.write_all(b"{\"round\":2,\"fra").unwrap();
        let f = RunFolder::open(&dir, "a = 1\n", Existing::Resume).unwrap();
        assert_eq!(f.written, ["{\"round\":1}"]);
        let episodes = fs::read_to_string(dir.join(EPISODES_FILE)).unwrap();
        assert_eq!(episodes.lines().count(), 2, "{episodes}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
