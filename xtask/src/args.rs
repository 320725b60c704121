//! Command-line helpers shared by the commands.

use anyhow::{Context, Result};

/// The whole number after the flag `name`, taken from `it`.
pub fn number(it: &mut std::slice::Iter<'_, String>, name: &str) -> Result<u64> {
    let v = it
        .next()
        .with_context(|| format!("{name} needs a number"))?;
    v.parse()
        .with_context(|| format!("{name} {v:?}: not a whole number"))
}

/// The value of `--jobs`: a positive number of processes.
pub fn jobs(v: &str) -> Result<usize> {
    v.parse()
        .ok()
        .filter(|&j| j > 0)
        .with_context(|| format!("--jobs {v:?}: expected a positive number"))
}
