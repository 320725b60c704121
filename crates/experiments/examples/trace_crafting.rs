//! Trains MEAD on a crafting task for some rounds and prints evaluation episodes step by step:
//! the state, the plan Dijkstra found, the behaviour taken and what happened.
//!
//! `cargo run --release -p mead-experiments --example trace_crafting -- <config.toml> <seed> <rounds> [episodes] [--set k=v ...]`

use mead_abstraction::{AbstractState, Behaviour, Identity, ObjectMap, rng::component_rng};
use mead_agents::MeadAgent;
use mead_experiments::mead_config;
use rand_chacha::rand_core::Rng as _;

mod common;

use common::TraceArgs;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let TraceArgs {
        config,
        seed,
        rounds,
        episodes,
    } = TraceArgs::parse()?;
    let spec = mead_envs::lookup(&config.task)?;
    let mut seeds = component_rng(seed, "behaviour-seeds");
    let items = config.env.behaviour_items;
    let explore = spec.make_crafting_abmdp(seeds.next_u64(), config.agent.k, items)?;
    let eval = spec.make_crafting_abmdp(seeds.next_u64(), config.agent.k, items)?;
    let map = explore.map().clone();
    let names: Vec<&str> = map.attributes().to_vec();
    let learner = mead_experiments::learner(&config, names.len(), seed)?;
    let mut agent = MeadAgent::new(
        explore,
        eval,
        learner,
        mead_config(&config),
        spec.goal.clone(),
        seed,
    )?;
    for _ in 0..rounds {
        let r = agent.run_round()?;
        eprintln!(
            "round {} frames {} success {:.2}",
            r.metrics.round, r.metrics.frames, r.metrics.eval_success
        );
    }
    let describe = |id: Identity| map.describe(id);
    let state = |x: &AbstractState| {
        x.items()
            .iter()
            .map(|i| format!("{}:{}", describe(i.identity), names[i.attribute.0 as usize]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let behaviour = |b: &Behaviour| {
        b.changes()
            .map(|c| {
                format!(
                    "{} {}->{}",
                    describe(c.item.identity),
                    names[c.item.attribute.0 as usize],
                    names[c.to.0 as usize]
                )
            })
            .collect::<Vec<_>>()
            .join(" & ")
    };
    let mut successes = 0;
    for ep in 0..episodes {
        let steps = agent.trace_eval_episode(1000 + ep as u64)?;
        let won = steps.iter().any(|s| s.outcome.reward > 0.5);
        successes += usize::from(won);
        println!(
            "=== episode {ep}: {} abstract steps, success {won}",
            steps.len()
        );
        for (i, s) in steps.iter().take(30).enumerate() {
            let plan = s.plan.as_ref().map_or("none".to_owned(), |(bs, p)| {
                let bs: Vec<String> = bs.iter().map(&behaviour).collect();
                format!("p={p:.2}: {}", bs.join(" | "))
            });
            println!(
                "{i:3} {{{}}}\n    plan {plan}\n    took {} : success {} frames {}",
                state(&s.state),
                behaviour(&s.behaviour),
                s.outcome.success,
                s.outcome.frames
            );
        }
    }
    println!("success {successes}/{episodes}");
    Ok(())
}
