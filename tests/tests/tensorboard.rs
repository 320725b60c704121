//! The run folder's TensorBoard event files, read back by TensorBoard's own reader
//! (`EventAccumulator`, the loader behind `tensorboard --logdir`): every seed's success curve
//! is the one `learning_curve.svg` draws, each round once after a resume, and behaviour
//! learning's curve is the one `behaviour_learning.csv` holds. TensorBoard is in the
//! project's Python environment (`cargo xtask setup-minihack`); without it the test says so and
//! passes, unless `MEAD_REQUIRE_REAL=1` (CI sets it).

use std::path::{Path, PathBuf};
use std::process::Command;

use mead_envs::minihack::nle::find_python;
use mead_experiments::{
    BEHAVIOUR_CURVE_FILE, BEHAVIOUR_EVENTS_FILE, Existing, ExperimentConfig, METRICS_FILE,
    RunOptions, TENSORBOARD_FILE, read_curve, read_timing, run_seed,
};

/// Prints every scalar tag of an event folder as JSON: {tag: [[step, value], ...]}.
const READ_BACK: &str = r#"
import json, sys
from tensorboard.backend.event_processing import event_accumulator as ea
acc = ea.EventAccumulator(sys.argv[1], size_guidance={ea.SCALARS: 0})
acc.Reload()
print(json.dumps({t: [[e.step, e.value] for e in acc.Scalars(t)] for t in acc.Tags()["scalars"]}))
"#;

/// The scalars TensorBoard reads from `dir`, or `None` (with the reason printed) when no
/// Python with TensorBoard is found and `MEAD_REQUIRE_REAL` is unset.
fn tensorboard_scalars(dir: &Path) -> Option<serde_json::Value> {
    let (python, tried) = find_python(None);
    let out = Command::new(&python)
        .arg("-c")
        .arg(READ_BACK)
        .arg(dir)
        .output();
    match out {
        Ok(o) if o.status.success() => {
            Some(serde_json::from_slice(&o.stdout).expect("the reader prints JSON"))
        }
        other => {
            let why = match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr).into_owned(),
                Err(e) => e.to_string(),
            };
            assert!(
                std::env::var_os("MEAD_REQUIRE_REAL").is_none(),
                "MEAD_REQUIRE_REAL is set, but TensorBoard's reader did not run with {} (tried {tried:?}; `cargo xtask setup-minihack` installs it): {why}",
                python.display()
            );
            eprintln!("skipped: no Python with TensorBoard (tried {tried:?}): {why}");
            None
        }
    }
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-tensorboard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn tensorboard_reads_back_the_success_curve_once_per_round_after_a_resume() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke.toml");
    let sets = [
        "agent.model=count".to_owned(),
        "agent.total_frames=1200".to_owned(),
    ];
    let config = ExperimentConfig::load(&path, &sets).unwrap();
    let out = out_dir("rounds");
    let mut opts = RunOptions {
        progress: false,
        max_rounds: Some(2),
        ..RunOptions::new(&out)
    };
    // Two rounds, stopped; then resumed to the end (the first two replayed, not rewritten).
    run_seed(&config, 0, &opts).unwrap();
    opts.max_rounds = None;
    opts.existing = Existing::Resume;
    run_seed(&config, 0, &opts).unwrap();
    let dir = config.seed_dir(&out, 0);
    assert!(dir.join(TENSORBOARD_FILE).exists());
    let Some(scalars) = tensorboard_scalars(&dir) else {
        return;
    };
    let curve = read_curve(&dir).unwrap();
    assert_eq!(curve.len(), 4, "{}", dir.join(METRICS_FILE).display());
    let success = scalars["metrics/eval_success"].as_array().unwrap();
    assert_eq!(success.len(), curve.len(), "{scalars}");
    for (point, (frames, value)) in success.iter().zip(&curve) {
        assert_eq!(point[0].as_f64().unwrap(), *frames);
        assert_eq!(point[1].as_f64().unwrap(), f64::from(*value as f32));
    }
    let timing = read_timing(&dir).unwrap();
    let fit = scalars["timing/fit_seconds"].as_array().unwrap();
    assert_eq!(fit.len(), timing.len());
    for (point, line) in fit.iter().zip(&timing) {
        assert_eq!(
            point[1].as_f64().unwrap(),
            f64::from(line.fit_seconds as f32)
        );
    }
    for tag in [
        "metrics/model_accuracy",
        "metrics/unique_transitions",
        "timing/round_seconds",
    ] {
        assert!(scalars.get(tag).is_some(), "{tag} missing: {scalars}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn tensorboard_reads_back_the_behaviour_learning_curve() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke-learned.toml");
    let config = ExperimentConfig::load(&path, &[]).unwrap();
    let out = out_dir("behaviours");
    let opts = RunOptions {
        progress: false,
        ..RunOptions::new(&out)
    };
    run_seed(&config, 0, &opts).unwrap();
    let dir = config.seed_dir(&out, 0);
    assert!(dir.join(BEHAVIOUR_EVENTS_FILE).exists());
    let Some(scalars) = tensorboard_scalars(&dir) else {
        return;
    };
    let csv = std::fs::read_to_string(dir.join(BEHAVIOUR_CURVE_FILE)).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let rate = scalars["behaviours/success_rate"].as_array().unwrap();
    assert_eq!(rate.len(), rows.len(), "one point per PPO update");
    for (point, row) in rate.iter().zip(&rows) {
        // frames, then the rate (the CSV rounds it to 4 decimals).
        assert_eq!(point[0].as_f64().unwrap(), row[1]);
        assert!(
            (point[1].as_f64().unwrap() - row[4]).abs() < 1e-4,
            "{point} {row:?}"
        );
    }
    // The rounds' file is beside it, read as the same run.
    assert!(scalars.get("metrics/eval_success").is_some());
    std::fs::remove_dir_all(&out).unwrap();
}
