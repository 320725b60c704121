//! `timing.jsonl`: each round's wall-clock, its exploring, fitting and evaluating apart. It is
//! kept beside `metrics.jsonl`, not in it, so that the results file stays the same from run to
//! run.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// One round's line of `timing.jsonl` (seconds, to the millisecond).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingLine {
    /// The round, from 1.
    pub round: u32,
    /// The round's wall-clock.
    pub round_seconds: f64,
    /// The wall-clock since this process started the seed.
    pub wall_seconds: f64,
    /// Exploring (collecting the round's frames).
    pub explore_seconds: f64,
    /// Fitting the model.
    pub fit_seconds: f64,
    /// The evaluation episodes.
    pub eval_seconds: f64,
}

impl TimingLine {
    /// The line as written: one JSON object, every time rounded to the millisecond.
    pub fn to_json(&self) -> String {
        let ms = |s: f64| (s * 1e3).round() / 1e3;
        let rounded = Self {
            round: self.round,
            round_seconds: ms(self.round_seconds),
            wall_seconds: ms(self.wall_seconds),
            explore_seconds: ms(self.explore_seconds),
            fit_seconds: ms(self.fit_seconds),
            eval_seconds: ms(self.eval_seconds),
        };
        serde_json::to_string(&rounded).expect("timing lines serialize")
    }
}

/// The rounds of a seed folder's `timing.jsonl`, in order.
pub fn read_timing(seed_dir: &Path) -> Result<Vec<TimingLine>, ExperimentError> {
    let path = seed_dir.join(crate::TIMING_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| ExperimentError::Results {
                path: path.clone(),
                message: format!("line {}: {e}", i + 1),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_reads_back_as_written_and_a_bad_one_names_its_line() {
        let line = TimingLine {
            round: 2,
            round_seconds: 30.00049,
            wall_seconds: 40.0,
            explore_seconds: 3.0,
            fit_seconds: 25.5,
            eval_seconds: 1.5,
        };
        let json = line.to_json();
        assert_eq!(
            json,
            "{\"round\":2,\"round_seconds\":30.0,\"wall_seconds\":40.0,\"explore_seconds\":3.0,\"fit_seconds\":25.5,\"eval_seconds\":1.5}"
        );
        let dir = std::env::temp_dir().join(format!("mead-timing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(crate::TIMING_FILE),
            format!("{json}\n{{\"round\":3}}\n"),
        )
        .unwrap();
        let err = read_timing(&dir).unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("missing field"),
            "{err}"
        );
        std::fs::write(dir.join(crate::TIMING_FILE), format!("{json}\n")).unwrap();
        let read = read_timing(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].fit_seconds, 25.5);
        assert_eq!(read[0].round_seconds, 30.0);
    }
}
