//! Success of a task's behaviours, scripted or learned, per (attribute → new attribute, item
//! kind), under uniformly random proposals of the candidates. The task is a MiniHack-lite
//! slug (`levitate-potion`) or any task id with learned behaviours (`crafting/2-steps`).
//!
//! `cargo run --release -p mead-experiments --example behaviour_success -- <task> <scripted | policy-dir> [greedy|sample] [episodes]`
//! e.g. `... -- levitate-potion runs/levitate-potion-learned/0/behaviour_policy sample 300`

use std::collections::BTreeMap;

use mead_abstraction::rng::{below, component_rng};
use mead_envs::minihack::Task;

mod lite_behaviours;

use lite_behaviours::{LiteAbMdp, task_abmdp};

type Table = BTreeMap<(String, String, String), (u32, u32)>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: behaviour_success <task> <scripted | policy-dir> [greedy|sample] [episodes]";
    let task = args.first().ok_or(usage)?;
    let id = match Task::from_name(task) {
        Some(t) => format!("minihack/{}", t.slug()),
        None => task.clone(),
    };
    let source = args.get(1).ok_or(usage)?;
    let greedy = args.get(2).is_none_or(|m| m == "greedy");
    let episodes: u64 = args.get(3).map_or(Ok(300), |e| e.parse())?;
    let table = tally(task_abmdp(&id, source, greedy)?, episodes);
    println!("attribute -> new attribute, item: success (attempts)");
    for ((from, to, item), (n, s)) in &table {
        if *s > 0 {
            println!(
                "{from} -> {to}, {item}: {:.3} ({n})",
                f64::from(*s) / f64::from(*n)
            );
        }
    }
    Ok(())
}

fn tally(mut abmdp: LiteAbMdp, episodes: u64) -> Table {
    let mut rng = component_rng(3, "behaviour-success");
    let mut table = Table::new();
    let names = abmdp.attributes().to_vec();
    for episode in 0..episodes {
        abmdp.reset(episode).expect("the task resets");
        while !abmdp.is_done() {
            let candidates = abmdp.candidates();
            let b = candidates[below(&mut rng, candidates.len() as u32) as usize];
            let step = abmdp.step(&b).expect("a candidate applies");
            let item = abmdp.describe(b.item.identity);
            let kind = item.rsplit(' ').next().unwrap_or("?").to_owned();
            let key = (
                names[b.item.attribute.0 as usize].to_owned(),
                names[b.to.0 as usize].to_owned(),
                kind,
            );
            let entry = table.entry(key).or_default();
            entry.0 += 1;
            entry.1 += u32::from(step.success);
        }
    }
    table
}
