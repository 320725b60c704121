//! Summaries of finished experiments: the final success across seeds with its 95% interval,
//! and the frames at which the mean curve first reaches a level.

use std::fmt::Write as _;
use std::path::Path;

use crate::ExperimentError;
use crate::folder::{DONE_FILE, METRICS_FILE};
use crate::plot::mean_and_ci;
use crate::provenance::{Provenance, read_provenance};
use crate::run::MetricsLine;

/// One experiment's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The experiment (folder) name.
    pub name: String,
    /// Seeds with metrics.
    pub seeds: Vec<String>,
    /// Per seed: whether its run finished (`done`).
    pub done: Vec<bool>,
    /// Per seed: its rounds.
    pub seed_rounds: Vec<usize>,
    /// The shortest seed's rounds (every seed's when they are equal; the curves were cut to it
    /// when [`cut`](Self::cut)).
    pub rounds: usize,
    /// Whether the curves were cut to the shortest seed (some seed unfinished).
    pub cut: bool,
    /// Exploration frames of the seeds' last rounds (mean over seeds).
    pub frames: f64,
    /// Mean final evaluation success and its 95% half-width.
    pub final_success: (f64, f64),
    /// Exploration frames at which the mean curve first reaches 0.8 and 0.9.
    pub frames_to: [Option<f64>; 2],
    /// Mean distinct valid transitions discovered by the seeds' last rounds.
    pub unique_transitions: f64,
    /// The code the seeds ran (short commits, "+dirty" for uncommitted changes), distinct,
    /// in the seeds' order.
    pub commits: Vec<String>,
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
///
/// A final success is only final when every seed finished (each seed's last round, whatever
/// the number of rounds it took): otherwise this refuses, naming the seeds, unless `cut` asks
/// for every curve cut to the shortest seed (the summary then says [`cut`](Summary::cut)).
pub fn summarize(experiment: &Path, cut: bool) -> Result<Summary, ExperimentError> {
    let mut seeds = Vec::new();
    let mut runs = Vec::new();
    let mut done = Vec::new();
    let mut commits: Vec<String> = Vec::new();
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
            done.push(dir.join(DONE_FILE).exists());
            let ran = read_provenance(&dir);
            let here = if ran.is_empty() {
                vec!["unrecorded".to_owned()]
            } else {
                ran.iter().map(Provenance::short).collect()
            };
            for c in here {
                if !commits.contains(&c) {
                    commits.push(c);
                }
            }
        }
    }
    if runs.is_empty() {
        return Err(ExperimentError::Results {
            path: experiment.to_owned(),
            message: format!("no seed folder with {METRICS_FILE}"),
        });
    }
    let seed_rounds: Vec<usize> = runs.iter().map(Vec::len).collect();
    let rounds = seed_rounds.iter().copied().min().unwrap_or(0);
    // Every seed spent its budget: each one's last round is final, even where the rounds that
    // took differ (an agent whose rounds end on an update, like PPO's, may end a round sooner
    // or later).
    let whole = done.iter().all(|&d| d);
    if !whole && !cut {
        let seeds_said: Vec<String> = seeds
            .iter()
            .zip(&seed_rounds)
            .zip(&done)
            .map(|((s, r), d)| {
                format!("seed {s}: {r} rounds{}", if *d { "" } else { ", not done" })
            })
            .collect();
        return Err(ExperimentError::Results {
            path: experiment.to_owned(),
            message: format!(
                "the seeds did not all finish ({}), so there is no final success; pass --cut to summarise every seed's first {rounds} rounds",
                seeds_said.join("; ")
            ),
        });
    }
    // Whole: every seed's every round; cut: every seed's first `rounds`.
    let kept = |r: &Vec<MetricsLine>| if whole { r.len() } else { rounds };
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            r.iter()
                .take(kept(r))
                .map(|m| (m.frames as f64, m.eval_success))
                .collect()
        })
        .collect();
    let stats = mean_and_ci(&curves);
    let lasts: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .filter_map(|c| c.last().map(|&p| vec![p]))
        .collect();
    let last = mean_and_ci(&lasts)
        .first()
        .copied()
        .unwrap_or((0.0, 0.0, 0.0));
    let frames_to = [0.8, 0.9].map(|level| stats.iter().find(|s| s.1 >= level).map(|s| s.0));
    // Each seed's last kept round (none while a cut keeps no round); 0, not −0, when empty.
    let unique = runs
        .iter()
        .filter_map(|r| kept(r).checked_sub(1).and_then(|at| r.get(at)))
        .fold(0.0, |sum, m| sum + m.unique_transitions as f64)
        / runs.len() as f64;
    Ok(Summary {
        name: experiment
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned(),
        seeds,
        done,
        seed_rounds,
        rounds,
        cut: !whole,
        frames: last.0,
        final_success: (last.1, last.2),
        frames_to,
        unique_transitions: unique,
        commits,
    })
}

/// The summaries as a table; a curve cut to its shortest seed is marked "cut" and its
/// unfinished seeds counted.
pub fn report_table(summaries: &[Summary]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:28} {:>5} {:>7} {:>9} {:>16} {:>10} {:>10} {:>8}  commit",
        "experiment", "seeds", "rounds", "frames", "final success", "to 0.8", "to 0.9", "valid tr.",
    );
    for s in summaries {
        let _ = writeln!(
            out,
            "{:28} {:>5} {:>7} {:>9.0} {:>16} {:>10} {:>10} {:>8.1}  {}",
            s.name,
            s.seeds.len(),
            rounds_cell(s),
            s.frames,
            format!("{:.3} ± {:.3}", s.final_success.0, s.final_success.1),
            frames_cell(s.frames_to[0]),
            frames_cell(s.frames_to[1]),
            s.unique_transitions,
            s.commits.join(", ")
        );
    }
    out
}

/// The summaries as Markdown rows for `docs/` (with the commit every seed ran).
pub fn report_markdown(summaries: &[Summary]) -> String {
    let mut out = String::from(
        "| experiment | seeds | rounds | final success (mean ± 95% CI) | frames to 0.8 | to 0.9 | valid transitions | commit |\n|---|---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {:.3} ± {:.3} | {} | {} | {:.1} | {} |",
            s.name,
            s.seeds.len(),
            rounds_cell(s),
            s.final_success.0,
            s.final_success.1,
            frames_cell(s.frames_to[0]),
            frames_cell(s.frames_to[1]),
            s.unique_transitions,
            s.commits.join(", ")
        );
    }
    out
}

/// The rounds ("17–18" where the finished seeds took different numbers), or "N cut" with
/// the unfinished seeds counted.
pub(crate) fn rounds_cell(s: &Summary) -> String {
    if !s.cut {
        let most = s.seed_rounds.iter().copied().max().unwrap_or(s.rounds);
        return if most == s.rounds {
            s.rounds.to_string()
        } else {
            format!("{}–{most}", s.rounds)
        };
    }
    let unfinished = s.done.iter().filter(|d| !**d).count();
    format!("{} cut ({unfinished} unfinished)", s.rounds)
}

pub(crate) fn frames_cell(x: Option<f64>) -> String {
    x.map_or("-".to_owned(), |f| format!("{f:.0}"))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A `metrics.jsonl` line of `round` (at 100 frames a round) with this success.
    pub(crate) fn line(round: u32, success: f64) -> String {
        format!(
            "{{\"round\":{round},\"frames\":{},\"eval_frames\":0,\"eval_success\":{success},\"eval_return\":0.0,\"model_accuracy\":1.0,\"fit_steps\":0,\"fit_resets\":0,\"unique_transitions\":3,\"pairs\":1,\"transitions\":1,\"explore_episodes\":1}}\n",
            u64::from(round) * 100
        )
    }

    #[test]
    fn a_seed_that_did_not_finish_makes_no_final_success_unless_cut() {
        let root = std::env::temp_dir().join(format!("mead-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for (seed, rounds, done) in [("0", 2, true), ("1", 1, false)] {
            let dir = root.join(seed);
            std::fs::create_dir_all(&dir).unwrap();
            let text: String = (1..=rounds).map(|r| line(r, 0.5 * f64::from(r))).collect();
            std::fs::write(dir.join(METRICS_FILE), text).unwrap();
            if done {
                std::fs::write(dir.join(DONE_FILE), "").unwrap();
            }
        }
        let err = summarize(&root, false).unwrap_err().to_string();
        assert!(
            err.contains("--cut") && err.contains("seed 1: 1 rounds, not done"),
            "{err}"
        );
        let s = summarize(&root, true).unwrap();
        assert!(s.cut && s.rounds == 1 && s.done == [true, false], "{s:?}");
        assert_eq!(s.final_success.0, 0.5);
        assert_eq!(s.commits, ["unrecorded"]);
        assert!(report_table(std::slice::from_ref(&s)).contains("1 cut (1 unfinished)"));
        assert!(report_markdown(&[s]).contains("| `mead-report-"));
        std::fs::write(
            root.join("1").join(METRICS_FILE),
            line(1, 1.0) + &line(2, 1.0),
        )
        .unwrap();
        std::fs::write(root.join("1").join(DONE_FILE), "").unwrap();
        let s = summarize(&root, false).unwrap();
        assert!(!s.cut && s.rounds == 2 && s.final_success.0 == 1.0, "{s:?}");
        // Both finished, after different numbers of rounds: each seed's last round is final.
        std::fs::write(
            root.join("1").join(METRICS_FILE),
            line(1, 0.0) + &line(2, 0.0) + &line(3, 0.5),
        )
        .unwrap();
        let s = summarize(&root, false).unwrap();
        assert!(!s.cut && s.seed_rounds == [2, 3], "{s:?}");
        assert_eq!(s.final_success.0, 0.75);
        assert_eq!(s.frames, 250.0);
        assert!(report_table(std::slice::from_ref(&s)).contains("2–3"));
        assert_eq!(s.unique_transitions, 3.0);
        // A seed that has started but finished no round: the cut keeps no round, and no
        // round's transitions are counted (0, not −0 or round 1's).
        std::fs::write(root.join("1").join(METRICS_FILE), "").unwrap();
        std::fs::remove_file(root.join("1").join(DONE_FILE)).unwrap();
        let s = summarize(&root, true).unwrap();
        assert_eq!(s.rounds, 0, "{s:?}");
        assert!(s.unique_transitions == 0.0 && s.unique_transitions.is_sign_positive());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
