//! `cargo xtask bench envs`: throughput of every lite task, next to the real game when it is
//! importable (measured inside Python, and through mead's bridge as an agent sees it), with
//! lite/real ratios.

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use mead_abstraction::Env;
use mead_abstraction::rng::{below, component_rng};
use mead_envs::crafting::{CraftingEnv, CraftingTask};
use mead_envs::minihack::expert::{DirRule, Expert};
use mead_envs::minihack::nle::{NleConfig, NleEnv, find_python};
use mead_envs::minihack::{LiteEnv, NleObs, Task};

/// Options of `bench envs`.
#[derive(Debug)]
pub struct Options {
    /// Random-policy steps per lite task.
    pub steps: u64,
    /// Resets per lite task.
    pub resets: u64,
    /// Random-policy steps per real task (0: skip the real game).
    pub real_steps: u64,
    /// Resets per real task.
    pub real_resets: u64,
}

impl Options {
    /// Parses `--steps N --resets N --real-steps N --real-resets N --no-real`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut o = Self {
            steps: 2_000_000,
            resets: 200_000,
            real_steps: 20_000,
            real_resets: 300,
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let mut value = |name: &str| crate::args::number(&mut it, name);
            match flag.as_str() {
                "--steps" => o.steps = value("--steps")?.max(1),
                "--resets" => o.resets = value("--resets")?.max(1),
                "--real-steps" => o.real_steps = value("--real-steps")?,
                "--real-resets" => o.real_resets = value("--real-resets")?.max(1),
                "--no-real" => o.real_steps = 0,
                other => bail!(
                    "unknown option {other:?} for `bench envs` (known: --steps, --resets, --real-steps, --real-resets, --no-real)"
                ),
            }
        }
        Ok(o)
    }
}

/// Throughput of one task.
#[derive(Clone, Copy, Debug, Default)]
struct Throughput {
    random_steps_per_s: f64,
    resets_per_s: f64,
    expert_steps_per_s: f64,
}

impl Throughput {
    /// Not measured.
    const NONE: Throughput = Throughput {
        random_steps_per_s: f64::NAN,
        resets_per_s: f64::NAN,
        expert_steps_per_s: f64::NAN,
    };
}

/// Uniformly random steps per second (resets included) and resets per second of any env.
fn random_and_resets<E: Env>(env: &mut E, steps: u64, resets: u64) -> Result<(f64, f64)> {
    let mut rng = component_rng(0, "bench");
    let n = env.num_actions() as u32;
    let mut seed = 0u64;
    env.reset(seed)?;
    let t = Instant::now();
    for _ in 0..steps {
        if env.step(below(&mut rng, n) as usize)?.done() {
            seed += 1;
            env.reset(seed)?;
        }
    }
    let steps_per_s = steps as f64 / t.elapsed().as_secs_f64();
    let t = Instant::now();
    for s in 0..resets {
        env.reset(s)?;
    }
    Ok((steps_per_s, resets as f64 / t.elapsed().as_secs_f64()))
}

/// Random-policy steps, resets and expert steps per second of `env`; the expert plays
/// `steps / 4` steps.
fn measure<E: Env<Obs = NleObs>>(
    env: &mut E,
    task: Task,
    steps: u64,
    resets: u64,
) -> Result<Throughput> {
    let (random_steps_per_s, resets_per_s) = random_and_resets(env, steps, resets)?;

    let mut expert = Expert::new(task, DirRule::Best, 0);
    let (mut played, mut seed) = (0u64, 0u64);
    let t = Instant::now();
    while played < steps / 4 {
        let (obs, _) = env.reset(seed)?;
        let _ = expert.reset(obs);
        seed += 1;
        loop {
            let action = expert.act(env.observation());
            played += 1;
            if env.step(action)?.done() {
                break;
            }
        }
    }
    let expert_steps_per_s = played as f64 / t.elapsed().as_secs_f64();
    Ok(Throughput {
        random_steps_per_s,
        resets_per_s,
        expert_steps_per_s,
    })
}

/// Prints the crafting tasks' throughput.
fn print_crafting(o: &Options) -> Result<()> {
    println!(
        "\ncrafting: {} random steps (resets included), {} resets per task",
        o.steps, o.resets
    );
    println!("{:16} {:>15} {:>13}", "task", "random steps/s", "resets/s");
    for task in CraftingTask::ALL {
        let mut env = CraftingEnv::new(task.world(), Default::default());
        let (steps, resets) = random_and_resets(&mut env, o.steps, o.resets)?;
        println!("{:16} {:>15.0} {:>13.0}", task.slug(), steps, resets);
    }
    Ok(())
}

/// A Python that imports `nle` and `minihack`, found as the bridge finds it.
fn python_with_nle() -> Result<PathBuf, String> {
    let (py, tried) = find_python(None);
    let ok = Process::new(&py)
        .args(["-c", "import nle, minihack"])
        .output()
        .map(|out| out.status.success())
        .unwrap_or(false);
    if ok {
        return Ok(py);
    }
    Err(format!(
        "no Python with nle and minihack (tried {}); run `cargo xtask setup-minihack` or set MEAD_PYTHON",
        tried.join(", ")
    ))
}

fn real(root: &Path, python: &Path, o: &Options) -> Result<Vec<Throughput>> {
    let script = root.join("xtask/python/real_throughput.py");
    let mut cmd = Process::new(python);
    cmd.arg(&script)
        .arg(o.real_steps.to_string())
        .arg(o.real_resets.to_string())
        .args(Task::ALL.map(Task::gym_id));
    let out = cmd
        .output()
        .with_context(|| format!("running {}", script.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let mut rows = vec![None; Task::ALL.len()];
    for line in text.lines().filter(|l| l.starts_with('{')) {
        let field = |name: &str| -> Option<f64> {
            let at = line.find(&format!("\"{name}\": "))? + name.len() + 4;
            let rest = &line[at..];
            let end = rest.find([',', '}'])?;
            rest[..end].trim().parse().ok()
        };
        let id = line.split('"').nth(3).unwrap_or_default();
        if let Some(i) = Task::ALL.iter().position(|t| t.gym_id() == id) {
            rows[i] = Some(Throughput {
                random_steps_per_s: field("random_steps_per_s").unwrap_or(f64::NAN),
                resets_per_s: field("resets_per_s").unwrap_or(f64::NAN),
                expert_steps_per_s: field("expert_steps_per_s").unwrap_or(f64::NAN),
            });
        }
    }
    if rows.iter().all(Option::is_none) {
        bail!(
            "the real-game benchmark printed nothing:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(rows
        .into_iter()
        .map(|r| r.unwrap_or(Throughput::NONE))
        .collect())
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// Prints lite's rows next to another measurement of the same tasks, with ratios.
fn print_table(title: &str, lite_rows: &[Throughput], other: &[Throughput]) {
    println!("\n{title}");
    println!(
        "{:16} {:>13} {:>11} {:>7} | {:>13} {:>9} {:>7} | {:>13} {:>11} {:>7}",
        "task",
        "lite steps/s",
        "real",
        "ratio",
        "lite resets/s",
        "real",
        "ratio",
        "lite expert/s",
        "real",
        "ratio"
    );
    let fmt = |x: f64| {
        if x.is_nan() {
            "-".to_owned()
        } else {
            format!("{x:.0}")
        }
    };
    let ratio = |a: f64, b: f64| {
        if b.is_nan() {
            "-".to_owned()
        } else {
            format!("{:.0}x", a / b)
        }
    };
    for ((task, l), r) in Task::ALL.iter().zip(lite_rows).zip(other) {
        println!(
            "{:16} {:>13} {:>11} {:>7} | {:>13} {:>9} {:>7} | {:>13} {:>11} {:>7}",
            task.slug(),
            fmt(l.random_steps_per_s),
            fmt(r.random_steps_per_s),
            ratio(l.random_steps_per_s, r.random_steps_per_s),
            fmt(l.resets_per_s),
            fmt(r.resets_per_s),
            ratio(l.resets_per_s, r.resets_per_s),
            fmt(l.expert_steps_per_s),
            fmt(r.expert_steps_per_s),
            ratio(l.expert_steps_per_s, r.expert_steps_per_s)
        );
    }
}

/// Runs the benchmark and prints the tables.
pub fn run(root: &Path, o: &Options) -> Result<()> {
    println!("bench envs: load average at start {}", loadavg());
    println!(
        "lite: {} random steps, {} resets, {} expert steps per task (release build)",
        o.steps,
        o.resets,
        o.steps / 4
    );
    let lite_rows: Vec<Throughput> = Task::ALL
        .iter()
        .map(|&t| measure(&mut LiteEnv::new(t), t, o.steps, o.resets))
        .collect::<Result<_>>()?;
    print_crafting(o)?;
    if o.real_steps == 0 {
        println!("real: skipped (--no-real)");
        print_table(
            "lite only",
            &lite_rows,
            &[Throughput::NONE; Task::ALL.len()],
        );
        return Ok(());
    }
    let py = match python_with_nle() {
        Ok(py) => py,
        Err(why) => {
            println!("real: skipped ({why})");
            print_table(
                "lite only",
                &lite_rows,
                &[Throughput::NONE; Task::ALL.len()],
            );
            return Ok(());
        }
    };
    println!(
        "real: {} random steps, {} resets, {} expert steps per task with {}",
        o.real_steps,
        o.real_resets,
        o.real_steps / 4,
        py.display()
    );
    let in_python = real(root, &py, o)?;
    let config = NleConfig {
        python: Some(py),
        ..NleConfig::default()
    };
    let bridged: Vec<Throughput> = Task::ALL
        .iter()
        .map(|&t| {
            let mut env = NleEnv::new(t, config.clone())?;
            measure(&mut env, t, o.real_steps, o.real_resets)
        })
        .collect::<Result<_>>()?;
    print_table(
        "lite vs the real game, measured inside Python (the game's own speed)",
        &lite_rows,
        &in_python,
    );
    print_table(
        "lite vs the real game through mead's bridge (NleEnv, what an agent sees)",
        &lite_rows,
        &bridged,
    );
    println!("\nload average at end {}", loadavg());
    Ok(())
}
