//! What failed behaviours do from the states that hold a task object (e.g. the potion),
//! scripted or learned, under uniformly random proposals: how often the failure ended the
//! episode, left the state unchanged, or changed something else. A learned policy that
//! quaffs the held potion when asked for another behaviour ends the episode, and exploration
//! then seldom tries the right behaviour from such a state (docs/behaviour-learning.md).
//!
//! `cargo run --release -p mead-experiments --example held_failures -- <task> <scripted | policy-dir> <object word> [episodes]`
//! e.g. `... -- levitate-potion runs/levitate-potion-learned/1/behaviour_policy potion 400`

use mead_abstraction::rng::{below, component_rng};
use mead_envs::minihack::Task;

mod lite_behaviours;

use lite_behaviours::{LiteAbMdp, task_abmdp};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: held_failures <task> <scripted | policy-dir> <object word> [episodes]";
    let task = args.first().and_then(|t| Task::from_name(t)).ok_or(usage)?;
    let source = args.get(1).ok_or(usage)?;
    let object = args.get(2).ok_or(usage)?;
    let episodes: u64 = args.get(3).map_or(Ok(400), |e| e.parse())?;
    let counts = tally(
        task_abmdp(&format!("minihack/{}", task.slug()), source, false)?,
        object,
        episodes,
    )?;
    println!(
        "episodes that held the {object}: {} of {episodes}",
        counts.held_episodes
    );
    println!(
        "failed attempts from those states: {}; they ended the episode {} (with the task's reward {}), left the state unchanged {}, took {:.1} frames on average",
        counts.failed,
        counts.ended,
        counts.rewarded,
        counts.unchanged,
        counts.frames as f64 / counts.failed.max(1) as f64
    );
    Ok(())
}

/// Failed attempts from the states holding the object.
#[derive(Default)]
struct Counts {
    held_episodes: u64,
    failed: u64,
    ended: u64,
    rewarded: u64,
    unchanged: u64,
    frames: u64,
}

fn tally(
    mut abmdp: LiteAbMdp,
    object: &str,
    episodes: u64,
) -> Result<Counts, Box<dyn std::error::Error>> {
    let mut rng = component_rng(3, "held-failures");
    let names = abmdp.attributes().to_vec();
    let mut counts = Counts::default();
    for episode in 0..episodes {
        abmdp.reset(episode)?;
        let mut held_once = false;
        while !abmdp.is_done() {
            let state = abmdp.state().clone();
            let held = state.items().iter().any(|i| {
                names[i.attribute.0 as usize] == "in_inventory"
                    && abmdp.describe(i.identity).contains(object)
            });
            let candidates = abmdp.candidates();
            let b = candidates[below(&mut rng, candidates.len() as u32) as usize];
            let step = abmdp.step(&b)?;
            held_once |= held;
            if held && !step.success {
                counts.failed += 1;
                counts.frames += u64::from(step.frames);
                counts.ended += u64::from(abmdp.is_done());
                counts.rewarded += u64::from(step.reward > 0.5);
                counts.unchanged += u64::from(abmdp.state() == &state);
            }
        }
        counts.held_episodes += u64::from(held_once);
    }
    Ok(counts)
}
