//! Trains an agent for some rounds and prints evaluation episodes step by step: the state,
//! the plan the agent found (for a planning agent), the behaviour taken and what happened.
//! Any task, any agent: both are built as `cargo xtask experiment` builds them, so the rounds
//! repeat a run's.
//!
//! `cargo run --release -p mead-experiments --example trace -- <config.toml> <seed> <rounds> [episodes] [k=v ...]`
//!
//! - `MEAD_TRACE_MODEL=<dir>`: after the rounds the agent saves what it learned there, and a
//!   later call with 0 rounds loads it instead of training (an A/B of a planner change on one
//!   fixed model takes seconds).
//! - `MEAD_TRACE_POLICY=<run folder>/behaviour_policy`: the trained policy of a config on
//!   learned behaviours.
//! - `MEAD_TRACE_EXPLAIN=1` lists the model's 12 likeliest candidates at each step;
//!   `MEAD_TRACE_QUIET=1` prints only the success count.

use std::sync::Arc;

use mead_abstraction::{AbstractEnv, AbstractState, Behaviour};
use mead_envs::{BehaviourSource, TaskOptions};
use mead_low_level::BehaviourKind;

mod common;

use common::TraceArgs;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let TraceArgs {
        config,
        seed,
        rounds,
        episodes,
    } = TraceArgs::parse()?;
    let spec = mead_envs::resolve(&config.task, &config.env)?;
    let behaviours = match config.behaviours.kind {
        BehaviourKind::Scripted => BehaviourSource::Scripted,
        BehaviourKind::Learned => {
            let dir = std::env::var_os("MEAD_TRACE_POLICY")
                .ok_or("learned behaviours: set MEAD_TRACE_POLICY=<run folder>/behaviour_policy")?;
            BehaviourSource::Learned {
                policy: Arc::new(mead_low_level::Ppo::load(dir, 0)?),
                greedy: config.behaviours.greedy,
                radius: config.behaviours.radius,
            }
        }
    };
    let options = TaskOptions::new(0, config.agents.agent.k)
        .with_env(&config.env)
        .with_behaviours(behaviours);
    let mut agent = mead_agents::build_agent(&config.agents, &spec.goal, seed, &mut |s| {
        let options = TaskOptions {
            behaviour_seed: s,
            ..options.clone()
        };
        spec.build(&options)
            .map_err(Box::<dyn std::error::Error>::from)
    })?;
    let saved = std::env::var_os("MEAD_TRACE_MODEL").map(std::path::PathBuf::from);
    if let (Some(dir), 0) = (&saved, rounds) {
        agent.load(dir)?;
        eprintln!("loaded the agent from {}", dir.display());
    }
    for _ in 0..rounds {
        let r = agent.run_round()?;
        eprintln!(
            "round {} frames {} success {:.2}",
            r.metrics.round, r.metrics.frames, r.metrics.eval_success
        );
    }
    if let (Some(dir), 1..) = (&saved, rounds) {
        agent.save(dir)?;
        eprintln!("saved the agent to {}", dir.display());
    }
    let quiet = std::env::var_os("MEAD_TRACE_QUIET").is_some();
    let explain = std::env::var_os("MEAD_TRACE_EXPLAIN").is_some();
    let mut successes = 0;
    for ep in 0..episodes {
        let steps = agent.trace_episode(1000 + ep as u64)?;
        successes += usize::from(steps.last().is_some_and(|s| s.outcome.reward > 0.5));
        if quiet {
            continue;
        }
        let abmdp = agent.eval_abmdp();
        println!(
            "=== episode {ep}: {} abstract steps, final reward {}",
            steps.len(),
            steps.last().map_or(0.0, |s| s.outcome.reward)
        );
        for (i, s) in steps.iter().take(40).enumerate() {
            let plan = s.plan.as_ref().map_or("none".to_owned(), |(bs, p)| {
                let bs: Vec<String> = bs.iter().map(|b| behaviour(abmdp, b)).collect();
                format!("p={p:.2}: {}", bs.join(", "))
            });
            if let (true, Some(model)) = (explain, agent.world_model()) {
                let cands = abmdp.candidates_of(&s.state);
                let mut probs = Vec::new();
                model.success_probs(&s.state, &cands, &mut probs);
                let mut ranked: Vec<_> = cands.iter().zip(&probs).collect();
                ranked.sort_by(|a, b| b.1.total_cmp(a.1));
                for (b, p) in ranked.iter().take(12) {
                    println!("      f={p:.3} {}", behaviour(abmdp, b));
                }
            }
            println!(
                "{i:3} {{{}}}\n    plan {plan}\n    took {} : success {} frames {}",
                state(abmdp, &s.state),
                behaviour(abmdp, &s.behaviour),
                s.outcome.success,
                s.outcome.frames
            );
        }
    }
    println!("success {successes}/{episodes}");
    Ok(())
}

/// "item:attribute, ..." of a state.
fn state(abmdp: &dyn AbstractEnv, x: &AbstractState) -> String {
    let names = abmdp.attributes();
    x.items()
        .iter()
        .map(|i| {
            format!(
                "{}:{}",
                abmdp.describe(i.identity),
                names[i.attribute.0 as usize]
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// "item attribute -> new attribute" of each change of a behaviour.
fn behaviour(abmdp: &dyn AbstractEnv, b: &Behaviour) -> String {
    let names = abmdp.attributes();
    b.changes()
        .map(|c| {
            format!(
                "{} {} -> {}",
                abmdp.describe(c.item.identity),
                names[c.item.attribute.0 as usize],
                names[c.to.0 as usize]
            )
        })
        .collect::<Vec<_>>()
        .join(" & ")
}
