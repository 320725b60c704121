//! `cargo xtask experiment <config.toml> [--seeds 0,1,2] [--set key=value ...]
//! [--resume | --restart] [--out runs] [--jobs N] [--max-rounds N]`: one process per seed, then
//! the learning curve across seeds and a summary.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};

use anyhow::{Context, Result, bail};
use mead_experiments::{
    Existing, ExperimentConfig, Found, METRICS_FILE, Provenance, RunFolder, RunOptions, read_curve,
    run_seed, write_learning_curve,
};

/// Parsed options of `experiment` (and of the per-seed child process).
#[derive(Debug)]
pub struct Options {
    /// The experiment file.
    pub config: PathBuf,
    /// `--set` overrides, in order.
    pub sets: Vec<String>,
    /// `--seeds`, replacing the config's seeds.
    pub seeds: Option<Vec<u64>>,
    /// What to do with existing run folders.
    pub existing: Existing,
    /// The root of the run folders.
    pub out: PathBuf,
    /// Seeds run at the same time.
    pub jobs: usize,
    /// `--max-rounds`: each seed stops after this many rounds in this call (its folder stays
    /// resumable; a fine-tuning run's round 0 is not counted, so 0 plays only it).
    pub max_rounds: Option<u32>,
}

impl Options {
    /// Parses the arguments after `experiment`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut it = args.iter();
        let mut config = None;
        let mut o = Options {
            config: PathBuf::new(),
            sets: Vec::new(),
            seeds: None,
            existing: Existing::Refuse,
            out: PathBuf::from("runs"),
            jobs: 1,
            max_rounds: None,
        };
        while let Some(arg) = it.next() {
            let mut value = |name: &str| {
                it.next()
                    .cloned()
                    .with_context(|| format!("{name} needs a value"))
            };
            match arg.as_str() {
                "--set" => o.sets.push(value("--set")?),
                "--seeds" => {
                    let v = value("--seeds")?;
                    let seeds = v
                        .split(',')
                        .map(|s| s.trim().parse::<u64>())
                        .collect::<Result<Vec<_>, _>>()
                        .with_context(|| format!("--seeds {v:?}: expected e.g. 0,1,2"))?;
                    o.seeds = Some(seeds);
                }
                "--resume" => o.existing = Existing::Resume,
                "--restart" => o.existing = Existing::Restart,
                "--out" => o.out = PathBuf::from(value("--out")?),
                "--jobs" => o.jobs = crate::args::jobs(&value("--jobs")?)?,
                "--max-rounds" => {
                    let v = value("--max-rounds")?;
                    let n = v
                        .parse::<u32>()
                        .with_context(|| format!("--max-rounds {v:?}: expected a count"))?;
                    o.max_rounds = Some(n);
                }
                flag if flag.starts_with("--") => bail!(
                    "unknown option {flag:?} for `experiment` (known: --seeds, --set, --resume, --restart, --out, --jobs, --max-rounds)"
                ),
                path if config.is_none() => config = Some(PathBuf::from(path)),
                extra => bail!("unexpected argument {extra:?}: give one config file"),
            }
        }
        o.config = config
            .context("`experiment` needs a config file, e.g. configs/minihack/freeze-wand.toml")?;
        Ok(o)
    }

    /// The same experiment's options for a matrix cell: the base file and the cell's
    /// overrides, into `out`, resuming whatever its folders hold.
    pub fn for_cell(base: &Path, sets: Vec<String>, out: PathBuf) -> Self {
        Self {
            config: base.to_path_buf(),
            sets,
            seeds: None,
            existing: Existing::Resume,
            out,
            jobs: 1,
            max_rounds: None,
        }
    }

    fn load(&self) -> Result<ExperimentConfig> {
        let mut sets = self.sets.clone();
        if let Some(seeds) = &self.seeds {
            let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
            sets.push(format!("seeds=[{}]", list.join(",")));
        }
        Ok(ExperimentConfig::load(&self.config, &sets)?)
    }

    /// The arguments of the child process that runs `seed`.
    pub fn child_args(&self, seed: u64) -> Vec<String> {
        let mut args = vec![
            "__run-seed".to_owned(),
            self.config.display().to_string(),
            "--seeds".to_owned(),
            seed.to_string(),
            "--out".to_owned(),
            self.out.display().to_string(),
        ];
        for set in &self.sets {
            args.push("--set".to_owned());
            args.push(set.clone());
        }
        match self.existing {
            Existing::Resume => args.push("--resume".into()),
            Existing::Restart => args.push("--restart".into()),
            Existing::Refuse => {}
        }
        if let Some(n) = self.max_rounds {
            args.extend(["--max-rounds".to_owned(), n.to_string()]);
        }
        args
    }
}

/// Checks every seed's folder before starting any, so a refusal costs no work.
fn check_folders(config: &ExperimentConfig, o: &Options) -> Result<()> {
    for &seed in &config.seeds {
        let dir = o.out.join(&config.name).join(seed.to_string());
        match (RunFolder::inspect(&dir)?, o.existing) {
            (Found::Fresh, _) | (_, Existing::Restart) => {}
            (Found::Done, _) if !RunFolder::holds_config(&dir, config) => bail!(
                "{} holds a finished run of another config; name the new run differently, or pass --restart to replace it",
                dir.display()
            ),
            (Found::Done, _) => eprintln!(
                "{}: finished already; skipping (--restart to rerun)",
                dir.display()
            ),
            (Found::Partial(lines), Existing::Refuse) => bail!(
                "{} holds a run stopped after {} rounds; pass --resume to continue it or --restart to start again",
                dir.display(),
                lines.len()
            ),
            (Found::Partial(_), Existing::Resume) => {}
        }
    }
    Ok(())
}

/// Runs the child processes `children` (a label and the arguments of this binary), `jobs`
/// at a time, each started as a slot frees; returns the labels of those that failed. When
/// several run at once, each child's model fits get the machine's cores shared out
/// ([`mead_world_model::FIT_THREADS_VAR`], unless it is set already), so that a fit's polling
/// helper thread does not take a core from another run.
pub fn run_children(jobs: usize, children: Vec<(String, Vec<String>)>) -> Result<Vec<String>> {
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let at_once = jobs.min(children.len()).max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let fit_threads = std::env::var_os(mead_world_model::FIT_THREADS_VAR)
        .is_none()
        .then(|| (cores / at_once).max(1).to_string());
    let mut pending = children;
    pending.reverse();
    let mut running: Vec<(String, Child)> = Vec::new();
    let mut failed = Vec::new();
    while !pending.is_empty() || !running.is_empty() {
        while running.len() < jobs {
            let Some((label, args)) = pending.pop() else {
                break;
            };
            let mut command = Command::new(&exe);
            command.args(args);
            if let Some(threads) = &fit_threads {
                command.env(mead_world_model::FIT_THREADS_VAR, threads);
            }
            let child = command
                .spawn()
                .with_context(|| format!("starting {label}"))?;
            running.push((label, child));
        }
        let mut i = 0;
        while i < running.len() {
            let status = running[i]
                .1
                .try_wait()
                .with_context(|| format!("waiting for {}", running[i].0))?;
            match status {
                Some(status) => {
                    let (label, _) = running.remove(i);
                    if !status.success() {
                        failed.push(label);
                    }
                }
                None => i += 1,
            }
        }
        if running.len() == jobs || pending.is_empty() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
    }
    Ok(failed)
}

/// The code this binary was built from (recorded by the build script: the commit, and
/// whether the code had uncommitted changes then), not the work tree's state now.
pub fn built_from() -> Provenance {
    Provenance {
        commit: env!("MEAD_BUILD_COMMIT").to_owned(),
        dirty: env!("MEAD_BUILD_DIRTY") == "true",
    }
}

/// The child process: one seed.
pub fn run_one(args: &[String]) -> Result<()> {
    let o = Options::parse(args)?;
    let config = o.load()?;
    let seed = config.seeds[0];
    let dir = o.out.join(&config.name).join(seed.to_string());
    if RunFolder::inspect(&dir)? == Found::Done && o.existing != Existing::Restart {
        return Ok(());
    }
    let opts = RunOptions {
        existing: o.existing,
        provenance: Some(built_from()),
        max_rounds: o.max_rounds,
        ..RunOptions::new(&o.out)
    };
    run_seed(&config, seed, &opts)?;
    Ok(())
}

/// The first exploration frame count at which the round's success reached `level`.
fn frames_to(dir: &Path, level: f64) -> Option<f64> {
    read_curve(dir)
        .ok()?
        .into_iter()
        .find(|p| p.1 >= level)
        .map(|p| p.0)
}

/// The parent process: all seeds, then the curve and a summary.
pub fn run(args: &[String]) -> Result<()> {
    let o = Options::parse(args)?;
    let config = o.load()?;
    check_folders(&config, &o)?;
    let children = config
        .seeds
        .iter()
        .map(|&seed| (format!("seed {seed}"), o.child_args(seed)))
        .collect();
    let failed = run_children(o.jobs, children)?;
    let curve = write_learning_curve(&config, &o.out)?;
    println!(
        "\n{} ({}): learning curve {}",
        config.name,
        config.task,
        curve.display()
    );
    println!(
        "{:>6} {:>8} {:>14} {:>14} {:>14}",
        "seed", "rounds", "final success", "frames to 0.8", "frames to 0.9"
    );
    for &seed in &config.seeds {
        let dir = o.out.join(&config.name).join(seed.to_string());
        let curve = if dir.join(METRICS_FILE).exists() {
            read_curve(&dir)?
        } else {
            Vec::new()
        };
        let fmt = |x: Option<f64>| x.map_or("-".to_owned(), |f| format!("{f:.0}"));
        println!(
            "{seed:>6} {:>8} {:>14} {:>14} {:>14}",
            curve.len(),
            curve
                .last()
                .map_or("-".to_owned(), |p| format!("{:.3}", p.1)),
            fmt(frames_to(&dir, 0.8)),
            fmt(frames_to(&dir, 0.9))
        );
    }
    if !failed.is_empty() {
        bail!(
            "{} failed (their output is above; what they wrote is kept)",
            failed.join(", ")
        );
    }
    Ok(())
}
