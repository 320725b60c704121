//! `model.backend = "ndarray"`: where the build has burn's NdArray backend (`cargo test -p
//! mead-tests --features ndarray`), the smoke experiment runs on it end to end; where it does
//! not, the config is refused before any work, naming the key and the feature.

use std::path::Path;

use mead_experiments::{
    Existing, ExperimentConfig, METRICS_FILE, MetricsLine, RunOptions, run_experiment,
};

#[test]
fn the_smoke_experiment_runs_on_ndarray_or_is_refused_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke.toml");
    let sets = [
        "agent.model=\"attention\"".to_string(),
        "model.backend=\"ndarray\"".to_string(),
    ];
    let loaded = ExperimentConfig::load(&path, &sets);
    if !cfg!(feature = "ndarray") {
        let message = format!("{:#}", loaded.expect_err("ndarray is not in this build"));
        assert!(
            message.contains("backend") && message.contains("--features ndarray"),
            "{message}"
        );
        return;
    }
    let config = loaded.expect("the smoke config loads on ndarray");
    let out = std::env::temp_dir().join(format!("mead-ndarray-smoke-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let options = RunOptions {
        existing: Existing::Refuse,
        progress: false,
        ..RunOptions::new(&out)
    };
    run_experiment(&config, &options).expect("the smoke run on ndarray");
    let metrics = std::fs::read_to_string(out.join("smoke").join("0").join(METRICS_FILE)).unwrap();
    let lines: Vec<MetricsLine> = metrics
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2, "two rounds");
    for line in &lines {
        assert!(line.fit_steps > 0, "{line:?}");
        assert!((0.0..=1.0).contains(&line.eval_success), "{line:?}");
        assert!((0.0..=1.0).contains(&line.model_accuracy), "{line:?}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
