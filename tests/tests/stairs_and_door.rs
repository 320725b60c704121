//! MEAD on `crafting/stairs-and-door` (paper App. "Analysis of Assumptions"), with the count
//! model so that it runs in seconds: single-item behaviours mislead the planner on this task,
//! two-item behaviours do not (docs/mead.md, "Multi-item behaviours").
//!
//! Both arms run seeds 0..8 (a fixed rule, not a choice among measured seeds) with the same
//! 100k frames: `configs/crafting/stairs-and-door.toml` as shipped, and
//! `configs/crafting/stairs-and-door-single-item.toml` with its frames raised to match. A seed's
//! score is its mean success over the second half of its rounds (the environment's own reward
//! over 100 evaluation episodes a round), which one lucky or unlucky round does not decide. The
//! test asserts that two-item MEAD solves the task (mean score at least 0.8), that single-item
//! MEAD is misled on most seeds (mean score at most 0.5), and that the seed-paired gap is not
//! seed noise (its 95% lower confidence bound, Student's t with 7 degrees of freedom, is above
//! 0). The runs are deterministic, so the test gives the same numbers every time.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use mead_experiments::{Existing, ExperimentConfig, RunOptions, read_curve, run_seed};

/// The seeds of both arms.
const SEEDS: std::ops::Range<u64> = 0..8;
/// Frames of both arms (the two-item config's).
const FRAMES: u64 = 100_000;
/// Student's t, 97.5% quantile, for `SEEDS.len() - 1` = 7 degrees of freedom.
const T_975_7: f64 = 2.365;
const _: () = assert!(SEEDS.end - SEEDS.start == 8, "T_975_7 is for 8 seeds");

/// The mean success over the second half of the rounds of `config` run with `seed`.
fn second_half_success(config: &str, seed: u64) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/crafting")
        .join(config);
    let sets = vec![
        format!("seeds=[{seed}]"),
        format!("agent.total_frames={FRAMES}"),
    ];
    let config = ExperimentConfig::load(&path, &sets).expect("the config loads");
    assert_eq!(config.agents.agent.eval_episodes, 100);
    let out = std::env::temp_dir().join(format!(
        "mead-stairs-{}-{}-{seed}",
        std::process::id(),
        config.name
    ));
    let _ = std::fs::remove_dir_all(&out);
    let options = RunOptions {
        existing: Existing::Refuse,
        progress: false,
        ..RunOptions::new(&out)
    };
    run_seed(&config, seed, &options).expect("the run finishes");
    let curve = read_curve(&out.join(&config.name).join(seed.to_string())).expect("metrics");
    let _ = std::fs::remove_dir_all(&out);
    let half = &curve[curve.len() / 2..];
    assert!(!half.is_empty(), "{}: no rounds", config.name);
    half.iter().map(|&(_, success)| success).sum::<f64>() / half.len() as f64
}

#[test]
fn single_item_behaviours_mislead_mead_on_stairs_and_door_and_two_item_ones_do_not() {
    let arms = ["stairs-and-door.toml", "stairs-and-door-single-item.toml"];
    let jobs: Vec<(usize, u64)> = (0..arms.len())
        .flat_map(|arm| SEEDS.map(move |seed| (arm, seed)))
        .collect();
    let scores = Mutex::new(vec![[f64::NAN; 2]; SEEDS.count()]);
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..workers.min(jobs.len()) {
            scope.spawn(|| {
                while let Some(&(arm, seed)) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let score = second_half_success(arms[arm], seed);
                    scores.lock().unwrap()[(seed - SEEDS.start) as usize][arm] = score;
                }
            });
        }
    });
    let scores = scores.into_inner().unwrap();
    let n = scores.len() as f64;
    let mean = |f: &dyn Fn(&[f64; 2]) -> f64| scores.iter().map(f).sum::<f64>() / n;
    let (two, single) = (mean(&|s| s[0]), mean(&|s| s[1]));
    let gap = two - single;
    let variance = scores
        .iter()
        .map(|s| (s[0] - s[1] - gap).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    let lower = gap - T_975_7 * (variance / n).sqrt();
    let table: Vec<String> = SEEDS
        .zip(&scores)
        .map(|(seed, s)| format!("seed {seed}: two-item {:.3} single-item {:.3}", s[0], s[1]))
        .collect();
    let summary = format!(
        "{}\nmean: two-item {two:.3}, single-item {single:.3}, gap {gap:.3} (95% lower bound {lower:.3})",
        table.join("\n")
    );
    eprintln!("{summary}");
    assert!(
        two >= 0.8,
        "two-item MEAD does not solve the task:\n{summary}"
    );
    assert!(single <= 0.5, "single-item MEAD is not misled:\n{summary}");
    assert!(lower > 0.0, "the gap is within seed noise:\n{summary}");
}
