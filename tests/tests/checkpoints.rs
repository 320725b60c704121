//! Checkpoints: an agent loaded from one plays the uninterrupted run's next round exactly; a
//! run stopped mid-way resumes from its checkpoint (without replaying the rounds before it)
//! into the same files; a checkpoint of another task or model shape is refused, naming both.

use std::path::{Path, PathBuf};

use mead_agents::{RoundAgent, build_agent};
use mead_envs::TaskOptions;
use mead_experiments::{
    CHECKPOINT_DIR, EPISODES_FILE, Existing, ExperimentConfig, METRICS_FILE, RunOptions,
    find_checkpoint, run_seed,
};

/// A few small rounds of MEAD on the lite Freeze-Wand (an exploration episode runs across
/// most round ends: rounds of 300 frames).
const CONFIG: &str = r#"
name = "ckpt"
task = "minihack/freeze-wand"
seeds = [0]
[agent]
total_frames = 1200
frames_per_round = 300
eval_episodes = 10
[model]
min_steps = 20
max_steps = 80
max_batch = 256
identity_dim = 32
"#;

fn config(sets: &[&str]) -> ExperimentConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    ExperimentConfig::from_str_with(CONFIG, "checkpoints.rs", &sets).unwrap()
}

fn agent(config: &ExperimentConfig, seed: u64) -> Box<dyn RoundAgent> {
    let spec = mead_envs::resolve(&config.task, &config.env).unwrap();
    build_agent(&config.agents, &spec.goal, seed, &mut |behaviour_seed| {
        Ok::<_, mead_experiments::ExperimentError>(
            spec.build(&TaskOptions::new(behaviour_seed, config.agents.agent.k))?,
        )
    })
    .unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_loaded_checkpoint_plays_the_next_round_of_the_uninterrupted_run() {
    for model in ["attention", "count"] {
        let config = config(&[&format!("agent.model=\"{model}\"")]);
        let mut whole = agent(&config, 3);
        let reports: Vec<_> = (0..3).map(|_| whole.run_round().unwrap()).collect();
        for stop in [1, 2] {
            let dir = temp(&format!("{model}-{stop}"));
            let mut first = agent(&config, 3);
            for _ in 0..stop {
                first.run_round().unwrap();
            }
            first.save(&dir).unwrap();
            drop(first);
            let mut resumed = agent(&config, 3);
            assert!(resumed.resumable(), "{model}");
            resumed.load(&dir).unwrap();
            let next = resumed.run_round().unwrap();
            let want = &reports[stop];
            assert_eq!(next.metrics, want.metrics, "{model}, after round {stop}");
            assert_eq!(next.episodes, want.episodes, "{model}, after round {stop}");
            // Loading twice, or into an agent that has run, is refused.
            let err = resumed.load(&dir).unwrap_err().to_string();
            assert!(err.contains("freshly built"), "{err}");
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}

#[test]
fn a_stopped_run_resumes_from_its_checkpoint_into_the_same_files() {
    let config = config(&[]);
    let (a, b) = (temp("whole"), temp("stopped"));
    let opts = |out: &Path, existing, max_rounds| RunOptions {
        existing,
        progress: false,
        max_rounds,
        ..RunOptions::new(out)
    };
    run_seed(&config, 0, &opts(&a, Existing::Refuse, None)).unwrap();
    run_seed(&config, 0, &opts(&b, Existing::Refuse, Some(2))).unwrap();
    let dir = b.join("ckpt/0");
    let (ckpt, header) = find_checkpoint(&dir).unwrap().unwrap();
    assert_eq!(ckpt, dir.join(CHECKPOINT_DIR));
    assert_eq!((header.round, header.resumable), (2, true));
    // Rounds before the checkpoint are not replayed: a round 1 edited on disk goes unnoticed
    // (a replay would refuse it), and the run goes on from round 3.
    let metrics = std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
    let edited = metrics.replacen("\"round\":1,", "\"round\":1,\"edited\":0,", 1);
    std::fs::write(dir.join(METRICS_FILE), &edited).unwrap();
    run_seed(&config, 0, &opts(&b, Existing::Resume, None)).unwrap();
    let read = |root: &Path, file: &str| std::fs::read_to_string(root.join("ckpt/0").join(file));
    let (whole, resumed) = (
        read(&a, METRICS_FILE).unwrap(),
        read(&b, METRICS_FILE).unwrap(),
    );
    assert_eq!(
        whole.lines().skip(1).collect::<Vec<_>>(),
        resumed.lines().skip(1).collect::<Vec<_>>()
    );
    assert_eq!(
        read(&a, EPISODES_FILE).unwrap(),
        read(&b, EPISODES_FILE).unwrap()
    );
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn a_checkpoint_of_another_task_or_model_shape_is_refused_naming_both() {
    let config = config(&[]);
    let out = temp("refused");
    let opts = RunOptions {
        progress: false,
        max_rounds: Some(1),
        ..RunOptions::new(&out)
    };
    run_seed(&config, 0, &opts).unwrap();
    let (dir, header) = find_checkpoint(&out.join("ckpt/0")).unwrap().unwrap();
    let other_task = self::config(&["task=\"minihack/freeze-horn\""]);
    let err = header
        .check_same_run(&dir, &other_task, 0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("minihack/freeze-wand") && err.contains("minihack/freeze-horn"),
        "{err}"
    );
    let wider = self::config(&["model.identity_dim=48"]);
    let err = agent(&wider, 0).load(&dir).unwrap_err().to_string();
    assert!(
        err.contains("identity_dim") && err.contains("32") && err.contains("48"),
        "{err}"
    );
    let err = agent(&config, 1).load(&dir).unwrap_err().to_string();
    assert!(err.contains("seed 0") && err.contains("seed is 1"), "{err}");
    std::fs::remove_dir_all(&out).unwrap();
}
