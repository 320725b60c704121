//! `cargo xtask measure-real`: measures on the real game every number of the lite port's
//! parity table (`xtask/python/measure_real.py`) and writes the data file that
//! `mead_envs::minihack::parity` compiles in.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use mead_envs::minihack::nle::find_python;
use mead_envs::minihack::parity::RealData;

/// The data file, relative to the workspace root.
pub const DATA_FILE: &str = "crates/envs/data/minihack/parity-real.json";
/// The measuring script, relative to the workspace root.
const SCRIPT: &str = "xtask/python/measure_real.py";

/// Options of `measure-real`.
#[derive(Debug, Default)]
pub struct Options {
    /// Episodes per random-policy task and attempts per expert row (the script's default: 3000).
    pub episodes: Option<u64>,
    /// Trials per tool in the bolt group (default 5000).
    pub bolt_trials: Option<u64>,
    /// Resets per task in the reset group (default 1000).
    pub resets: Option<u64>,
    /// The groups to measure (comma-separated; the others are kept from the existing file).
    pub groups: Option<String>,
    /// Where to write (default: the data file).
    pub out: Option<PathBuf>,
}

impl Options {
    /// Parses `--episodes N --bolt-trials N --resets N --groups G --out PATH`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut o = Self::default();
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            match flag.as_str() {
                "--episodes" => o.episodes = Some(crate::args::number(&mut it, flag)?.max(1)),
                "--bolt-trials" => {
                    o.bolt_trials = Some(crate::args::number(&mut it, flag)?.max(1));
                }
                "--resets" => o.resets = Some(crate::args::number(&mut it, flag)?.max(1)),
                "--groups" => o.groups = Some(it.next().context("--groups needs a list")?.clone()),
                "--out" => o.out = Some(it.next().context("--out needs a path")?.into()),
                other => bail!(
                    "unknown option {other:?} for `measure-real` (known: --episodes, --bolt-trials, --resets, --groups, --out)"
                ),
            }
        }
        Ok(o)
    }
}

/// A Python that imports the real game, found as the bridge finds it.
fn python_with_real_game() -> Result<PathBuf> {
    let (python, tried) = find_python(None);
    let check = Command::new(&python)
        .args(["-c", "import nle, minihack, gymnasium"])
        .output();
    match check {
        Ok(out) if out.status.success() => Ok(python),
        Ok(out) => bail!(
            "{} cannot import the real game (nle, minihack, gymnasium): {}\nrun `cargo xtask setup-minihack`, or set MEAD_PYTHON to a Python that has them (tried {})",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim(),
            tried.join(", ")
        ),
        Err(e) => bail!(
            "cannot start Python {}: {e}\nrun `cargo xtask setup-minihack`, or set MEAD_PYTHON (tried {})",
            python.display(),
            tried.join(", ")
        ),
    }
}

/// Runs the measurement and checks that the written file is one the parity table reads.
pub fn run(root: &Path, o: &Options) -> Result<()> {
    let python = python_with_real_game()?;
    let out = o.out.clone().unwrap_or_else(|| root.join(DATA_FILE));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut cmd = Command::new(&python);
    // No __pycache__ next to the scripts in the working tree.
    cmd.env("PYTHONDONTWRITEBYTECODE", "1");
    cmd.arg(root.join(SCRIPT)).arg("--out").arg(&out);
    for (flag, value) in [
        ("--episodes", o.episodes),
        ("--bolt-trials", o.bolt_trials),
        ("--resets", o.resets),
    ] {
        if let Some(v) = value {
            cmd.arg(flag).arg(v.to_string());
        }
    }
    if let Some(groups) = &o.groups {
        cmd.arg("--groups").arg(groups);
    }
    println!("measuring the real game with {} ...", python.display());
    let start = Instant::now();
    let status = cmd
        .status()
        .with_context(|| format!("running {SCRIPT} with {}", python.display()))?;
    if !status.success() {
        bail!("{SCRIPT} failed ({status})");
    }
    let text =
        std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
    let data = RealData::parse(&text).with_context(|| {
        format!(
            "{} is not a data file the parity table reads",
            out.display()
        )
    })?;
    println!(
        "wrote {} in {:.0} s (random {} episodes a task, experts {} attempts a row, bolt {} trials a tool, {} resets a task)",
        out.display(),
        start.elapsed().as_secs_f64(),
        data.random.tasks.first().map_or(0, |r| r.episodes),
        data.expert.rows.first().map_or(0, |r| r.attempts),
        data.bolt.tools.first().map_or(0, |r| r.trials),
        data.reset.tasks.first().map_or(0, |r| r.resets),
    );
    if out == root.join(DATA_FILE) {
        println!(
            "the parity table compiles this file in: `cargo run --release -p mead-envs --example parity`"
        );
    }
    Ok(())
}
