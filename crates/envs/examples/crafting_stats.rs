//! Prints, for the three crafting tasks, the statistics that `docs/crafting.md` gives as
//! measured on the original ("Measured on the original"): spawn layout frequencies, the
//! scripted behaviours under the oracle plan (k = 8 and 16), the uniform-random policy's
//! success, and the random policy's speed in steps per second.
//!
//! `cargo run --release -p mead-envs --example crafting_stats -- [oracle_episodes] [random_episodes]`

use std::time::Instant;

use mead_abstraction::Env;
use mead_abstraction::rng::{below, component_rng};
use mead_envs::crafting::{
    CraftingConfig, CraftingEnv, CraftingObs, CraftingTask, ObjectKind, make_abmdp, rollout,
};

fn arg(i: usize, default: u64) -> u64 {
    match std::env::args().nth(i) {
        None => default,
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("argument {i} must be a whole number, got {a:?}");
            std::process::exit(2)
        }),
    }
}

/// (any spawned object behind the door, the agent starts on an object or the switch).
fn layout(obs: &CraftingObs) -> (bool, bool) {
    let wall = obs.wall();
    let mut behind = false;
    for (i, c) in obs.cells().iter().enumerate() {
        let p = mead_envs::crafting::Pos::from_index(i);
        if c.object.is_some_and(|o| o.kind != ObjectKind::Key) && wall.on_far_side(p) {
            behind = true;
        }
    }
    let here = obs.cell(obs.agent());
    (behind, here.object.is_some() || here.switch)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let oracle_episodes = arg(1, 1000);
    let random_episodes = arg(2, 20_000);
    for task in CraftingTask::ALL {
        let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
        let resets: u64 = std::env::var("RESETS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(4000);
        let (mut behind, mut on) = (0u32, 0u32);
        for seed in 0..resets {
            let (obs, _) = env.reset(seed)?;
            let (b, o) = layout(obs);
            behind += u32::from(b);
            on += u32::from(o);
        }
        println!(
            "{:8} spawns: door needed {:.3}, agent starts on an object {:.3} (n = {resets})",
            task.slug(),
            f64::from(behind) / resets as f64,
            f64::from(on) / resets as f64
        );
        for k in [8, 16] {
            let mut abmdp = make_abmdp(task, 1, k)?;
            let s = rollout::oracle(&mut abmdp, oracle_episodes, 0)?;
            let (f, fsd) = s.frames();
            let (a, asd) = s.abstract_steps();
            println!(
                "{:8} oracle k={k:2}: success {:.4}, steps {f:.2} (sd {fsd:.2}, max {}), abstract steps {a:.2} (sd {asd:.2}), failed options {:.2} (n = {})",
                task.slug(),
                s.success_rate(),
                s.max_frames(),
                s.mean_failed_options(),
                s.n()
            );
        }
        let r = rollout::random_policy(&mut env, random_episodes, 0)?;
        println!(
            "{:8} random: success {:.4} ({} of {}), mean length {:.1}",
            task.slug(),
            r.success_rate(),
            r.successes,
            r.episodes,
            r.mean_steps()
        );
    }
    // Raw speed: a uniform-random policy on the 4 Steps world, resets included.
    let mut env = CraftingEnv::new(CraftingTask::FourSteps.world(), CraftingConfig::default());
    let mut rng = component_rng(0, "speed");
    let target = 20_000_000u64;
    let start = Instant::now();
    let (mut steps, mut seed, mut successes) = (0u64, 0u64, 0u64);
    env.reset(seed)?;
    while steps < target {
        let step = env.step(below(&mut rng, 8) as usize)?;
        steps += 1;
        if step.done() {
            successes += u64::from(step.terminated);
            seed += 1;
            env.reset(seed)?;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "speed: {:.2} M random steps/s ({steps} steps, {seed} episodes, {successes} successes, {secs:.2} s)",
        steps as f64 / secs / 1e6
    );
    Ok(())
}
