//! A matrix's report: one row per cell (final success ± 95% CI and per seed, the lowest of
//! the last five rounds per seed, frames to 0.8, valid transitions, wall-clock a seed, commit)
//! in `report.md`, and one comparison chart per task.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::ExperimentError;
use crate::folder::METRICS_FILE;
use crate::matrix::{Cell, MATRIX_REPORT_FILE, Matrix};
use crate::plot::{Curve, comparison_svg};
use crate::report::{Summary, frames_cell, rounds_cell, summarize};
use crate::run::read_curve;
use crate::timing::read_timing;

/// One cell of a matrix with what its run folders hold.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSummary {
    /// The cell.
    pub cell: Cell,
    /// Its task id.
    pub task: String,
    /// Its summary over the seeds with metrics (cut to the shortest seed while some are
    /// unfinished); `None` when no seed has started.
    pub summary: Option<Summary>,
    /// Each seed's evaluation curve.
    pub curves: Vec<Curve>,
    /// The wall-clock of a seed's rounds (the sum of `timing.jsonl`'s `round_seconds`),
    /// mean over seeds.
    pub seconds_per_seed: Option<f64>,
}

/// Every cell of `matrix` as its folders under `out` hold it; `extra` are the overrides the
/// cells ran with (they can change a cell's task).
pub fn summarize_matrix(
    matrix: &Matrix,
    out: &Path,
    extra: &[String],
) -> Result<Vec<CellSummary>, ExperimentError> {
    matrix
        .cells()
        .into_iter()
        .map(|cell| {
            let config = matrix.cell_config(&cell, extra)?;
            let dir = matrix.dir(out).join(&cell.name);
            let seed_dirs: Vec<PathBuf> = config
                .seeds
                .iter()
                .map(|s| dir.join(s.to_string()))
                .filter(|d| d.join(METRICS_FILE).exists())
                .collect();
            let summary = if seed_dirs.is_empty() {
                None
            } else {
                Some(summarize(&dir, true)?)
            };
            let curves = seed_dirs
                .iter()
                .map(|d| read_curve(d))
                .collect::<Result<Vec<_>, _>>()?;
            let seconds = seed_dirs
                .iter()
                .map(|d| Ok(read_timing(d)?.iter().map(|t| t.round_seconds).sum::<f64>()))
                .collect::<Result<Vec<f64>, ExperimentError>>()?;
            Ok(CellSummary {
                cell,
                task: config.task,
                summary,
                curves,
                seconds_per_seed: (!seconds.is_empty())
                    .then(|| seconds.iter().sum::<f64>() / seconds.len() as f64),
            })
        })
        .collect()
}

/// One number per seed's curve, "a / b / c" to two decimals.
fn per_seed(curves: &[Curve], f: impl Fn(&Curve) -> Option<f64>) -> String {
    curves
        .iter()
        .map(|c| f(c).map_or("-".to_owned(), |x| format!("{x:.2}")))
        .collect::<Vec<_>>()
        .join(" / ")
}

/// The report as Markdown: a row per cell, with a column per axis.
pub fn matrix_report_markdown(matrix: &Matrix, cells: &[CellSummary]) -> String {
    let axes: Vec<&str> = matrix.axes.iter().map(|a| a.name.as_str()).collect();
    let mut out = format!(
        "| # | {} | task id | seeds | rounds | final success (mean ± 95% CI) | per seed | lowest of the last 5, per seed | frames to 0.8 | valid transitions | wall-clock a seed (s) | commit |\n|{}\n",
        axes.join(" | "),
        "---|".repeat(axes.len() + 11)
    );
    for c in cells {
        let values = c.cell.values.join(" | ");
        let _ = match &c.summary {
            None => writeln!(
                out,
                "| {} | {values} | `{}` | 0 | not run | - | - | - | - | - | - | - |",
                c.cell.index, c.task
            ),
            Some(s) => writeln!(
                out,
                "| {} | {values} | `{}` | {} | {} | {:.3} ± {:.3} | {} | {} | {} | {:.1} | {} | {} |",
                c.cell.index,
                c.task,
                s.seeds.len(),
                rounds_cell(s),
                s.final_success.0,
                s.final_success.1,
                per_seed(&c.curves, |c| c.last().map(|p| p.1)),
                per_seed(&c.curves, |c| {
                    c.iter().rev().take(5).map(|p| p.1).min_by(f64::total_cmp)
                }),
                frames_cell(s.frames_to[0]),
                s.unique_transitions,
                c.seconds_per_seed
                    .map_or("-".to_owned(), |t| format!("{t:.1}")),
                s.commits.join(", ")
            ),
        };
    }
    out
}

/// The curves of a sweep: cells of one round each (e.g. one fit on a fixed data size) make
/// one line per value of the last axis, through the cells' points in order of frames, each
/// seed (by position) its own curve, so the chart shows success against the frames the
/// cells ran.
fn sweep_series(cells: &[&CellSummary]) -> Vec<(String, Vec<Curve>)> {
    let mut groups: Vec<(String, Vec<&CellSummary>)> = Vec::new();
    for &c in cells {
        let name = c.cell.values.last().cloned().unwrap_or_default();
        match groups.iter_mut().find(|(n, _)| *n == name) {
            Some((_, members)) => members.push(c),
            None => groups.push((name, vec![c])),
        }
    }
    groups
        .into_iter()
        .map(|(name, mut members)| {
            members.sort_by(|a, b| a.curves[0][0].0.total_cmp(&b.curves[0][0].0));
            let seeds = members.iter().map(|c| c.curves.len()).max().unwrap_or(0);
            let curves = (0..seeds)
                .map(|k| {
                    members
                        .iter()
                        .filter_map(|c| c.curves.get(k).map(|curve| curve[0]))
                        .collect()
                })
                .collect();
            (name, curves)
        })
        .collect()
}

/// Writes `<out>/<matrix>/report.md` and one comparison chart per task
/// (`<out>/<matrix>/<task>.svg`, the task's `/` as `-`) from what the cells' folders hold;
/// returns the report's text and the charts' paths. A chart has a line per cell, or, when
/// every cell ran one round (a sweep, e.g. over data sizes), a line per value of the last
/// axis across the cells.
pub fn write_matrix_report(
    matrix: &Matrix,
    out: &Path,
    extra: &[String],
) -> Result<(String, Vec<PathBuf>), ExperimentError> {
    let cells = summarize_matrix(matrix, out, extra)?;
    let dir = matrix.dir(out);
    std::fs::create_dir_all(&dir).map_err(|e| ExperimentError::io(&dir, e))?;
    let mut tasks: Vec<&str> = Vec::new();
    for c in &cells {
        if !tasks.contains(&c.task.as_str()) {
            tasks.push(&c.task);
        }
    }
    let mut charts = Vec::new();
    for task in tasks {
        let ran: Vec<&CellSummary> = cells
            .iter()
            .filter(|c| c.task == task && !c.curves.is_empty())
            .collect();
        let sweep =
            matrix.axes.len() > 1 && ran.iter().all(|c| c.curves.iter().all(|k| k.len() == 1));
        let series = if sweep {
            sweep_series(&ran)
        } else {
            ran.iter()
                .map(|c| (c.cell.name.clone(), c.curves.clone()))
                .collect()
        };
        if series.is_empty() {
            continue;
        }
        let path = dir.join(format!("{}.svg", task.replace('/', "-")));
        let svg = comparison_svg(&format!("{}: {task}", matrix.name), &series);
        std::fs::write(&path, svg).map_err(|e| ExperimentError::io(&path, e))?;
        charts.push(path);
    }
    let text = matrix_report_markdown(matrix, &cells);
    let path = dir.join(MATRIX_REPORT_FILE);
    std::fs::write(&path, &text).map_err(|e| ExperimentError::io(&path, e))?;
    Ok((text, charts))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(frames: &str, model: &str, points: &[(f64, f64)]) -> CellSummary {
        CellSummary {
            cell: Cell {
                index: 0,
                name: format!("{frames}+{model}"),
                values: vec![frames.into(), model.into()],
                sets: Vec::new(),
            },
            task: "t".into(),
            summary: None,
            curves: points.iter().map(|&p| vec![p]).collect(),
            seconds_per_seed: None,
        }
    }

    #[test]
    fn a_sweep_draws_a_line_per_last_axis_value_through_the_cells_in_frame_order() {
        let cells = [
            cell("2k", "a", &[(2000.0, 0.5), (2001.0, 0.7)]),
            cell("1k", "a", &[(1000.0, 0.1), (1002.0, 0.3)]),
            cell("1k", "b", &[(1000.0, 0.2), (1001.0, 0.4)]),
        ];
        let refs: Vec<&CellSummary> = cells.iter().collect();
        let series = sweep_series(&refs);
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].0, "a");
        assert_eq!(
            series[0].1,
            vec![
                vec![(1000.0, 0.1), (2000.0, 0.5)],
                vec![(1002.0, 0.3), (2001.0, 0.7)]
            ]
        );
        assert_eq!(
            series[1],
            ("b".into(), vec![vec![(1000.0, 0.2)], vec![(1001.0, 0.4)]])
        );
    }
}
