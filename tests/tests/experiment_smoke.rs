//! A smoke-sized experiment end to end (configs/smoke.toml): the run folder's files and their
//! schema, determinism (same config and seed, same metrics.jsonl), and refusing, resuming and
//! restarting an existing run folder; and the baselines' runs (configs/smoke-ppo.toml,
//! configs/smoke-dreamer.toml).

use std::path::{Path, PathBuf};

use mead_experiments::{
    CHECKPOINT_DIR, CONFIG_FILE, CURVE_FILE, DONE_FILE, DREAMER_DIR, EPISODES_FILE,
    EPISODES_HEADER, Existing, ExperimentConfig, GRAPH_FILE, METRICS_FILE, MetricsLine, PPO_DIR,
    RunOptions, TIMING_FILE, run_experiment, run_seed,
};
use mead_low_level::{DREAMER_FILE, PPO_FILE};

fn smoke(sets: &[&str]) -> ExperimentConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke.toml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    ExperimentConfig::load(&path, &sets).expect("the smoke config loads")
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-smoke-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn options(out: &Path, existing: Existing) -> RunOptions {
    RunOptions {
        existing,
        progress: false,
        ..RunOptions::new(out)
    }
}

#[test]
fn a_smoke_run_writes_every_file_with_its_schema() {
    for model in ["count", "attention"] {
        let out = out_dir(model);
        let config = smoke(&[&format!("agent.model=\"{model}\"")]);
        let curve = run_experiment(&config, &options(&out, Existing::Refuse)).unwrap();
        assert_eq!(curve, out.join("smoke").join(CURVE_FILE));
        let svg = std::fs::read_to_string(&curve).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("polyline"));
        let dir = out.join("smoke").join("0");
        for file in [
            CONFIG_FILE,
            METRICS_FILE,
            TIMING_FILE,
            EPISODES_FILE,
            GRAPH_FILE,
            DONE_FILE,
        ] {
            assert!(dir.join(file).exists(), "{model}: {file} missing");
        }
        let resolved = std::fs::read_to_string(dir.join(CONFIG_FILE)).unwrap();
        assert_eq!(
            ExperimentConfig::from_str_with(&resolved, "saved", &[]).unwrap(),
            config
        );
        let metrics = std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
        let lines: Vec<MetricsLine> = metrics
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 2, "{model}: 600 frames in rounds of 300");
        for (i, m) in lines.iter().enumerate() {
            assert_eq!(m.round as usize, i + 1);
            assert!(m.frames >= 300 * (i as u64 + 1) && (0.0..=1.0).contains(&m.eval_success));
            assert!((0.0..=1.0).contains(&m.model_accuracy) && m.pairs > 0 && m.transitions > 0);
        }
        assert!(lines[1].eval_frames > lines[0].eval_frames);
        let timing = std::fs::read_to_string(dir.join(TIMING_FILE)).unwrap();
        assert_eq!(timing.lines().count(), 2);
        let episodes = std::fs::read_to_string(dir.join(EPISODES_FILE)).unwrap();
        let rows: Vec<&str> = episodes.lines().collect();
        assert_eq!(rows[0], EPISODES_HEADER);
        assert_eq!(rows.len(), 1 + 2 * 5, "five evaluation episodes per round");
        assert!(rows[1..].iter().all(|r| r.split(',').count() == 9));
        let dot = std::fs::read_to_string(dir.join(GRAPH_FILE)).unwrap();
        assert!(dot.starts_with("digraph"), "{dot}");
        std::fs::remove_dir_all(&out).unwrap();
    }
}

#[test]
fn the_same_config_and_seed_give_identical_metrics() {
    let config = smoke(&["agent.model=\"attention\""]);
    let a = out_dir("det-a");
    let b = out_dir("det-b");
    run_seed(&config, 0, &options(&a, Existing::Refuse)).unwrap();
    run_seed(&config, 0, &options(&b, Existing::Refuse)).unwrap();
    let read = |d: &Path| std::fs::read_to_string(d.join("smoke/0").join(METRICS_FILE)).unwrap();
    assert_eq!(read(&a), read(&b));
    let read_eps =
        |d: &Path| std::fs::read_to_string(d.join("smoke/0").join(EPISODES_FILE)).unwrap();
    assert_eq!(read_eps(&a), read_eps(&b));
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn an_existing_run_is_refused_resumed_or_restarted_never_overwritten() {
    let config = smoke(&["agent.model=\"count\""]);
    let out = out_dir("resume");
    let dir = out.join("smoke/0");
    run_seed(&config, 0, &options(&out, Existing::Refuse)).unwrap();
    let full = std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
    // A finished run is refused, even with --resume.
    let err = run_seed(&config, 0, &options(&out, Existing::Refuse))
        .unwrap_err()
        .to_string();
    assert!(err.contains("finished"), "{err}");
    // Simulate a run killed after its first round, mid-way through writing the second.
    std::fs::remove_file(dir.join(DONE_FILE)).unwrap();
    let first = full.lines().next().unwrap();
    std::fs::write(
        dir.join(METRICS_FILE),
        format!("{first}\n{{\"round\":2,\"fr"),
    )
    .unwrap();
    let err = run_seed(&config, 0, &options(&out, Existing::Refuse))
        .unwrap_err()
        .to_string();
    assert!(err.contains("--resume"), "{err}");
    run_seed(&config, 0, &options(&out, Existing::Resume)).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap(),
        full
    );
    // Resuming with another config is refused.
    std::fs::remove_file(dir.join(DONE_FILE)).unwrap();
    let other = smoke(&["agent.model=\"count\"", "agent.k=4"]);
    let err = run_seed(&other, 0, &options(&out, Existing::Resume))
        .unwrap_err()
        .to_string();
    assert!(err.contains("another config"), "{err}");
    run_seed(&other, 0, &options(&out, Existing::Restart)).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

/// Runs the baseline smoke config `file` (run name `name`) twice and checks its files, its
/// metrics and that the two runs agree exactly; `saved` is the learner's file in the
/// checkpoint folder.
fn baseline_smoke_run(file: &str, name: &str, saved: &Path) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(file);
    let config = ExperimentConfig::load(&path, &[]).expect("the smoke config loads");
    let a = out_dir(&format!("{name}-a"));
    let b = out_dir(&format!("{name}-b"));
    let curve = run_experiment(&config, &options(&a, Existing::Refuse)).unwrap();
    assert!(curve.exists());
    run_seed(&config, 0, &options(&b, Existing::Refuse)).unwrap();
    let dir = a.join(name).join("0");
    for file in [
        CONFIG_FILE,
        METRICS_FILE,
        TIMING_FILE,
        EPISODES_FILE,
        DONE_FILE,
    ] {
        assert!(dir.join(file).exists(), "{file} missing");
    }
    assert!(dir.join(CHECKPOINT_DIR).join(saved).exists(), "{saved:?}");
    let metrics = std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
    let lines: Vec<MetricsLine> = metrics
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2, "3000 frames in rounds of 1500");
    for (i, m) in lines.iter().enumerate() {
        assert_eq!(m.round as usize, i + 1);
        assert!(m.frames >= 1500 * (i as u64 + 1) && (0.0..=1.0).contains(&m.eval_success));
        assert!(m.transitions > 0 && m.explore_episodes > 0 && m.fit_steps > 0);
        assert_eq!((m.model_accuracy, m.pairs), (0.0, 0));
    }
    assert!(lines[1].eval_frames > lines[0].eval_frames);
    let episodes = std::fs::read_to_string(dir.join(EPISODES_FILE)).unwrap();
    assert_eq!(
        episodes.lines().count(),
        1 + 2 * 3,
        "three evaluation episodes per round"
    );
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(name).join("0").join(f)).unwrap();
    assert_eq!(read(&a, METRICS_FILE), read(&b, METRICS_FILE));
    assert_eq!(read(&a, EPISODES_FILE), read(&b, EPISODES_FILE));
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn a_ppo_baseline_smoke_run_writes_its_files_and_repeats_exactly() {
    baseline_smoke_run(
        "smoke-ppo.toml",
        "smoke-ppo",
        &Path::new(PPO_DIR).join(PPO_FILE),
    );
}

#[test]
fn a_dreamer_baseline_smoke_run_writes_its_files_and_repeats_exactly() {
    baseline_smoke_run(
        "smoke-dreamer.toml",
        "smoke-dreamer",
        &Path::new(DREAMER_DIR).join(DREAMER_FILE),
    );
}

#[test]
fn a_learned_behaviours_smoke_run_writes_its_curve_and_policy_and_repeats_exactly() {
    use mead_experiments::{
        BEHAVIOUR_CURVE_FILE, BEHAVIOUR_CURVE_HEADER, BEHAVIOUR_KINDS_FILE, BEHAVIOUR_POLICY_DIR,
        BEHAVIOUR_SVG_FILE,
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke-learned.toml");
    let config = ExperimentConfig::load(&path, &[]).expect("the learned smoke config loads");
    let a = out_dir("learned-a");
    let b = out_dir("learned-b");
    run_experiment(&config, &options(&a, Existing::Refuse)).unwrap();
    run_seed(&config, 0, &options(&b, Existing::Refuse)).unwrap();
    let dir = a.join("smoke-learned/0");
    for file in [
        BEHAVIOUR_CURVE_FILE,
        BEHAVIOUR_KINDS_FILE,
        BEHAVIOUR_SVG_FILE,
        METRICS_FILE,
        DONE_FILE,
    ] {
        assert!(dir.join(file).exists(), "{file} missing");
    }
    assert!(dir.join(BEHAVIOUR_POLICY_DIR).join(PPO_FILE).exists());
    let curve = std::fs::read_to_string(dir.join(BEHAVIOUR_CURVE_FILE)).unwrap();
    assert!(curve.starts_with(BEHAVIOUR_CURVE_HEADER));
    // 8192 frames in rollouts of 2 x 64 = 128: 64 updates, each with its attempts counted.
    let rows: Vec<Vec<f64>> = curve
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 64);
    assert!(
        rows.iter()
            .all(|r| r[2] > 0.0 && (0.0..=1.0).contains(&r[4]))
    );
    assert_eq!(rows.last().unwrap()[1], 8192.0);
    let kinds = std::fs::read_to_string(dir.join(BEHAVIOUR_KINDS_FILE)).unwrap();
    assert!(kinds.contains("in_world,standing_on,"), "{kinds}");
    for file in [BEHAVIOUR_CURVE_FILE, BEHAVIOUR_KINDS_FILE, METRICS_FILE] {
        let (x, y) = (
            std::fs::read_to_string(dir.join(file)).unwrap(),
            std::fs::read_to_string(b.join("smoke-learned/0").join(file)).unwrap(),
        );
        assert_eq!(x, y, "{file} differs between two runs of one seed");
    }
    // A run killed after behaviour learning resumes with the trained policy, loaded, and
    // replays the same rounds.
    std::fs::remove_file(dir.join(DONE_FILE)).unwrap();
    run_seed(&config, 0, &options(&a, Existing::Resume)).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap(),
        std::fs::read_to_string(b.join("smoke-learned/0").join(METRICS_FILE)).unwrap()
    );
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}
