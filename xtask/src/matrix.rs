//! `cargo xtask matrix <matrix.toml> [--jobs N] [--out runs] [--set key=value ...] [--smoke]
//! [--cell I] [--emit slurm|github] [--list] [--report]`: every cell of an ablation matrix, each
//! seed in a process of its own, resuming what the cells' folders hold, then the report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use mead_experiments::{
    CONFIG_FILE, Cell, ExperimentConfig, Found, Matrix, RunFolder, write_learning_curve,
    write_matrix_report,
};

use crate::experiment::{self, run_children};

/// The SLURM script `--emit slurm` writes beside the cells.
pub const SLURM_FILE: &str = "matrix.slurm";

/// Parsed options of `matrix`.
#[derive(Debug)]
pub struct Options {
    /// The matrix file.
    pub file: PathBuf,
    /// Seeds run at the same time.
    pub jobs: usize,
    /// The root of the run folders.
    pub out: PathBuf,
    /// `--set` overrides for every cell.
    pub sets: Vec<String>,
    /// Add the matrix's smoke overrides.
    pub smoke: bool,
    /// Only this cell (an index or a name).
    pub cell: Option<String>,
    /// Write the SLURM array script instead of running.
    pub emit_slurm: bool,
    /// Print the cells as entries of the GitHub Actions workflow's job matrix instead.
    pub emit_github: bool,
    /// Print the cells instead of running.
    pub list: bool,
    /// Only write the report from what the folders hold.
    pub report: bool,
}

impl Options {
    /// Parses the arguments after `matrix`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut it = args.iter();
        let mut file = None;
        let mut o = Options {
            file: PathBuf::new(),
            jobs: 1,
            out: PathBuf::from("runs"),
            sets: Vec::new(),
            smoke: false,
            cell: None,
            emit_slurm: false,
            emit_github: false,
            list: false,
            report: false,
        };
        while let Some(arg) = it.next() {
            let mut value = |name: &str| {
                it.next()
                    .cloned()
                    .with_context(|| format!("{name} needs a value"))
            };
            match arg.as_str() {
                "--jobs" => o.jobs = crate::args::jobs(&value("--jobs")?)?,
                "--out" => o.out = PathBuf::from(value("--out")?),
                "--set" => o.sets.push(value("--set")?),
                "--smoke" => o.smoke = true,
                "--cell" => o.cell = Some(value("--cell")?),
                "--emit" => match value("--emit")?.as_str() {
                    "slurm" => o.emit_slurm = true,
                    "github" => o.emit_github = true,
                    other => bail!("--emit {other:?}: the formats are slurm and github"),
                },
                "--list" => o.list = true,
                "--report" => o.report = true,
                flag if flag.starts_with("--") => bail!(
                    "unknown option {flag:?} for `matrix` (known: --jobs, --out, --set, --smoke, --cell, --emit slurm|github, --list, --report)"
                ),
                path if file.is_none() => file = Some(PathBuf::from(path)),
                extra => bail!("unexpected argument {extra:?}: give one matrix file"),
            }
        }
        o.file =
            file.context("`matrix` needs a matrix file, e.g. configs/matrix/paper-ablations.toml")?;
        if [o.emit_slurm, o.emit_github, o.list, o.report]
            .iter()
            .filter(|&&b| b)
            .count()
            > 1
        {
            bail!("--emit, --list and --report each do one thing: give one of them");
        }
        if o.cell.is_some() && (o.emit_slurm || o.emit_github || o.report) {
            bail!("--cell runs one cell; --emit and --report are about every cell");
        }
        Ok(o)
    }

    /// The overrides of every cell: the smoke ones (with `--smoke`), then `--set`'s.
    fn extra(&self, matrix: &Matrix) -> Vec<String> {
        let mut extra = if self.smoke {
            matrix.smoke.clone()
        } else {
            Vec::new()
        };
        extra.extend(self.sets.iter().cloned());
        extra
    }
}

/// A word for a shell script, single-quoted.
fn quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

/// The SLURM array script: one array task per cell, each running `--cell
/// $SLURM_ARRAY_TASK_ID` with the cell's CPUs as `--jobs`.
fn slurm_script(matrix: &Matrix, o: &Options, cells: &[Cell]) -> Result<String> {
    let here = std::env::current_dir().context("the current folder")?;
    let absolute = |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            here.join(p)
        }
    };
    let exe = std::env::current_exe().context("finding the xtask binary")?;
    let dir = absolute(&matrix.dir(&o.out));
    let slurm = &matrix.slurm;
    let mut s = String::from("#!/usr/bin/env bash\n");
    let _ = writeln!(
        s,
        "# The {} cells of {} as a SLURM job array (written by `cargo xtask matrix --emit slurm`).",
        cells.len(),
        o.file.display()
    );
    let _ = writeln!(s, "# Submit: sbatch {}", dir.join(SLURM_FILE).display());
    let _ = writeln!(
        s,
        "# Afterwards: cargo xtask matrix {} --out {} --report",
        o.file.display(),
        o.out.display()
    );
    let _ = writeln!(
        s,
        "# A cell that was stopped resumes where its folders stop."
    );
    let _ = writeln!(s, "#SBATCH --job-name=mead-{}", matrix.name);
    let _ = writeln!(s, "#SBATCH --array=0-{}", cells.len() - 1);
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", slurm.cpus_per_task);
    let _ = writeln!(s, "#SBATCH --time={}", slurm.time);
    let _ = writeln!(s, "#SBATCH --mem={}", slurm.mem);
    if let Some(partition) = &slurm.partition {
        let _ = writeln!(s, "#SBATCH --partition={partition}");
    }
    let _ = writeln!(s, "#SBATCH --output={}/slurm-%A_%a.log", dir.display());
    for cell in cells {
        let _ = writeln!(s, "# cell {}: {}", cell.index, cell.name);
    }
    s.push_str("set -euo pipefail\n");
    let _ = writeln!(s, "cd {}", quote(&here.display().to_string()));
    let mut line = vec![
        quote(&exe.display().to_string()),
        "matrix".into(),
        quote(&absolute(&o.file).display().to_string()),
        "--out".into(),
        quote(&absolute(&o.out).display().to_string()),
    ];
    if o.smoke {
        line.push("--smoke".into());
    }
    for set in &o.sets {
        line.push("--set".into());
        line.push(quote(set));
    }
    line.extend([
        "--cell".into(),
        "\"$SLURM_ARRAY_TASK_ID\"".into(),
        "--jobs".into(),
        format!("\"${{SLURM_CPUS_PER_TASK:-{}}}\"", slurm.cpus_per_task),
    ]);
    let _ = writeln!(s, "exec {}", line.join(" "));
    Ok(s)
}

/// Refuses a cell folder written with another config (the matrix file or the overrides
/// changed since), naming it, before any cell starts; says whether the seed is finished.
///
/// A finished seed counts as the same when its saved config reads back as the cell's (so
/// keys added to the code since, at their defaults, do not make it stale); a stopped one must
/// match the text exactly, as its resumed process checks.
fn check_folder(config: &ExperimentConfig, out: &Path, cell: &Cell, seed: u64) -> Result<bool> {
    let dir = config.seed_dir(out, seed);
    let found = RunFolder::inspect(&dir)?;
    if found == Found::Fresh {
        return Ok(false);
    }
    // The seed's own process writes the config with its seed alone.
    let mut own = config.clone();
    own.seeds = vec![seed];
    let same = if found == Found::Done {
        RunFolder::holds_config(&dir, &own)
    } else {
        std::fs::read_to_string(dir.join(CONFIG_FILE)).unwrap_or_default() == own.to_toml()
    };
    if !same {
        bail!(
            "cell {} ({}) seed {seed}: {} was run with another config than the matrix now gives (the matrix file or the overrides changed); move it away, or run with the same ones",
            cell.index,
            cell.name,
            dir.display()
        );
    }
    Ok(found == Found::Done)
}

/// `matrix ...`.
pub fn run(args: &[String]) -> Result<()> {
    let o = Options::parse(args)?;
    let matrix = Matrix::load(&o.file)?;
    let extra = o.extra(&matrix);
    let cells = match &o.cell {
        Some(selector) => vec![matrix.cell(selector)?],
        None => matrix.cells(),
    };
    let configs = cells
        .iter()
        .map(|cell| matrix.cell_config(cell, &extra))
        .collect::<Result<Vec<_>, _>>()?;
    let dir = matrix.dir(&o.out);
    if o.list {
        for (cell, config) in cells.iter().zip(&configs) {
            println!(
                "{:>3} {:40} {:28} {}",
                cell.index,
                cell.name,
                config.task,
                cell.sets.join(" ")
            );
        }
        return Ok(());
    }
    if o.emit_github {
        // The workflow names a matrix by its file's stem (its test checks that it is the name).
        println!(
            "# the ablations job's strategy.matrix.include entries of {}:",
            o.file.display()
        );
        for cell in &cells {
            println!(
                "          - {{ matrix: {}, cell: {} }}",
                matrix.name, cell.name
            );
        }
        return Ok(());
    }
    if o.emit_slurm {
        let script = slurm_script(&matrix, &o, &cells)?;
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(SLURM_FILE);
        std::fs::write(&path, script).with_context(|| format!("writing {}", path.display()))?;
        println!(
            "{}: {} cells as a SLURM array; submit with `sbatch {}`",
            path.display(),
            cells.len(),
            path.display()
        );
        return Ok(());
    }
    if !o.report {
        let mut children = Vec::new();
        let mut done = 0;
        for (cell, config) in cells.iter().zip(&configs) {
            let cell_options = experiment::Options::for_cell(
                &matrix.base,
                matrix.cell_sets(cell, &extra),
                dir.clone(),
            );
            for &seed in &config.seeds {
                if check_folder(config, &dir, cell, seed)? {
                    done += 1;
                } else {
                    children.push((
                        format!("cell {} ({}) seed {seed}", cell.index, cell.name),
                        cell_options.child_args(seed),
                    ));
                }
            }
        }
        eprintln!(
            "matrix {}: {} cells, {} seed runs to do ({done} finished already), {} at a time",
            matrix.name,
            cells.len(),
            children.len(),
            o.jobs
        );
        let failed = run_children(o.jobs, children)?;
        for config in &configs {
            if config.seeds.iter().any(|&s| {
                config
                    .seed_dir(&dir, s)
                    .join(mead_experiments::METRICS_FILE)
                    .exists()
            }) {
                write_learning_curve(config, &dir)?;
            }
        }
        if !failed.is_empty() {
            bail!(
                "{} failed (their output is above; what they wrote is kept, and the next run resumes it)",
                failed.join(", ")
            );
        }
        if o.cell.is_some() {
            println!(
                "cell {} done in {}; the report: cargo xtask matrix {} --report",
                cells[0].name,
                dir.join(&cells[0].name).display(),
                o.file.display()
            );
            return Ok(());
        }
    }
    let (text, charts) = write_matrix_report(&matrix, &o.out, &extra)?;
    print!("{text}");
    println!(
        "\nreport: {}; charts: {}",
        dir.join(mead_experiments::MATRIX_REPORT_FILE).display(),
        charts
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
