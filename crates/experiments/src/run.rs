//! Running one seed of an experiment into its run folder, and all seeds with their learning
//! curve.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use mead_agents::{RoundAgent, RoundMetrics, RoundReport, build_agent, setting_differences};
use mead_envs::{BehaviourSource, MapSource, TaskOptions};
use mead_low_level::{BehaviourKind, MapKind};

use crate::ExperimentError;
use crate::behaviours::learned_behaviours;
use crate::checkpoint::{find_checkpoint, write_checkpoint};
use crate::config::ExperimentConfig;
use crate::folder::{CONFIG_FILE, Existing, Found, METRICS_FILE, RunFolder};
use crate::graph::write_world_graph;
use crate::object_map::learned_map;
use crate::plot::{Curve, learning_curve_svg};
use crate::provenance::Provenance;
use crate::timing::TimingLine;

/// The learning-curve file of an experiment, across its seeds.
pub const CURVE_FILE: &str = "learning_curve.svg";

/// Where and how to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The root of the run folders (`runs/`).
    pub out: PathBuf,
    /// What to do with a run folder that exists.
    pub existing: Existing,
    /// Print a progress line per round to stderr.
    pub progress: bool,
    /// Stop after this many rounds in all (the folder stays resumable); `None` runs the
    /// whole budget.
    pub max_rounds: Option<u32>,
    /// The code this runs, recorded in the run folder (`provenance.jsonl`); `None` records
    /// nothing.
    pub provenance: Option<Provenance>,
}

impl RunOptions {
    /// Into `out`, refusing an existing folder, with progress lines, the whole budget.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            existing: Existing::Refuse,
            progress: true,
            max_rounds: None,
            provenance: None,
        }
    }
}

/// One line of `metrics.jsonl`: the round's deterministic numbers.
pub type MetricsLine = RoundMetrics;

/// Runs one seed; a resumed run replays its written rounds and checks they come out the same.
///
/// Whatever the task and the agent: the task builds its Ab-MDPs (on scripted behaviours, or
/// on behaviours learned first into the run folder) and the config builds its agent on
/// them. The Ab-MDPs are built before the folder is opened (for scripted behaviours), so a
/// real game that cannot start fails before anything is written.
pub fn run_seed(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
) -> Result<(), ExperimentError> {
    let spec = mead_envs::resolve(&config.task, &config.env)?;
    let pretrained = match &config.transfer.pretrain {
        Some(file) => Some(pretrain_stage(config, file, seed, opts)?),
        None => None,
    };
    let open = || {
        RunFolder::open(
            &config.seed_dir(&opts.out, seed),
            &config.to_toml(),
            opts.existing,
        )
    };
    // A learned stage writes into the run folder, so it is opened first.
    let learned_stage =
        config.behaviours.kind == BehaviourKind::Learned || config.map.kind == MapKind::Learned;
    let folder = if learned_stage { Some(open()?) } else { None };
    let behaviours = match (config.behaviours.kind, &folder) {
        (BehaviourKind::Learned, Some(folder)) => {
            learned_behaviours(config, &spec, seed, folder, opts.progress)?
        }
        _ => BehaviourSource::Scripted,
    };
    let map = match (config.map.kind, &folder) {
        (MapKind::Learned, Some(folder)) => {
            learned_map(config, &spec, seed, folder, opts.progress)?
        }
        _ => MapSource::HandCrafted,
    };
    let options = TaskOptions::new(0, config.agents.agent.k)
        .with_env(&config.env)
        .with_behaviours(behaviours)
        .with_map(map);
    let mut agent = build_agent(&config.agents, &spec.goal, seed, &mut |behaviour_seed| {
        let options = TaskOptions {
            behaviour_seed,
            ..options.clone()
        };
        Ok::<_, ExperimentError>(spec.build(&options)?)
    })?;
    let mut folder = match folder {
        Some(folder) => folder,
        None => open()?,
    };
    if let Some(provenance) = &opts.provenance {
        folder.record_provenance(provenance)?;
    }
    let written = written_rounds(&folder)?;
    let zero_shot = start(
        config,
        seed,
        &folder,
        &written,
        agent.as_mut(),
        pretrained.as_deref(),
    )?;
    if !drive(
        config,
        seed,
        opts,
        &mut folder,
        &written,
        agent.as_mut(),
        zero_shot,
    )? {
        return Ok(());
    }
    write_world_graph(config, seed, &folder, agent.as_mut())?;
    folder.finish()?;
    Ok(())
}

/// Runs the pre-training stage `file` for `seed` unless its run folder holds it finished
/// (continuing it if it stopped), and returns its last checkpoint; the stage is checked to
/// train what `config` fine-tunes before anything runs.
fn pretrain_stage(
    config: &ExperimentConfig,
    file: &Path,
    seed: u64,
    opts: &RunOptions,
) -> Result<PathBuf, ExperimentError> {
    let mut stage = ExperimentConfig::load(file, &[])?;
    // Its run folder holds one seed, as every seed's run folder does.
    stage.seeds = vec![seed];
    if stage.transfer.pretrain.is_some() {
        return Err(ExperimentError::Exists(format!(
            "{}: a pre-training stage fine-tunes from nothing itself (its [transfer] pretrain is set)",
            file.display()
        )));
    }
    check_stage(config, &stage, file)?;
    let dir = stage.seed_dir(&opts.out, seed);
    if RunFolder::inspect(&dir)? != Found::Done {
        if opts.progress {
            eprintln!(
                "[{} seed {seed}] pre-training stage {} into {}",
                config.name,
                file.display(),
                dir.display()
            );
        }
        let stage_opts = RunOptions {
            existing: Existing::Resume,
            max_rounds: None,
            ..opts.clone()
        };
        run_seed(&stage, seed, &stage_opts)?;
    }
    let path = dir.join(CONFIG_FILE);
    let on_disk = std::fs::read_to_string(&path).map_err(|e| ExperimentError::io(&path, e))?;
    if on_disk != stage.to_toml() {
        return Err(ExperimentError::Exists(format!(
            "{} holds a pre-training run with another config than {} resolves to; \
             rename one of them (the stage is never recomputed over an earlier run)",
            dir.display(),
            file.display()
        )));
    }
    // The header was written from that config, checked above to be the stage's.
    let Some((checkpoint, _)) = find_checkpoint(&dir)? else {
        return Err(ExperimentError::Exists(format!(
            "{} is finished but keeps no checkpoint (it predates them); run the stage again \
             with --restart",
            dir.display()
        )));
    };
    Ok(checkpoint)
}

/// Checks, before anything runs, that the pre-training stage `stage` (from `file`) trains
/// the agent and model `config` fine-tunes: the same agent kind, success model and
/// `[model]` settings (`[ppo]` for the PPO baseline); the error names the keys and both
/// values.
fn check_stage(
    config: &ExperimentConfig,
    stage: &ExperimentConfig,
    file: &Path,
) -> Result<(), ExperimentError> {
    let (ours, theirs) = (&config.agents, &stage.agents);
    let mut differs = Vec::new();
    for (key, a, b) in [
        ("agent.kind", &ours.agent.kind, &theirs.agent.kind),
        ("agent.model", &ours.agent.model, &theirs.agent.model),
    ] {
        if a != b {
            differs.push(format!("{key}: the stage's {b:?}, this run's {a:?}"));
        }
    }
    // The section that shapes the learned model (the others' keys are ignored: `[ppo]` is
    // the PPO baseline's network and learner, `[dreamer]` Dreamer's, `[model]` MEAD's).
    let (section, settings) = match ours.agent.kind.as_str() {
        "ppo" => ("ppo", setting_differences(&ours.ppo, &theirs.ppo)),
        "dreamer" => (
            "dreamer",
            setting_differences(&ours.dreamer, &theirs.dreamer),
        ),
        _ => ("model", setting_differences(&ours.model, &theirs.model)),
    };
    for (key, stage_value, value) in settings {
        differs.push(format!(
            "{section}.{key}: the stage's {stage_value}, this run's {value}"
        ));
    }
    if differs.is_empty() {
        return Ok(());
    }
    Err(ExperimentError::Exists(format!(
        "{}: the pre-training stage {} trains another model than this run fine-tunes: {}",
        config.name,
        file.display(),
        differs.join("; ")
    )))
}

/// The metric lines already in `folder`, by round.
fn written_rounds(folder: &RunFolder) -> Result<BTreeMap<u32, String>, ExperimentError> {
    let mut written = BTreeMap::new();
    for line in &folder.written {
        let m: MetricsLine = serde_json::from_str(line).map_err(|e| ExperimentError::Results {
            path: folder.dir().join(METRICS_FILE),
            message: e.to_string(),
        })?;
        written.insert(m.round, line.clone());
    }
    Ok(written)
}

/// Brings the freshly built `agent` to where its rounds start: a resumed run's checkpoint
/// when the agent can continue from one and the checkpoint's round is written (the rounds
/// after it are then replayed and checked), otherwise, for a fine-tuning run, the
/// pre-trained checkpoint. Returns whether the zero-shot round 0 is still to be played.
fn start(
    config: &ExperimentConfig,
    seed: u64,
    folder: &RunFolder,
    written: &BTreeMap<u32, String>,
    agent: &mut dyn RoundAgent,
    pretrained: Option<&Path>,
) -> Result<bool, ExperimentError> {
    if agent.resumable()
        && let Some((dir, header)) = find_checkpoint(folder.dir())?
        && header.resumable
        && written.contains_key(&header.round)
    {
        header.check_same_run(&dir, config, seed)?;
        agent.load(&dir)?;
        return Ok(false);
    }
    match pretrained {
        Some(dir) => {
            agent.transfer(dir)?;
            Ok(true)
        }
        None => Ok(false),
    }
}

/// Runs `agent`'s rounds (after the zero-shot round 0 when `zero_shot`) until its budget is
/// spent (true) or `opts.max_rounds` stopped it (false), appending each round to `folder`
/// (or, on resume, checking it against the written one) and checkpointing after it, with a
/// progress line per round.
fn drive(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
    folder: &mut RunFolder,
    written: &BTreeMap<u32, String>,
    agent: &mut dyn RoundAgent,
    zero_shot: bool,
) -> Result<bool, ExperimentError> {
    let started = Instant::now();
    let mut record_round = |agent: &dyn RoundAgent, report: RoundReport, round_start: Instant| {
        record(
            config,
            seed,
            opts,
            folder,
            agent,
            written,
            report,
            round_start,
            started,
        )
    };
    if zero_shot {
        let round_start = Instant::now();
        let report = agent.evaluate_now()?;
        record_round(agent, report, round_start)?;
    }
    let mut done = 0;
    while !agent.finished() {
        if opts.max_rounds.is_some_and(|max| done >= max) {
            return Ok(false);
        }
        done += 1;
        let round_start = Instant::now();
        let report = agent.run_round()?;
        record_round(agent, report, round_start)?;
    }
    Ok(true)
}

/// Appends `report`'s round to `folder` (on resume, checks it against the written line of
/// its round instead), checkpoints the agent after it, and prints its progress line.
#[allow(clippy::too_many_arguments)]
fn record(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
    folder: &mut RunFolder,
    agent: &dyn RoundAgent,
    written: &BTreeMap<u32, String>,
    report: RoundReport,
    round_start: Instant,
    started: Instant,
) -> Result<(), ExperimentError> {
    let rounds = config
        .agents
        .agent
        .total_frames
        .div_ceil(config.agents.agent.frames_per_round);
    let dir = folder.dir().to_path_buf();
    let line = serde_json::to_string(&report.metrics).expect("metrics serialize");
    let m = &report.metrics;
    if let Some(old) = written.get(&m.round) {
        if *old != line {
            let lost =
                serde_json::from_str::<MetricsLine>(old).is_ok_and(|m| m.interrupted_episodes > 0);
            let why = if lost {
                " (the first run lost episodes to the environment, so its rounds cannot be \
                     replayed exactly; start over with --restart)"
            } else {
                ""
            };
            return Err(ExperimentError::Resume(format!(
                "{}: round {} came out differently on resume{why}:\n  written: {old}\n  now:     {line}",
                dir.display(),
                m.round
            )));
        }
    } else {
        let t = &report.seconds;
        let timing = TimingLine {
            round: m.round,
            round_seconds: round_start.elapsed().as_secs_f64(),
            wall_seconds: started.elapsed().as_secs_f64(),
            explore_seconds: t.explore,
            fit_seconds: t.fit,
            eval_seconds: t.evaluate,
        }
        .to_json();
        let mut rows = String::new();
        for (i, e) in report.episodes.iter().enumerate() {
            rows.push_str(&format!(
                "{},{},{},{},{},{},{},{},{}\n",
                m.round,
                m.frames,
                i,
                e.seed,
                e.success,
                e.ret,
                e.frames,
                e.abstract_steps,
                e.unplanned_steps
            ));
        }
        folder.append_round(&line, &timing, &rows)?;
    }
    write_checkpoint(&dir, config, seed, m.round, m.frames, agent)?;
    if opts.progress {
        eprintln!(
            "[{} seed {seed}] {} round {}/{rounds} frames {}/{} success {:.2} accuracy {:.3} fit {} steps, {:.1}s",
            config.name,
            bar(m.frames, config.agents.agent.total_frames),
            m.round,
            m.frames,
            config.agents.agent.total_frames,
            m.eval_success,
            m.model_accuracy,
            m.fit_steps,
            round_start.elapsed().as_secs_f64()
        );
    }
    tracing::info!(name = %config.name, seed, round = m.round, frames = m.frames, success = m.eval_success, "round done");
    Ok(())
}

fn bar(done: u64, total: u64) -> String {
    let filled = ((done as f64 / total.max(1) as f64) * 20.0).round() as usize;
    format!(
        "[{}{}]",
        "#".repeat(filled.min(20)),
        "-".repeat(20 - filled.min(20))
    )
}

/// The (frames, success) curve of a finished or partial seed, from its metrics file.
pub fn read_curve(dir: &Path) -> Result<Curve, ExperimentError> {
    Ok(crate::report::read_metrics(dir)?
        .iter()
        .map(|m| (m.frames as f64, m.eval_success))
        .collect())
}

/// Writes `runs/<name>/learning_curve.svg` from the seeds that have metrics.
pub fn write_learning_curve(
    config: &ExperimentConfig,
    out: &Path,
) -> Result<PathBuf, ExperimentError> {
    let root = out.join(&config.name);
    let mut curves = Vec::new();
    let mut seeds = Vec::new();
    for &seed in &config.seeds {
        let dir = root.join(seed.to_string());
        if dir.join(METRICS_FILE).exists() {
            curves.push(read_curve(&dir)?);
            seeds.push(seed);
        }
    }
    let svg = learning_curve_svg(
        &format!("{} ({})", config.name, config.task),
        &seeds,
        &curves,
    );
    let path = root.join(CURVE_FILE);
    std::fs::write(&path, svg).map_err(|e| ExperimentError::io(&path, e))?;
    Ok(path)
}

/// Runs every seed in this process, then writes the learning curve. (The command line runs
/// each seed in a process of its own, because burn's random seed is per process.)
pub fn run_experiment(
    config: &ExperimentConfig,
    opts: &RunOptions,
) -> Result<PathBuf, ExperimentError> {
    for &seed in &config.seeds {
        run_seed(config, seed, opts)?;
    }
    write_learning_curve(config, &opts.out)
}
