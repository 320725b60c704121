//! Transfer: a fine-tuning run starts from its pre-training stage's last checkpoint (its data
//! and model), evaluates it first as round 0, and goes on; the stage runs once per seed and
//! is shared, never recomputed; a stage with another config or model is refused, naming it.

use std::path::{Path, PathBuf};

use mead_experiments::{
    DONE_FILE, ExperimentConfig, METRICS_FILE, MetricsLine, RunOptions, TIMING_FILE, run_seed,
};

/// A smoke-sized model shared by the stage and the targets.
const MODEL: &str = "[model]\nmin_steps = 20\nmax_steps = 60\nmax_batch = 256\nidentity_dim = 32\n";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-transfer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes the stage (Sandbox, `frames` frames) and a target fine-tuning on `task` into
/// `dir`, and returns the target's config.
fn files(dir: &Path, frames: u64, task: &str, model: &str) -> ExperimentConfig {
    std::fs::write(
        dir.join("stage.toml"),
        format!(
            "name = \"stage\"\ntask = \"minihack/sandbox\"\n[agent]\ntotal_frames = {frames}\n\
             frames_per_round = 300\neval_episodes = 3\n{MODEL}"
        ),
    )
    .unwrap();
    let target = dir.join(format!("{task}.toml"));
    std::fs::write(
        &target,
        format!(
            "name = \"to-{task}\"\ntask = \"minihack/{task}\"\n[agent]\ntotal_frames = 600\n\
             frames_per_round = 300\neval_episodes = 5\n[transfer]\npretrain = \"stage.toml\"\n{model}"
        ),
    )
    .unwrap();
    ExperimentConfig::load(&target, &[]).unwrap()
}

fn metrics(dir: &Path) -> Vec<MetricsLine> {
    std::fs::read_to_string(dir.join(METRICS_FILE))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn options(out: &Path) -> RunOptions {
    RunOptions {
        progress: false,
        ..RunOptions::new(out)
    }
}

#[test]
fn fine_tuning_starts_from_the_shared_stage_with_a_zero_shot_round() {
    let dir = temp("files");
    let out = dir.join("runs");
    let potion = files(&dir, 600, "levitate-potion", MODEL);
    // The stage run on its own first, one seed a process (as `cargo xtask experiment` runs
    // it: its config says `seeds = [0]`).
    let alone = ExperimentConfig::load(&dir.join("stage.toml"), &["seeds=[0]".into()]).unwrap();
    run_seed(&alone, 0, &options(&out)).unwrap();
    let stage = out.join("stage/0");
    assert!(stage.join(DONE_FILE).exists());
    let timing = std::fs::read_to_string(stage.join(TIMING_FILE)).unwrap();
    run_seed(&potion, 0, &options(&out)).unwrap();
    let pre = metrics(&stage);
    let fine = metrics(&out.join("to-levitate-potion/0"));
    assert_eq!(fine.len(), 3, "round 0 and two rounds of 300 frames");
    let zero = &fine[0];
    assert_eq!((zero.round, zero.frames, zero.fit_steps), (0, 0, 0));
    // Round 0 plans with the stage's model on the stage's data, before any new frame.
    let last = pre.last().unwrap();
    assert_eq!(
        (zero.transitions, zero.pairs),
        (last.transitions, last.pairs)
    );
    assert!(fine[1].transitions > zero.transitions && fine[1].frames >= 300);
    // Both targets share the stage: it is not run again (its wall-clock times stay).
    let metrics_before = std::fs::read_to_string(stage.join(METRICS_FILE)).unwrap();
    let wand = files(&dir, 600, "freeze-wand", MODEL);
    run_seed(&wand, 0, &options(&out)).unwrap();
    assert_eq!(
        std::fs::read_to_string(stage.join(TIMING_FILE)).unwrap(),
        timing
    );
    assert_eq!(
        std::fs::read_to_string(stage.join(METRICS_FILE)).unwrap(),
        metrics_before
    );
    assert_eq!(metrics(&out.join("to-freeze-wand/0"))[0].round, 0);
    // The stage file changed under the same name: refused, the earlier stage kept.
    let horn = files(&dir, 900, "freeze-horn", MODEL);
    let err = run_seed(&horn, 0, &options(&out)).unwrap_err().to_string();
    assert!(err.contains("another config"), "{err}");
    assert!(!out.join("to-freeze-horn").exists());
    assert_eq!(
        std::fs::read_to_string(stage.join(METRICS_FILE)).unwrap(),
        metrics_before
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_stage_that_trains_another_model_is_refused_before_anything_runs() {
    let dir = temp("model");
    let out = dir.join("runs");
    let wider = MODEL.replace("identity_dim = 32", "identity_dim = 48");
    let config = files(&dir, 600, "freeze-wand", &wider);
    let err = run_seed(&config, 0, &options(&out))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("model.identity_dim") && err.contains("32") && err.contains("48"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A learning baseline of `kind` with the settings `section` pre-trains on the Sandbox
/// (its stage section adding `stage_extra`), fine-tunes on Freeze-Wand from round 0, and a
/// fine-tuning run whose `section` is `other` (another model shape) is refused, naming `key`,
/// before anything runs.
fn baseline_fine_tunes(kind: &str, section: &str, stage_extra: &str, other: &str, key: &str) {
    let dir = temp(kind);
    let out = dir.join("runs");
    std::fs::write(
        dir.join("stage.toml"),
        format!(
            "name = \"{kind}-stage\"\ntask = \"minihack/sandbox\"\n[agent]\nkind = \"{kind}\"\n\
             total_frames = 1500\nframes_per_round = 1500\neval_episodes = 3\n{stage_extra}\n{section}"
        ),
    )
    .unwrap();
    let target = |name: &str, section: &str| {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(
            &path,
            format!(
                "name = \"{name}\"\ntask = \"minihack/freeze-wand\"\n[agent]\nkind = \"{kind}\"\n\
                 total_frames = 1500\nframes_per_round = 1500\neval_episodes = 3\n\
                 [transfer]\npretrain = \"stage.toml\"\n{section}"
            ),
        )
        .unwrap();
        ExperimentConfig::load(&path, &[]).unwrap()
    };
    let fine_name = format!("{kind}-fine");
    run_seed(&target(&fine_name, section), 0, &options(&out)).unwrap();
    assert!(out.join(format!("{kind}-stage/0")).join(DONE_FILE).exists());
    let fine = metrics(&out.join(&fine_name).join("0"));
    assert_eq!((fine[0].round, fine[0].frames), (0, 0));
    assert_eq!(fine.len(), 2);
    let other_name = format!("{kind}-other");
    let err = run_seed(&target(&other_name, other), 0, &options(&out))
        .unwrap_err()
        .to_string();
    assert!(err.contains(key), "{err}");
    assert!(!out.join(&other_name).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_ppo_baseline_fine_tunes_from_its_pre_trained_network() {
    let ppo = "[ppo]\nnum_envs = 2\nidentity_dim = 8\n[ppo.learner]\nn_steps = 32\n\
               n_minibatches = 2\nn_epochs = 2\n[ppo.learner.network.set_attention]\n\
               d_model = 16\nheads = 2\nlayers = 1\nff_dim = 32\n";
    let wider = ppo
        .replace("d_model = 16", "d_model = 32")
        .replace("ff_dim = 32", "ff_dim = 64");
    baseline_fine_tunes("ppo", ppo, "", &wider, "ppo.learner");
}

#[test]
fn the_dreamer_baseline_fine_tunes_from_its_reward_free_pre_trained_world_model() {
    let dreamer = "[dreamer]\nidentity_dim = 8\n[dreamer.learner]\nsize = \"tiny\"\nstoch = 8\n\
                   classes = 8\nbins = 63\nbatch_size = 4\nbatch_length = 16\n\
                   train_ratio = 16.0\nprefill = 100\nhorizon = 5\nimagination_starts = 32\n\
                   [dreamer.learner.encoder]\nd_model = 16\nheads = 2\nlayers = 1\nff_dim = 32\n";
    // The stage explores on the count reward alone, as the paper pre-trains Dreamer.
    let bigger = dreamer.replace("size = \"tiny\"", "size = \"xs\"");
    baseline_fine_tunes(
        "dreamer",
        dreamer,
        "reward = \"count\"",
        &bigger,
        r#""size":"xs""#,
    );
}
