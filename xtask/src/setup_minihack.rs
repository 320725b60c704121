//! `cargo xtask setup-minihack`: a Python environment for the real MiniHack inside the project
//! (`.venv-minihack`, git-ignored), with pinned packages (and TensorBoard, for reading run
//! folders back), checked by starting a task.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use mead_abstraction::Env;
use mead_envs::minihack::Task;
use mead_envs::minihack::nle::{NleConfig, NleEnv, VENV_DIR};

/// The pinned packages: the versions every measurement of the real game was made with
/// (`docs/minihack-game.md`, and the parity data `cargo xtask measure-real` writes), and
/// TensorBoard, whose reader the tests use on the run folders' event files.
pub const PACKAGES: [&str; 6] = [
    "nle==1.3.0",
    "minihack==1.0.2",
    "gymnasium==1.2.0",
    "numpy<3",
    // minihack imports pkg_resources, which setuptools 81 removed.
    "setuptools<81",
    "tensorboard==2.20.0",
];

fn run(cmd: &mut Command, what: &str) -> Result<()> {
    let status = cmd
        .status()
        .with_context(|| format!("{what}: cannot start {cmd:?}"))?;
    if !status.success() {
        bail!("{what} failed ({status}): {cmd:?}");
    }
    Ok(())
}

/// Creates (or updates) the environment under `root` and checks that every task starts.
pub fn setup(root: &Path, python: &str) -> Result<()> {
    let venv = root.join(VENV_DIR);
    let venv_python = venv.join("bin").join("python");
    if !venv_python.exists() {
        println!("creating {} with {python}", venv.display());
        run(
            Command::new(python).args(["-m", "venv"]).arg(&venv),
            "creating the virtual environment",
        )?;
    }
    println!("installing {}", PACKAGES.join(" "));
    run(
        Command::new(&venv_python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .args(PACKAGES),
        "installing the packages",
    )?;
    let config = NleConfig {
        python: Some(venv_python.clone()),
        ..NleConfig::default()
    };
    for task in Task::ALL {
        let mut env = NleEnv::new(task, config.clone())
            .with_context(|| format!("starting {}", task.gym_id()))?;
        let (obs, _) = env.reset(1)?;
        let hero = obs.hero();
        env.step(0)?;
        println!("  {:40} starts (hero at {hero:?})", task.gym_id());
    }
    println!(
        "ready: the real MiniHack runs with {} (found without configuration from this folder)",
        venv_python.display()
    );
    Ok(())
}
