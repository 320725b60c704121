//! Transfer summaries: a fine-tuning experiment beside the same task from scratch — zero-shot
//! success (the fine-tuning run's round 0), final success and frames to 0.8 — and their
//! curves in one SVG with the zero-shot point marked.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::ExperimentError;
use crate::plot::{mean_and_ci, transfer_svg};
use crate::report::{Summary, frames_cell, read_metrics, summarize};
use crate::run::read_curve;

/// The comparison chart, written into the fine-tuning experiment's folder.
pub const TRANSFER_SVG_FILE: &str = "transfer.svg";

/// One target: its fine-tuned and from-scratch experiments, and the zero-shot success.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferSummary {
    /// The fine-tuning experiment (its curve starts at round 0).
    pub fine: Summary,
    /// The same task from scratch.
    pub scratch: Summary,
    /// Per fine-tuning seed, the success of its round 0 (the pre-trained model, before any
    /// data of the target).
    pub zero_shot_seeds: Vec<f64>,
    /// Their mean and 95% half-width.
    pub zero_shot: (f64, f64),
}

/// The transfer summary of the fine-tuning experiment `fine` against `scratch`; refuses a
/// `fine` whose seeds have no round 0 (not a fine-tuning run).
pub fn summarize_transfer(
    fine: &Path,
    scratch: &Path,
    cut: bool,
) -> Result<TransferSummary, ExperimentError> {
    let fine_summary = summarize(fine, cut)?;
    let scratch_summary = summarize(scratch, cut)?;
    let mut zero_shot_seeds = Vec::new();
    for seed in &fine_summary.seeds {
        let dir = fine.join(seed);
        let first = read_metrics(&dir)?.into_iter().next();
        match first {
            Some(m) if m.round == 0 => zero_shot_seeds.push(m.eval_success),
            _ => {
                return Err(ExperimentError::Results {
                    path: dir,
                    message: "has no round 0: not a fine-tuning run ([transfer] pretrain)".into(),
                });
            }
        }
    }
    let points: Vec<Vec<(f64, f64)>> = zero_shot_seeds.iter().map(|&s| vec![(0.0, s)]).collect();
    let zero_shot = mean_and_ci(&points)
        .first()
        .map_or((0.0, 0.0), |&(_, m, hw)| (m, hw));
    Ok(TransferSummary {
        fine: fine_summary,
        scratch: scratch_summary,
        zero_shot_seeds,
        zero_shot,
    })
}

/// A Markdown table of the targets: zero-shot success, then final success and frames to 0.8
/// from scratch and fine-tuned, side by side.
pub fn transfer_table(rows: &[TransferSummary]) -> String {
    let mut s = String::from(
        "| fine-tuning run | seeds | zero-shot (round 0) | final, from scratch | final, fine-tuned | frames to 0.8, from scratch | frames to 0.8, fine-tuned |\n|---|---|---|---|---|---|---|\n",
    );
    let pm = |(m, hw): (f64, f64)| format!("{m:.3} ± {hw:.3}");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.fine.name,
            r.fine.seeds.join(", "),
            pm(r.zero_shot),
            pm(r.scratch.final_success),
            pm(r.fine.final_success),
            frames_cell(r.scratch.frames_to[0]),
            frames_cell(r.fine.frames_to[0]),
        );
    }
    s
}

/// Writes `fine/transfer.svg`: the two experiments' curves, the zero-shot point marked.
pub fn write_transfer_svg(
    fine: &Path,
    scratch: &Path,
    summary: &TransferSummary,
) -> Result<PathBuf, ExperimentError> {
    let curves = |root: &Path, seeds: &[String]| {
        seeds
            .iter()
            .map(|seed| read_curve(&root.join(seed)))
            .collect::<Result<Vec<_>, _>>()
    };
    let title = format!("{} vs {}", summary.fine.name, summary.scratch.name);
    let svg = transfer_svg(
        &title,
        &curves(scratch, &summary.scratch.seeds)?,
        &curves(fine, &summary.fine.seeds)?,
        summary.zero_shot.0,
    );
    let path = fine.join(TRANSFER_SVG_FILE);
    std::fs::write(&path, svg).map_err(|e| ExperimentError::io(&path, e))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tests::line;

    fn experiment(root: &Path, name: &str, rounds: &[(u32, f64)]) -> PathBuf {
        let dir = root.join(name);
        for seed in ["0", "1"] {
            let seed_dir = dir.join(seed);
            std::fs::create_dir_all(&seed_dir).unwrap();
            let text: String = rounds.iter().map(|&(r, s)| line(r, s)).collect();
            std::fs::write(seed_dir.join(crate::METRICS_FILE), text).unwrap();
            std::fs::write(seed_dir.join(crate::DONE_FILE), "").unwrap();
        }
        dir
    }

    #[test]
    fn the_zero_shot_point_is_round_0_and_a_scratch_run_has_none() {
        let root =
            std::env::temp_dir().join(format!("mead-transfer-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let fine = experiment(&root, "fine", &[(0, 0.6), (1, 0.9), (2, 0.95)]);
        let scratch = experiment(&root, "scratch", &[(1, 0.2), (2, 0.85)]);
        let t = summarize_transfer(&fine, &scratch, false).unwrap();
        assert_eq!(t.zero_shot_seeds, [0.6, 0.6]);
        assert!((t.zero_shot.0 - 0.6).abs() < 1e-12);
        assert_eq!(t.fine.frames_to[0], Some(100.0));
        assert_eq!(t.scratch.frames_to[0], Some(200.0));
        let table = transfer_table(std::slice::from_ref(&t));
        assert!(table.contains("| fine | 0, 1 | 0.600 ± 0.000 |"), "{table}");
        let svg =
            std::fs::read_to_string(write_transfer_svg(&fine, &scratch, &t).unwrap()).unwrap();
        assert!(svg.contains("zero-shot 0.60") && svg.contains("from scratch"));
        let err = summarize_transfer(&scratch, &fine, false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("no round 0"), "{err}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
