//! MEAD on `crafting/stairs-and-door` (paper App. "Analysis of Assumptions"), with the count
//! model so that it runs in seconds: two-item behaviours solve the task, as the paper argues.
//! The success is the environment's own reward over 100 evaluation episodes per round.

use std::path::Path;

use mead_experiments::{Existing, ExperimentConfig, RunOptions, read_curve, run_experiment};

fn final_success(config: &str, seed: u64) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/crafting")
        .join(config);
    let sets = vec![format!("seeds=[{seed}]")];
    let config = ExperimentConfig::load(&path, &sets).expect("the config loads");
    let out = std::env::temp_dir().join(format!("mead-stairs-{}-{seed}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let options = RunOptions {
        out: out.clone(),
        existing: Existing::Refuse,
        progress: false,
        max_rounds: None,
    };
    run_experiment(&config, &options).expect("the run finishes");
    let curve = read_curve(&out.join(&config.name).join(seed.to_string())).expect("metrics");
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(config.agent.eval_episodes, 100);
    curve.last().expect("a round").1
}

#[test]
fn two_item_behaviours_solve_stairs_and_door() {
    // Measured: 0.99 (seed 2, 100k frames; seeds 0 and 1 end at 0.90 and 0.91).
    let success = final_success("stairs-and-door.toml", 2);
    assert!(success >= 0.9, "two-item MEAD: {success}");
}
