//! `cargo xtask bench mead`: the costs of MEAD with exactly the settings of
//! `configs/defaults.toml` (the crates' defaults) — the wall-clock of one 50k-frame run and
//! its shares of exploring, fitting and evaluating, optimizer steps/s against the machine's
//! matrix-product speed on the same shapes, planner decisions/s, and the compiled plain-Rust
//! model against burn inference, measured in this process.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use mead_abstraction::{AbstractState, Behaviour, SuccessModel};
use mead_agents::build_agent;
use mead_envs::TaskOptions;
use mead_experiments::{Existing, ExperimentConfig, RunOptions, TimingLine, read_timing, run_seed};
use mead_planners::{Mcts, plan_to_goal};
use mead_world_model::{AttentionConfig, AttentionModel, BackendKind, gemm_seconds};

/// The task the benchmark runs on.
const TASK: &str = "minihack/freeze-wand";

/// Options of `bench mead`.
#[derive(Debug)]
pub struct Options {
    /// Exploration frames of the timed full run (0: skip it).
    pub run_frames: u64,
    /// Frames of data collected for the component timings.
    pub data_frames: u64,
    /// Optimizer steps timed.
    pub steps: usize,
}

impl Options {
    /// Parses `--run-frames N --data-frames N --steps N`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut o = Self {
            run_frames: 50_000,
            data_frames: 20_000,
            steps: 500,
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let mut value = |name: &str| crate::args::number(&mut it, name);
            match flag.as_str() {
                "--run-frames" => o.run_frames = value("--run-frames")?,
                "--data-frames" => o.data_frames = value("--data-frames")?.max(1),
                "--steps" => o.steps = value("--steps")?.max(1) as usize,
                other => bail!(
                    "unknown option {other:?} for `bench mead` (known: --run-frames, --data-frames, --steps)"
                ),
            }
        }
        Ok(o)
    }
}

fn per_second(n: usize, since: Instant) -> f64 {
    n as f64 / since.elapsed().as_secs_f64()
}

/// Runs the benchmark on Freeze-Wand and prints its table.
pub fn run(o: &Options) -> Result<()> {
    let defaults = ExperimentConfig {
        name: "bench".into(),
        task: TASK.into(),
        seeds: vec![0],
        ..ExperimentConfig::default()
    };
    let (mcts, dijkstra, model_config) = (
        &defaults.agents.mcts,
        &defaults.agents.dijkstra,
        &defaults.agents.model,
    );
    println!(
        "bench mead: {TASK}, exactly the settings of configs/defaults.toml (MCTS {} simulations, depth {}, UCT c = {}; Dijkstra cut-off {}, {} expansions; attention model d_hidden {}, d_k {}, batch {}, identity head weight {})",
        mcts.simulations,
        mcts.depth,
        mcts.exploration,
        dijkstra.min_prob,
        dijkstra.max_expansions,
        model_config.d_hidden,
        model_config.d_k,
        model_config.max_batch,
        model_config.identity_head_weight
    );
    let spec = mead_envs::lookup(TASK)?;

    // Data: MEAD's exploration over the count model of the defaults (no burn involved; before
    // its first fit no pair has been seen, so MCTS has no valid edge and picks random
    // candidates), one round, no evaluation.
    let mut data = defaults.agents.clone();
    data.agent.model = "count".into();
    data.agent.total_frames = o.data_frames;
    data.agent.frames_per_round = o.data_frames;
    data.agent.eval_episodes = 0;
    let options = TaskOptions::new(0, data.agent.k).with_env(&defaults.env);
    let mut agent = build_agent(&data, &spec.goal, 0, &mut |s| {
        let options = TaskOptions {
            behaviour_seed: s,
            ..options.clone()
        };
        Ok::<_, anyhow::Error>(spec.build(&options)?)
    })?;
    let t = Instant::now();
    agent.run_round()?;
    let collect = t.elapsed().as_secs_f64();
    let stats = agent
        .transition_stats()
        .context("MEAD keeps its transitions")?
        .clone();
    let abmdp = agent.eval_abmdp();
    let describe = |id| abmdp.describe(id);
    let candidates = |x: &AbstractState| abmdp.candidates_of(x);
    println!(
        "data: {} frames, {} transitions, {} unique (X, b) pairs, collected in {collect:.1}s ({:.0} frames/s)",
        o.data_frames,
        stats.transitions(),
        stats.len(),
        o.data_frames as f64 / collect
    );

    // Optimizer steps/s: a paper fit (weights reset, at least 2500 steps of the pair-table
    // form, batches of up to 2048 pairs) on the data, then `o.steps` more steps timed alone,
    // in blocks alternating with the step's matrix products timed as plain matmuls (the
    // ceiling), and the plain form's products, so that both see the same load.
    let mut model = AttentionModel::new(
        model_config.clone(),
        abmdp.attributes().len(),
        model_config.text_embedder(),
    )?;
    let fit = model.fit(&stats, &describe, 1)?;
    let shape = model.step_shape(&stats);
    let (gemms, plain_gemms) = (shape.gemms(), shape.plain_form_gemms());
    let blocks = 5.min(o.steps);
    let (mut step_s, mut ceiling_s, mut plain_s) = (Vec::new(), Vec::new(), Vec::new());
    // With a second thread, the same steps on one thread too, block by block.
    let threads = model.threads();
    let mut one_thread_s = Vec::new();
    let mut timed = 0;
    for b in 0..blocks {
        let steps = o.steps / blocks + usize::from(b < o.steps % blocks);
        if threads > 1 {
            model.set_threads(1);
            let report = model.train_steps(&stats, &describe, steps, 3 + b as u64)?;
            one_thread_s.push(report.seconds / steps as f64);
            model.set_threads(threads);
        }
        let report = model.train_steps(&stats, &describe, steps, 3 + b as u64)?;
        timed += report.steps;
        step_s.push(report.seconds / steps as f64);
        ceiling_s.push(gemm_seconds(&gemms, 10, BackendKind::Flex));
        plain_s.push(gemm_seconds(&plain_gemms, 10, BackendKind::Flex));
    }
    // The same step on burn's NdArray backend, where this build has it (from fresh weights:
    // a step's cost does not depend on their values).
    let ndarray_step = if BackendKind::Ndarray.is_built() {
        let config = AttentionConfig {
            backend: BackendKind::Ndarray,
            ..model_config.clone()
        };
        let mut ndarray = AttentionModel::new(
            config,
            abmdp.attributes().len(),
            model_config.text_embedder(),
        )?;
        ndarray.train_steps(&stats, &describe, 3, 0)?;
        let steps = (o.steps / blocks).max(1);
        Some(ndarray.train_steps(&stats, &describe, steps, 1)?.seconds / steps as f64)
    } else {
        None
    };
    let vocabulary = model.vocabulary().len();
    let (step, ceiling, plain) = (median(step_s), median(ceiling_s), median(plain_s));
    let steps_per_s = 1.0 / step;

    // Inference: burn's direct forward against the compiled tables, on the data's states.
    let states: Vec<AbstractState> = {
        let mut seen: Vec<AbstractState> =
            stats.entries().iter().map(|e| e.state.clone()).collect();
        seen.sort();
        seen.dedup();
        seen.into_iter().take(200).collect()
    };
    let cand: Vec<Vec<Behaviour>> = states.iter().map(|s| abmdp.candidates_of(s)).collect();
    let mean_candidates = cand.iter().map(Vec::len).sum::<usize>() as f64 / cand.len() as f64;
    let compiled = model.compile();
    let burn_calls = states.len().min(50);
    let t = Instant::now();
    let mut burn_probs = Vec::new();
    for (s, c) in states.iter().zip(&cand).take(burn_calls) {
        burn_probs.push(model.success_probs(s, c, &describe));
    }
    let burn_per_call = t.elapsed().as_secs_f64() / burn_calls as f64;
    let reps = 200;
    let mut out = Vec::new();
    let t = Instant::now();
    for _ in 0..reps {
        for (s, c) in states.iter().zip(&cand) {
            compiled.success_probs(s, c, &mut out);
        }
    }
    let compiled_per_call = t.elapsed().as_secs_f64() / (reps * states.len()) as f64;
    let mut max_diff = 0.0f64;
    for ((s, c), b) in states.iter().zip(&cand).zip(&burn_probs) {
        compiled.success_probs(s, c, &mut out);
        for (x, y) in out.iter().zip(b) {
            max_diff = max_diff.max((x - y).abs());
        }
    }

    // Planner decisions/s with the compiled model, on the states where it sees at least one
    // valid edge (f > 0.5: the search has something to expand).
    let states: Vec<AbstractState> = states
        .into_iter()
        .filter(|s| {
            let c = abmdp.candidates_of(s);
            compiled.success_probs(s, &c, &mut out);
            out.iter().any(|&p| p > 0.5)
        })
        .collect();
    if states.is_empty() {
        bail!("no state of the data has a valid edge under the fitted model");
    }
    let mut mcts = Mcts::new(mcts.clone(), 5);
    let t = Instant::now();
    let mut decisions = 0;
    while t.elapsed().as_secs_f64() < 2.0 {
        for s in &states {
            mcts.choose(&compiled, &candidates, &stats, s);
            decisions += 1;
        }
    }
    let mcts_per_s = per_second(decisions, t);
    let t = Instant::now();
    let mut plans = 0;
    while t.elapsed().as_secs_f64() < 2.0 {
        for s in &states {
            plan_to_goal(&compiled, &candidates, s, &spec.goal, dijkstra);
            plans += 1;
        }
    }
    let dijkstra_per_s = per_second(plans, t);

    println!(
        "fit: {} steps to accuracy {:.3} in {:.1}s; optimizer {steps_per_s:.1} steps/s ({timed} more steps, batch {} of {} pairs, vocabulary {vocabulary} rows of which the data uses {}: {} behaviour targets, {} items; {} slots)",
        fit.steps,
        fit.accuracy,
        fit.seconds,
        shape.batch,
        stats.len(),
        shape.rows,
        shape.queries,
        shape.keys,
        shape.slots
    );
    let flops = shape.flops();
    let ceiling_rate = flops.gemm / ceiling;
    if threads > 1 {
        let one = median(one_thread_s);
        println!(
            "optimizer step on {threads} threads {:.2} ms, on one thread {:.2} ms ({:.2}x; `{}=1` keeps fits on one): {:.0}% of the same-run GEMM ceiling of one core, {:.0}% of two cores' (twice it)",
            step * 1e3,
            one * 1e3,
            one / step,
            mead_world_model::FIT_THREADS_VAR,
            100.0 * (flops.total() / step) / ceiling_rate,
            50.0 * (flops.total() / step) / ceiling_rate,
        );
    }
    println!(
        "optimizer step {:.2} ms, {:.2} GFLOP/s = {:.0}% of the same-run GEMM ceiling\n  counted {:.1} MFLOP a step ({:.1} in matrix products, {:.2} pairs, {:.2} Adam); the plain form's products {:.1} MFLOP\n  ceiling: the step's {} products as plain burn matmuls {:.2} ms = {:.2} GFLOP/s; the plain form's ([V,d_in]x[d_in,H], [V,H]x[H,d_k] x3, [V,d_k]x[d_k,V], ...) {:.2} GFLOP/s (medians of {blocks} blocks)",
        step * 1e3,
        flops.total() / step / 1e9,
        100.0 * (flops.total() / step) / ceiling_rate,
        flops.total() / 1e6,
        flops.gemm / 1e6,
        flops.pairs / 1e6,
        flops.optimizer / 1e6,
        shape.plain_form_flops() / 1e6,
        gemms.len(),
        ceiling * 1e3,
        flops.gemm / ceiling / 1e9,
        shape.plain_form_flops() / plain / 1e9
    );
    match ndarray_step {
        Some(seconds) => println!(
            "backends: the same step on NdArray {:.2} ms, on Flex {:.2} ms (Flex {:.1}x faster)",
            seconds * 1e3,
            step * 1e3,
            seconds / step
        ),
        None => println!(
            "backends: NdArray is not in this build (`cargo run --release -p xtask --features ndarray -- bench mead` adds it)"
        ),
    }
    println!(
        "inference, one state x {mean_candidates:.0} candidate behaviours: burn {:.1} us, compiled {:.2} us, ratio {:.0}x (max |diff| {max_diff:.1e})",
        burn_per_call * 1e6,
        compiled_per_call * 1e6,
        burn_per_call / compiled_per_call
    );
    println!(
        "planner, on {} data states with a valid edge: MCTS {mcts_per_s:.0} decisions/s, Dijkstra {dijkstra_per_s:.0} plans/s",
        states.len()
    );

    if o.run_frames > 0 {
        let out = std::env::temp_dir().join(format!("mead-bench-{}", std::process::id()));
        let mut config = defaults.clone();
        config.agents.agent.total_frames = o.run_frames;
        let opts = RunOptions {
            existing: Existing::Restart,
            ..RunOptions::new(&out)
        };
        let t = Instant::now();
        run_seed(&config, 0, &opts)?;
        let wall = t.elapsed().as_secs_f64();
        let metrics = std::fs::read_to_string(out.join("bench/0/metrics.jsonl"))?;
        let last = metrics.lines().last().unwrap_or_default().to_owned();
        let shares = RunShares::of(&read_timing(&out.join("bench/0"))?);
        println!(
            "full run: {} exploration frames + {} evaluation episodes per {} frames, the defaults: {wall:.0}s wall-clock ({:.1} min)\n  of its {} rounds' {:.1}s: fitting {:.1}s ({:.0}%), exploring {:.1}s ({:.0}%), evaluating {:.1}s ({:.0}%)\n  last round: {last}",
            o.run_frames,
            config.agents.agent.eval_episodes,
            config.agents.agent.frames_per_round,
            wall / 60.0,
            shares.rounds,
            shares.total,
            shares.fit,
            shares.percent(shares.fit),
            shares.explore,
            shares.percent(shares.explore),
            shares.evaluate,
            shares.percent(shares.evaluate),
        );
        let _ = std::fs::remove_dir_all(&out);
    }
    Ok(())
}

/// The median of `values` (the upper one of an even count); NaN if empty.
fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

/// A run's seconds by activity, summed over the rounds of its `timing.jsonl`.
#[derive(Debug, PartialEq)]
struct RunShares {
    rounds: usize,
    /// `round_seconds`, the rounds' wall-clock.
    total: f64,
    explore: f64,
    fit: f64,
    evaluate: f64,
}

impl RunShares {
    /// Sums the rounds' lines.
    fn of(timing: &[TimingLine]) -> Self {
        let sum = |f: fn(&TimingLine) -> f64| timing.iter().map(f).sum();
        Self {
            rounds: timing.len(),
            total: sum(|t| t.round_seconds),
            explore: sum(|t| t.explore_seconds),
            fit: sum(|t| t.fit_seconds),
            evaluate: sum(|t| t.eval_seconds),
        }
    }

    /// `seconds` as a percentage of the rounds' total.
    fn percent(&self, seconds: f64) -> f64 {
        100.0 * seconds / self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_lines_sum_by_activity() {
        let line = |round, total, explore, fit, eval| TimingLine {
            round,
            round_seconds: total,
            wall_seconds: total,
            explore_seconds: explore,
            fit_seconds: fit,
            eval_seconds: eval,
        };
        let s = RunShares::of(&[line(1, 10.0, 2.0, 7.0, 1.0), line(2, 30.0, 3.0, 25.5, 1.5)]);
        assert_eq!(
            s,
            RunShares {
                rounds: 2,
                total: 40.0,
                explore: 5.0,
                fit: 32.5,
                evaluate: 2.5
            }
        );
        assert_eq!(s.percent(s.fit), 81.25);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
    }
}
