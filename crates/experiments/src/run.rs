//! Running one seed of an experiment into its run folder, and all seeds with their learning
//! curve.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use mead_abstraction::rng::component_rng;
use mead_abstraction::{AbMdp, AbstractState, Behaviours, Env, Goal, ObjectMap};
use mead_agents::{
    AttentionLearner, CountLearner, ExplorerKind, Learner, MeadAgent, MeadConfig, PpoAgent,
    PpoAgentConfig, RoundAgent, RoundMetrics,
};
use mead_planners::{DijkstraConfig, MctsConfig, extract_world_graph};
use rand_chacha::rand_core::Rng as _;

use crate::ExperimentError;
use crate::behaviours::{behaviour_policy, learned_abmdp, minihack_policy_input};
use crate::config::{AgentKind, BehaviourKind, ExperimentConfig, ExplorerChoice, ModelKind};
use crate::folder::{Existing, GRAPH_FILE, METRICS_FILE, RunFolder};
use crate::plot::{Curve, learning_curve_svg};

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
}

/// One line of `metrics.jsonl`: the round's deterministic numbers.
pub type MetricsLine = RoundMetrics;

/// The agent settings of a config.
pub fn mead_config(config: &ExperimentConfig) -> MeadConfig {
    let m = &config.mcts;
    MeadConfig {
        total_frames: config.agent.total_frames,
        frames_per_round: config.agent.frames_per_round,
        eval_episodes: config.agent.eval_episodes,
        explorer: match config.agent.explorer {
            ExplorerChoice::Mcts => ExplorerKind::Mcts(MctsConfig {
                simulations: m.simulations,
                depth: m.depth,
                valid_edge: m.valid_edge,
                random_behaviour: m.random_behaviour,
                epsilon: m.epsilon,
                exploration: m.exploration,
            }),
            ExplorerChoice::Random => ExplorerKind::Random,
        },
        dijkstra: DijkstraConfig {
            min_prob: config.dijkstra.min_prob,
            max_expansions: config.dijkstra.max_expansions,
        },
        episode_memory: config.agent.episode_memory,
    }
}

/// The learner of a config.
pub fn learner(
    config: &ExperimentConfig,
    num_attributes: usize,
    seed: u64,
) -> Result<Box<dyn Learner>, ExperimentError> {
    Ok(match config.agent.model {
        ModelKind::Count => {
            Box::new(CountLearner::new(config.count.rho_epsilon).with_unseen(config.count.unseen))
        }
        ModelKind::Attention => Box::new(
            AttentionLearner::with_embedder(
                crate::model::attention_config(&config.model),
                num_attributes,
                seed,
                crate::model::identity_embedder(&config.model),
            )
            .map_err(|e| ExperimentError::Agent(e.to_string()))?,
        ),
    })
}

/// Runs one seed; a resumed run replays its written rounds and checks they come out the same.
pub fn run_seed(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
) -> Result<(), ExperimentError> {
    // The environments first: a real game that cannot start fails before anything is written.
    let spec =
        mead_envs::lookup(&config.task).map_err(|e| ExperimentError::Config(e.to_string()))?;
    let k = config.agent.k;
    let built = |e: mead_envs::RegistryError| ExperimentError::Agent(e.to_string());
    if config.agent.kind == AgentKind::Ppo {
        // The evaluation Ab-MDP, then one per training copy, each with its own behaviour seed.
        let mut seeds = component_rng(seed, "ppo-baseline/behaviour-seeds");
        let mut next = || seeds.next_u64();
        let copies = config.ppo.num_envs;
        if spec.crafting_task().is_some() {
            let eval = spec.make_crafting_abmdp(next(), k, 1).map_err(built)?;
            let train = (0..copies)
                .map(|_| spec.make_crafting_abmdp(next(), k, 1).map_err(built))
                .collect::<Result<_, _>>()?;
            return run_ppo(config, seed, opts, train, eval);
        }
        let bridge = config.env.bridge();
        let eval = spec.make_abmdp_with(next(), k, &bridge).map_err(built)?;
        let train = (0..copies)
            .map(|_| spec.make_abmdp_with(next(), k, &bridge).map_err(built))
            .collect::<Result<_, _>>()?;
        return run_ppo(config, seed, opts, train, eval);
    }
    let mut seeds = component_rng(seed, "behaviour-seeds");
    let (s1, s2) = (seeds.next_u64(), seeds.next_u64());
    let open = || {
        RunFolder::open(
            &seed_dir(config, seed, opts),
            &config.to_toml(),
            opts.existing,
        )
    };
    if spec.crafting_task().is_some() {
        let items = config.env.behaviour_items;
        let explore = spec.make_crafting_abmdp(s1, k, items).map_err(built)?;
        let eval = spec.make_crafting_abmdp(s2, k, items).map_err(built)?;
        return run_agent(config, seed, opts, open()?, explore, eval, &spec.goal);
    }
    let bridge = config.env.bridge();
    if config.behaviours.kind == BehaviourKind::Learned {
        let task = spec
            .minihack_task()
            .expect("validated: a MiniHack-lite task");
        let folder = open()?;
        let input = Arc::new(minihack_policy_input(config, task));
        let policy = behaviour_policy(config, task, &input, seed, &folder, opts.progress)?;
        let make = |s| learned_abmdp(config, &spec, &policy, &input, s);
        let (explore, eval) = (make(s1)?, make(s2)?);
        return run_agent(config, seed, opts, folder, explore, eval, &spec.goal);
    }
    let explore = spec.make_abmdp_with(s1, k, &bridge).map_err(built)?;
    let eval = spec.make_abmdp_with(s2, k, &bridge).map_err(built)?;
    run_agent(config, seed, opts, open()?, explore, eval, &spec.goal)
}

/// The run folder of one seed: `<out>/<name>/<seed>`.
fn seed_dir(config: &ExperimentConfig, seed: u64, opts: &RunOptions) -> PathBuf {
    opts.out.join(&config.name).join(seed.to_string())
}

/// Runs MEAD on two Ab-MDPs of one task (exploration, evaluation) into the seed's run folder.
fn run_agent<E, M, B>(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
    mut folder: RunFolder,
    explore: AbMdp<E, M, B>,
    eval: AbMdp<E, M, B>,
    goal: &Goal,
) -> Result<(), ExperimentError>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
{
    let num_attributes = explore.map().attributes().len();
    let learner = learner(config, num_attributes, seed)?;
    let mut agent = MeadAgent::new(
        explore,
        eval,
        learner,
        mead_config(config),
        goal.clone(),
        seed,
    )
    .map_err(|e| ExperimentError::Agent(e.to_string()))?;
    drive(config, seed, opts, &mut folder, &mut agent)?;
    let start: AbstractState = agent
        .sample_start()
        .map_err(|e| ExperimentError::Agent(e.to_string()))?;
    let abmdp = agent.explore_abmdp();
    let behaviours = abmdp.behaviours();
    let candidates = |x: &AbstractState| behaviours.candidates(x);
    let graph = extract_world_graph(
        &agent.learner().model(),
        &candidates,
        &start,
        config.output.graph_threshold,
        config.output.graph_max_nodes,
    );
    let map = abmdp.map();
    folder.write(
        GRAPH_FILE,
        &graph.to_dot(|id| map.describe(id), map.attributes()),
    )?;
    folder.finish()?;
    Ok(())
}

/// Runs the PPO baseline on `train` (one Ab-MDP per copy) and `eval` into the seed's run
/// folder; its learner is saved in `ppo/` at the end.
fn run_ppo<E, M, B>(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
    train: Vec<AbMdp<E, M, B>>,
    eval: AbMdp<E, M, B>,
) -> Result<(), ExperimentError>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
{
    let mut folder = RunFolder::open(
        &seed_dir(config, seed, opts),
        &config.to_toml(),
        opts.existing,
    )?;
    let p = &config.ppo;
    let agent_config = PpoAgentConfig {
        total_frames: config.agent.total_frames,
        frames_per_round: config.agent.frames_per_round,
        eval_episodes: config.agent.eval_episodes,
        eval_greedy: p.eval_greedy,
        max_items: p.max_items,
        ppo: p.ppo_config(),
    };
    let embedder = std::sync::Arc::new(
        mead_abstraction::embedding::HashedTextEmbedder::new(p.identity_dim)
            .with_head_weight(config.model.identity_head_weight),
    );
    let mut agent = PpoAgent::new(train, eval, embedder, agent_config, seed)
        .map_err(|e| ExperimentError::Agent(e.to_string()))?;
    drive(config, seed, opts, &mut folder, &mut agent)?;
    agent
        .ppo()
        .save(folder.dir().join(PPO_DIR))
        .map_err(|e| ExperimentError::Io(e.to_string()))?;
    folder.finish()?;
    Ok(())
}

/// The folder of a PPO baseline run that holds its trained learner.
pub const PPO_DIR: &str = "ppo";

/// Runs `agent`'s rounds until its budget is spent, appending each round to `folder` (or, on
/// resume, checking it against the written one), with a progress line per round.
fn drive<A: RoundAgent>(
    config: &ExperimentConfig,
    seed: u64,
    opts: &RunOptions,
    folder: &mut RunFolder,
    agent: &mut A,
) -> Result<(), ExperimentError> {
    let rounds = config
        .agent
        .total_frames
        .div_ceil(config.agent.frames_per_round);
    let started = Instant::now();
    let written = folder.written.clone();
    let dir = folder.dir().to_path_buf();
    while !agent.finished() {
        let round_start = Instant::now();
        let report = agent
            .run_round()
            .map_err(|e| ExperimentError::Agent(e.to_string()))?;
        let line = serde_json::to_string(&report.metrics).expect("metrics serialize");
        let m = &report.metrics;
        let r = m.round as usize;
        if let Some(old) = written.get(r - 1) {
            if *old != line {
                let lost = serde_json::from_str::<MetricsLine>(old)
                    .is_ok_and(|m| m.interrupted_episodes > 0);
                let why = if lost {
                    " (the first run lost episodes to the environment, so its rounds cannot be \
                     replayed exactly; start over with --restart)"
                } else {
                    ""
                };
                return Err(ExperimentError::Resume(format!(
                    "{}: round {r} came out differently on resume{why}:\n  written: {old}\n  now:     {line}",
                    dir.display()
                )));
            }
        } else {
            let timing = format!(
                "{{\"round\":{},\"round_seconds\":{:.3},\"wall_seconds\":{:.3}}}",
                m.round,
                round_start.elapsed().as_secs_f64(),
                started.elapsed().as_secs_f64()
            );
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
        if opts.progress {
            eprintln!(
                "[{} seed {seed}] {} round {}/{rounds} frames {}/{} success {:.2} accuracy {:.3} fit {} steps, {:.1}s",
                config.name,
                bar(m.frames, config.agent.total_frames),
                m.round,
                m.frames,
                config.agent.total_frames,
                m.eval_success,
                m.model_accuracy,
                m.fit_steps,
                round_start.elapsed().as_secs_f64()
            );
        }
        tracing::info!(name = %config.name, seed, round = m.round, frames = m.frames, success = m.eval_success, "round done");
    }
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
    std::fs::write(&path, svg)
        .map_err(|e| ExperimentError::Io(format!("{}: {e}", path.display())))?;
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
