//! The mead command line: `cargo xtask <command>`.
//!
//! Commands:
//! - `experiment <config.toml> [--seeds 0,1,2] [--set key=value ...] [--resume | --restart]
//!   [--out runs] [--jobs N] [--max-rounds N]`: MEAD on a task, one process per seed, into
//!   `runs/<name>/<seed>/`, then the learning curve across seeds.
//! - `matrix <matrix.toml> [--jobs N] [--out runs] [--set key=value ...] [--smoke] [--cell I]
//!   [--emit slurm|github] [--list] [--report]`: an ablation matrix (a base experiment × named
//!   axes), every cell's seeds resumed or run into `runs/<matrix>/<cell>/<seed>/`, then one
//!   report (`report.md` and a comparison chart per task); `--emit slurm` writes a SLURM
//!   array script of the cells instead, `--emit github` the workflow's job-matrix entries.
//! - `setup-minihack [--python P]`: the project's Python environment for the real MiniHack.
//! - `measure-real [--episodes N] [--bolt-trials N] [--resets N] [--groups G] [--out PATH]`:
//!   re-measures the real game's numbers of the lite port's parity table into its data file.
//! - `report <runs/name> ... [--cut] [--markdown]`: final success (mean ± 95% CI, each
//!   seed's last round), frames to 0.8 and 0.9, and the commit each experiment ran;
//!   `report --transfer <fine>=<scratch> ...`: zero-shot, final success and frames to 0.8
//!   of fine-tuning runs beside the same tasks from scratch, and a chart of each pair.
//! - `bench mead [--run-frames N] [--data-frames N] [--steps N]`: MEAD's costs with the
//!   paper's settings (optimizer steps/s and GFLOP/s against the same-run GEMM ceiling,
//!   planner decisions/s, compiled vs burn inference, one 50k-frame run and its shares of
//!   fitting, exploring and evaluating).
//! - `bench envs [--steps N] [--resets N] [--real-steps N] [--real-resets N] [--no-real]`:
//!   steps/s and resets/s of every lite MiniHack task under a uniform random policy and under
//!   the scripted expert, next to the real game (lite/real ratios) when `nle` and `minihack`
//!   are importable, and the crafting tasks.
//! - `bench ppo [--steps N] [--envs N]`: PPO's frames/s and updates/s on a probe environment.
//! - `bench dreamer [--size S] [--steps N] [--starts N]`: Dreamer-v3's training steps/s at a model size on
//!   the Freeze-Wand Ab-MDP, and the frames/s its train ratio allows.

mod args;
mod bench_dreamer;
mod bench_envs;
mod bench_mead;
mod bench_ppo;
mod experiment;
mod matrix;
mod measure_real;
mod setup_minihack;

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

const USAGE: &str = "usage: cargo xtask <command>

commands:
  experiment <config.toml> [--seeds 0,1,2] [--set key=value ...] [--resume | --restart]
             [--out runs] [--jobs N] [--max-rounds N]
      MEAD on a task: one process per seed into runs/<name>/<seed>/ (config.toml,
      metrics.jsonl, timing.jsonl, episodes.csv, world_graph.dot), then
      runs/<name>/learning_curve.svg; after every round the run's checkpoint/ (its data,
      model and random streams). An existing run folder is refused unless --resume (go on
      from its checkpoint, or replay its rounds where there is none, and continue) or
      --restart (delete and rerun). A config with [transfer] pretrain = <stage.toml> first
      runs that stage into runs/<stage name>/<seed>/ (once; shared, reused, never
      overwritten) and fine-tunes from its last checkpoint, round 0 being the zero-shot
      evaluation. --max-rounds N stops each seed after N rounds (resumable; 0 with
      [transfer] plays round 0 only). Logs: RUST_LOG=info.
  matrix <matrix.toml> [--jobs N] [--out runs] [--set key=value ...] [--smoke] [--cell I]
         [--emit slurm|github] [--list] [--report]
      an ablation matrix (configs/matrix/): a base experiment × named axes of overrides,
      expanded into cells run into runs/<matrix>/<cell>/<seed>/, each seed a process;
      finished seeds are skipped and stopped ones resumed, so a killed matrix goes on where
      it stopped. Then runs/<matrix>/report.md (a row per cell: final success ± 95% CI,
      frames to 0.8, valid transitions, wall-clock, commit) and a comparison chart per task.
      --set applies to every cell, --smoke adds the matrix's smoke-size overrides, --cell I
      (an index or a name) runs one cell, --list prints the cells, --report only writes the
      report, --emit slurm writes runs/<matrix>/matrix.slurm (one array task per cell),
      --emit github prints the cells as entries of .github/workflows/ci.yml's job matrix
  setup-minihack [--python <python3>]
      creates .venv-minihack in the project with the pinned nle, minihack, gymnasium and tensorboard,
      and checks that every real task starts (the bridge then finds it by itself)
  measure-real [--episodes N] [--bolt-trials N] [--resets N] [--groups G] [--out PATH]
      measures on the real game every number of the lite port's parity table (random policy
      and experts: N = 3000 episodes a task/row; bolt: 5000 trials a tool; 1000 resets) and
      writes crates/envs/data/minihack/parity-real.json (or PATH); --groups random,expert,
      bolt,reset re-measures only those
  report <runs/name> [<runs/name> ...] [--cut] [--markdown]
      the final success of each experiment across its seeds (mean ± 95% CI), the frames at
      which the mean curve first reaches 0.8 and 0.9, the valid transitions discovered and
      the commit the seeds ran (the final success is each seed's last round, whatever the
      number of rounds it took); an experiment with an unfinished seed is refused unless
      --cut (every curve cut to the shortest seed, marked cut); --markdown prints docs-ready
      rows
  report --transfer <runs/fine-tuned>=<runs/from-scratch> [...] [--cut]
      transfer experiments (configs/transfer/): per pair, the zero-shot success (the
      fine-tuning runs' round 0), final success and frames to 0.8 from scratch and
      fine-tuned, as a Markdown table, and <runs/fine-tuned>/transfer.svg with both curves
  bench mead [--run-frames N] [--data-frames N] [--steps N]
      MEAD's costs on Freeze-Wand with the settings of configs/defaults.toml: optimizer
      steps/s, the step's counted GFLOP/s against plain matmuls of its shapes timed in the
      same run, planner decisions/s, compiled model against burn inference, and the
      wall-clock of one 50k-frame run with its shares of fitting, exploring and evaluating
      (--run-frames 0 skips it)
  bench envs [--steps N] [--resets N] [--real-steps N] [--real-resets N] [--no-real]
      throughput of every lite MiniHack task (random policy, resets, expert), next to the
      real game when `nle` and `minihack` are importable (set MEAD_PYTHON to pick a Python),
      and the crafting tasks
  bench ppo [--steps N] [--envs N]
      PPO's environment frames/s and updates/s on a probe environment with the default
      hyper-parameters, against random actions on the same environment
  bench dreamer [--size tiny|xs|s|m|l|xl] [--steps N] [--starts N]
      Dreamer-v3's training step (world model, imagination, actor-critic) at a model size
      (default s) on the Freeze-Wand Ab-MDP, and the environment frames/s the train ratio
      allows, against random actions on the same Ab-MDP";

/// The workspace root (xtask lives one level below it).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask is inside the workspace")
        .to_path_buf()
}

/// `report <runs/name> ... [--cut] [--markdown]`, or `report --transfer <fine>=<scratch> ...`.
fn report(args: &[&str]) -> Result<()> {
    let cut = args.contains(&"--cut");
    let markdown = args.contains(&"--markdown");
    let transfer = args.contains(&"--transfer");
    if let Some(flag) = args
        .iter()
        .find(|a| a.starts_with("--") && !matches!(**a, "--cut" | "--markdown" | "--transfer"))
    {
        bail!("unknown option {flag:?} for `report` (known: --cut, --markdown, --transfer)");
    }
    let dirs: Vec<&&str> = args.iter().filter(|a| !a.starts_with("--")).collect();
    if dirs.is_empty() {
        bail!(
            "usage: cargo xtask report <runs/name> [<runs/name> ...] [--cut] [--markdown]\n       \
             cargo xtask report --transfer <runs/fine-tuned>=<runs/from-scratch> [...] [--cut]"
        );
    }
    if transfer {
        let mut rows = Vec::new();
        for pair in dirs {
            let Some((fine, scratch)) = pair.split_once('=') else {
                bail!("--transfer takes <runs/fine-tuned>=<runs/from-scratch> pairs, not {pair:?}");
            };
            let (fine, scratch) = (Path::new(fine), Path::new(scratch));
            let row = mead_experiments::summarize_transfer(fine, scratch, cut)?;
            let svg = mead_experiments::write_transfer_svg(fine, scratch, &row)?;
            eprintln!("{}: {}", row.fine.name, svg.display());
            rows.push(row);
        }
        print!("{}", mead_experiments::transfer_table(&rows));
        return Ok(());
    }
    let summaries = dirs
        .iter()
        .map(|d| mead_experiments::summarize(d.as_ref(), cut))
        .collect::<Result<Vec<_>, _>>()?;
    if markdown {
        print!("{}", mead_experiments::report_markdown(&summaries));
    } else {
        print!("{}", mead_experiments::report_table(&summaries));
    }
    Ok(())
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["experiment", ..] => experiment::run(&args[1..]),
        ["__run-seed", ..] => experiment::run_one(&args[1..]),
        ["matrix", ..] => matrix::run(&args[1..]),
        ["setup-minihack", rest @ ..] => {
            let python = match rest {
                [] => "python3",
                ["--python", p] => p,
                _ => bail!("usage: cargo xtask setup-minihack [--python <python3.11>]"),
            };
            setup_minihack::setup(&root(), python)
        }
        ["measure-real", ..] => {
            measure_real::run(&root(), &measure_real::Options::parse(&args[1..])?)
        }
        ["report", rest @ ..] => report(rest),
        ["bench", "envs", ..] => {
            let options = bench_envs::Options::parse(&args[2..])?;
            bench_envs::run(&root(), &options)
        }
        ["bench", "mead", ..] => bench_mead::run(&bench_mead::Options::parse(&args[2..])?),
        ["bench", "ppo", ..] => bench_ppo::run(&bench_ppo::Options::parse(&args[2..])?),
        ["bench", "dreamer", ..] => bench_dreamer::run(&bench_dreamer::Options::parse(&args[2..])?),
        ["bench", other, ..] => {
            bail!("unknown benchmark {other:?}; known: envs, mead, ppo, dreamer\n\n{USAGE}")
        }
        ["help" | "--help" | "-h"] | [] => {
            println!("{USAGE}");
            Ok(())
        }
        [other, ..] => bail!("unknown command {other:?}\n\n{USAGE}"),
    }
}
