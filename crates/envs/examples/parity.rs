//! Prints the parity table of the lite port against the measured real game (the data file
//! `crates/envs/data/minihack/parity-real.json`, re-measured by `cargo xtask measure-real`).
//!
//! `cargo run --release -p mead-envs --example parity -- [scale]` (scale multiplies the
//! default episode counts).

use mead_envs::minihack::parity::{self, Effort};

fn main() {
    let scale: f64 = std::env::args()
        .nth(1)
        .map_or(1.0, |a| a.parse().expect("scale"));
    let d = Effort::default();
    let effort = Effort {
        random_episodes: (d.random_episodes as f64 * scale) as usize,
        expert_episodes: (d.expert_episodes as f64 * scale) as usize,
        bolt_trials: (d.bolt_trials as f64 * scale) as usize,
        resets: (d.resets as f64 * scale) as usize,
    };
    let rows = parity::rows(&effort).expect("lite runs");
    // The table ends with the summary: parity rows within tolerance, and the consistency check.
    print!("{}", parity::table(&rows));
}
