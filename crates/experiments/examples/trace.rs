//! Trains MEAD for some rounds and prints evaluation episodes step by step: the state, the
//! plan Dijkstra found, the behaviour taken and what happened.
//!
//! `cargo run --release -p mead-experiments --example trace -- <config.toml> <seed> <rounds> [episodes] [k=v ...]`
//! With `MEAD_TRACE_MODEL=<dir>` the trained attention model is saved there, and a later call
//! with 0 rounds loads it instead of training. A config on learned behaviours needs
//! `MEAD_TRACE_POLICY=<run folder>/behaviour_policy`; the agent is then built as the run built
//! it, so its rounds repeat the run's. `MEAD_TRACE_EXPLAIN=1` lists the model's 12 likeliest
//! candidates at each step; `MEAD_TRACE_QUIET=1` prints only the success count.

use std::sync::Arc;

use mead_abstraction::{AbMdp, Behaviours, ObjectMap, rng::component_rng};
use mead_agents::AttentionLearner;
use mead_agents::MeadAgent;
use mead_envs::minihack::{MiniHackEnv, MiniHackMap, NleObs};
use mead_experiments::{
    BehaviourKind, attention_config, identity_embedder, learned_abmdp, mead_config,
    minihack_policy_input,
};
use rand_chacha::rand_core::Rng as _;

mod common;

use common::TraceArgs;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = TraceArgs::parse()?;
    let config = &args.config;
    let spec = mead_envs::lookup(&config.task)?;
    let mut seeds = component_rng(args.seed, "behaviour-seeds");
    let (s1, s2) = (seeds.next_u64(), seeds.next_u64());
    if config.behaviours.kind == BehaviourKind::Learned {
        let dir = std::env::var_os("MEAD_TRACE_POLICY")
            .ok_or("learned behaviours: set MEAD_TRACE_POLICY=<run folder>/behaviour_policy")?;
        let task = spec
            .minihack_task()
            .ok_or("learned behaviours need a MiniHack task")?;
        let policy = Arc::new(mead_low_level::Ppo::load(dir, 0)?);
        let input = Arc::new(minihack_policy_input(config, task));
        let make = |s| learned_abmdp(config, &spec, &policy, &input, s);
        return trace(&args, make(s1)?, make(s2)?, &spec.goal);
    }
    let explore = spec.make_abmdp(s1, config.agent.k)?;
    let eval = spec.make_abmdp(s2, config.agent.k)?;
    trace(&args, explore, eval, &spec.goal)
}

/// Trains MEAD on `explore` for `args.rounds` rounds and traces `args.episodes` evaluation
/// episodes on `eval`.
fn trace<B: Behaviours<NleObs>>(
    args: &TraceArgs,
    explore: AbMdp<MiniHackEnv, MiniHackMap, B>,
    eval: AbMdp<MiniHackEnv, MiniHackMap, B>,
    goal: &mead_abstraction::Goal,
) -> Result<(), Box<dyn std::error::Error>> {
    let &TraceArgs {
        ref config,
        seed,
        rounds,
        episodes,
    } = args;
    let saved = std::env::var_os("MEAD_TRACE_MODEL").map(std::path::PathBuf::from);
    let n_attr = explore.map().attributes().len();
    let names: Vec<&str> = explore.map().attributes().to_vec();
    let describe =
        |id: mead_abstraction::Identity| mead_envs::minihack::glyphs::describe(id.0 as i16);
    let learner = match (&saved, rounds) {
        (Some(dir), 0) => {
            let embedder = std::sync::Arc::new(
                mead_abstraction::embedding::HashedTextEmbedder::new(config.model.identity_dim),
            );
            AttentionLearner::from_model(mead_world_model::AttentionModel::load(dir, embedder)?)
        }
        _ => AttentionLearner::with_embedder(
            attention_config(&config.model),
            n_attr,
            seed,
            identity_embedder(&config.model),
        )?,
    };
    let mut agent = MeadAgent::new(
        explore,
        eval,
        learner,
        mead_config(config),
        goal.clone(),
        seed,
    )?;
    let mut last = None;
    for _ in 0..rounds {
        let r = agent.run_round()?;
        eprintln!(
            "round {} frames {} success {:.2}",
            r.metrics.round, r.metrics.frames, r.metrics.eval_success
        );
        last = Some(r);
    }
    if let (Some(dir), Some(_)) = (&saved, &last) {
        agent.learner().attention().save(dir)?;
        eprintln!("saved the model to {}", dir.display());
    }
    let item = |i: mead_abstraction::Item| {
        format!("{}:{}", describe(i.identity), names[i.attribute.0 as usize])
    };
    let quiet = std::env::var_os("MEAD_TRACE_QUIET").is_some();
    let mut successes = 0;
    for ep in 0..episodes {
        let steps = agent.trace_eval_episode(1000 + ep as u64)?;
        successes += usize::from(steps.last().is_some_and(|s| s.outcome.reward > 0.5));
        if quiet {
            continue;
        }
        println!(
            "=== episode {ep}: {} abstract steps, final reward {}",
            steps.len(),
            steps.last().map_or(0.0, |s| s.outcome.reward)
        );
        for (i, s) in steps.iter().take(40).enumerate() {
            let state: Vec<String> = s.state.items().iter().map(|&x| item(x)).collect();
            let plan = s.plan.as_ref().map_or("none".to_owned(), |(bs, p)| {
                format!(
                    "p={p:.2}: {}",
                    bs.iter()
                        .map(|b| format!("{} -> {}", item(b.item), names[b.to.0 as usize]))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            });
            if std::env::var_os("MEAD_TRACE_EXPLAIN").is_some() {
                let cands = mead_abstraction::single_item_behaviours(&s.state, names.len());
                let mut probs = Vec::new();
                mead_abstraction::SuccessModel::success_probs(
                    agent.learner().compiled(),
                    &s.state,
                    &cands,
                    &mut probs,
                );
                let mut ranked: Vec<_> = cands.iter().zip(&probs).collect();
                ranked.sort_by(|a, b| b.1.total_cmp(a.1));
                for (b, p) in ranked.iter().take(12) {
                    println!(
                        "      f={p:.3} {} -> {}",
                        item(b.item),
                        names[b.to.0 as usize]
                    );
                }
            }
            println!(
                "{i:3} {{{}}}\n    plan {plan}\n    took {} -> {} : success {} frames {}",
                state.join(", "),
                item(s.behaviour.item),
                names[s.behaviour.to.0 as usize],
                s.outcome.success,
                s.outcome.frames
            );
        }
    }
    println!("success {successes}/{episodes}");
    Ok(())
}
