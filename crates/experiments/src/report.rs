//! Summaries of finished experiments: the final success across seeds with its 95% interval,
//! and the frames at which the mean curve first reaches a level.

use std::fmt::Write as _;
use std::path::Path;

use crate::ExperimentError;
use crate::folder::METRICS_FILE;
use crate::plot::mean_and_ci;
use crate::run::MetricsLine;

/// One experiment's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The experiment (folder) name.
    pub name: String,
    /// Seeds with metrics.
    pub seeds: Vec<String>,
    /// Rounds of the shortest seed.
    pub rounds: usize,
    /// Exploration frames of the last common round (mean over seeds).
    pub frames: f64,
    /// Mean final evaluation success and its 95% half-width.
    pub final_success: (f64, f64),
    /// Exploration frames at which the mean curve first reaches 0.8 and 0.9.
    pub frames_to: [Option<f64>; 2],
    /// Mean distinct valid transitions discovered by the last common round.
    pub unique_transitions: f64,
}

/// Every line of a seed's `metrics.jsonl`.
pub(crate) fn read_metrics(dir: &Path) -> Result<Vec<MetricsLine>, ExperimentError> {
    let path = dir.join(METRICS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            serde_json::from_str(l).map_err(|e| ExperimentError::Results {
                path: path.clone(),
                message: e.to_string(),
            })
        })
        .collect()
}

/// The summary of `runs/<name>` (every sub-folder with metrics is a seed).
pub fn summarize(experiment: &Path) -> Result<Summary, ExperimentError> {
    let mut seeds = Vec::new();
    let mut runs = Vec::new();
    let entries = std::fs::read_dir(experiment).map_err(|e| ExperimentError::io(experiment, e))?;
    let mut dirs: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    dirs.sort();
    for dir in dirs {
        if dir.join(METRICS_FILE).exists() {
            seeds.push(
                dir.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned(),
            );
            runs.push(read_metrics(&dir)?);
        }
    }
    if runs.is_empty() {
        return Err(ExperimentError::Results {
            path: experiment.to_owned(),
            message: format!("no seed folder with {METRICS_FILE}"),
        });
    }
    let rounds = runs.iter().map(Vec::len).min().unwrap_or(0);
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            r.iter()
                .take(rounds)
                .map(|m| (m.frames as f64, m.eval_success))
                .collect()
        })
        .collect();
    let stats = mean_and_ci(&curves);
    let last = stats.last().copied().unwrap_or((0.0, 0.0, 0.0));
    let frames_to = [0.8, 0.9].map(|level| stats.iter().find(|s| s.1 >= level).map(|s| s.0));
    let unique = runs
        .iter()
        .filter_map(|r| r.get(rounds.saturating_sub(1)))
        .map(|m| m.unique_transitions as f64)
        .sum::<f64>()
        / runs.len() as f64;
    Ok(Summary {
        name: experiment
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned(),
        seeds,
        rounds,
        frames: last.0,
        final_success: (last.1, last.2),
        frames_to,
        unique_transitions: unique,
    })
}

/// The summaries as a table.
pub fn report_table(summaries: &[Summary]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:28} {:>5} {:>7} {:>9} {:>16} {:>10} {:>10} {:>8}",
        "experiment", "seeds", "rounds", "frames", "final success", "to 0.8", "to 0.9", "valid tr."
    );
    let fmt = |x: Option<f64>| x.map_or("-".to_owned(), |f| format!("{f:.0}"));
    for s in summaries {
        let _ = writeln!(
            out,
            "{:28} {:>5} {:>7} {:>9.0} {:>9.3} ± {:.3} {:>10} {:>10} {:>8.1}",
            s.name,
            s.seeds.len(),
            s.rounds,
            s.frames,
            s.final_success.0,
            s.final_success.1,
            fmt(s.frames_to[0]),
            fmt(s.frames_to[1]),
            s.unique_transitions
        );
    }
    out
}
