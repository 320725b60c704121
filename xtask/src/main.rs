//! The mead command line: `cargo xtask <command>`.
//!
//! Commands:
//! - `bench envs [--steps N] [--resets N] [--real-steps N] [--real-resets N] [--no-real]`:
//!   steps/s and resets/s of every lite MiniHack task under a uniform random policy and under
//!   the scripted expert, next to the real game (lite/real ratios) when `nle` and `minihack`
//!   are importable.

mod bench_envs;

use std::path::PathBuf;

use anyhow::{Result, bail};

const USAGE: &str = "usage: cargo xtask <command>

commands:
  bench envs [--steps N] [--resets N] [--real-steps N] [--real-resets N] [--no-real]
      throughput of every lite MiniHack task (random policy, resets, expert), next to the
      real game when `nle` and `minihack` are importable (set MEAD_PYTHON to pick a Python)";

/// The workspace root (xtask lives one level below it).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask is inside the workspace")
        .to_path_buf()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["bench", "envs", ..] => {
            let options = bench_envs::Options::parse(&args[2..])?;
            bench_envs::run(&root(), &options)
        }
        ["bench", other, ..] => bail!("unknown benchmark {other:?}; known: envs\n\n{USAGE}"),
        ["help" | "--help" | "-h"] | [] => {
            println!("{USAGE}");
            Ok(())
        }
        [other, ..] => bail!("unknown command {other:?}\n\n{USAGE}"),
    }
}
