//! Replays real-game traces (from `xtask/python/lockstep_trace.py`) on the lite port, step by
//! step, and reports the first difference of each episode.
//!
//! `cargo run --release -p mead-envs --example lockstep -- <task-slug> <trace.jsonl> [max-report]`

use mead_abstraction::Env;
use mead_envs::minihack::lite::{RANDOM_OUTCOMES, Scenario};
use mead_envs::minihack::{LiteEnv, Task};
use serde_json::Value;

fn lite_frame(env: &LiteEnv, task: Task) -> Value {
    let obs = env.observation();
    let room = task.room();
    let inv: Vec<Value> = obs
        .inventory()
        .map(|s| serde_json::json!([char::from(s.letter).to_string(), s.glyph, s.text]))
        .collect();
    let cells: Vec<i64> = (0..room.cells())
        .map(|i| {
            let (x, y) = room.pos(i);
            i64::from(obs.glyph_at(x, y))
        })
        .collect();
    serde_json::json!({
        "msg": obs.message(),
        "msgs": obs.messages,
        "pos": [obs.hero().0, obs.hero().1],
        "t": obs.time(),
        "hp": obs.blstats[10],
        "cond": obs.blstats[25],
        "inv": inv,
        "room": cells,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = Task::from_name(&args[1]).expect("task slug");
    let text = std::fs::read_to_string(&args[2]).expect("trace file");
    let max_report: usize = args.get(3).map_or(20, |a| a.parse().unwrap());
    let mut env = LiteEnv::new(task);
    let (mut episodes, mut clean, mut stopped_random, mut steps_compared) = (0, 0, 0, 0usize);
    let mut reported = 0;
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for line in text.lines() {
        let ep: Value = serde_json::from_str(line).expect("json");
        let init = &ep["init"];
        let objects: Vec<((i32, i32), i16)> = init["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                (
                    (o[0].as_i64().unwrap() as i32, o[1].as_i64().unwrap() as i32),
                    o[2].as_i64().unwrap() as i16,
                )
            })
            .collect();
        if objects.is_empty() || init["message"].as_str().unwrap().starts_with("There is") {
            continue; // an object under the hero is not visible in the trace
        }
        let blessed: Vec<bool> = init["blessed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_bool().unwrap())
            .collect();
        let scenario = Scenario {
            hero: (
                init["hero"][0].as_i64().unwrap() as i32,
                init["hero"][1].as_i64().unwrap() as i32,
            ),
            str125: init["str125"].as_i64().unwrap() as i32,
            flint: init["flint"].as_u64().unwrap() as u32,
            rocks: init["rocks"].as_u64().unwrap() as u32,
            blessed: [blessed[0], blessed[1], blessed[2]],
            objects,
            charges: 8,
        };
        env.reset_to(&scenario, ep["seed"].as_u64().unwrap())
            .expect("scenario");
        episodes += 1;
        let mut diverged = false;
        for (i, real) in ep["steps"].as_array().unwrap().iter().enumerate() {
            let step = env
                .step(real["a"].as_u64().unwrap() as usize)
                .expect("step");
            let (reward, end) = (step.reward, step.info.end_status as i64);
            let mut lite = lite_frame(&env, task);
            lite["r"] = serde_json::json!(reward);
            lite["end"] = serde_json::json!(end);
            steps_compared += 1;
            let msgs = real["msgs"].to_string()
                + real["msg"].as_str().unwrap_or("")
                + &lite["msgs"].to_string();
            if RANDOM_OUTCOMES.iter().any(|e| msgs.contains(e)) {
                stopped_random += 1;
                diverged = true;
                break;
            }
            let mut diffs = Vec::new();
            for key in [
                "msg", "msgs", "pos", "t", "hp", "cond", "inv", "room", "end",
            ] {
                if lite[key] != real[key] {
                    diffs.push(key);
                }
            }
            if (lite["r"].as_f64().unwrap() - real["r"].as_f64().unwrap()).abs() > 1e-6 {
                diffs.push("r");
            }
            if !diffs.is_empty() {
                diverged = true;
                *kinds
                    .entry(format!(
                        "{diffs:?} after {}",
                        real["msg"].as_str().unwrap_or("")
                    ))
                    .or_default() += 1;
                if reported < max_report {
                    reported += 1;
                    println!(
                        "seed {} step {i} action {}: differs in {diffs:?}",
                        ep["seed"], real["a"]
                    );
                    let prev = if i > 0 {
                        ep["steps"][i - 1]["msg"].clone()
                    } else {
                        init["message"].clone()
                    };
                    println!("  previous real msg: {prev}");
                    for key in &diffs {
                        println!("  real {key}: {}", real[*key]);
                        println!("  lite {key}: {}", lite[*key]);
                    }
                }
                break;
            }
            if step_done(real) {
                break;
            }
        }
        if !diverged {
            clean += 1;
        }
    }
    println!(
        "{episodes} episodes, {steps_compared} steps compared: {clean} identical to the end, {stopped_random} stopped at a random event, {} differed",
        episodes - clean - stopped_random
    );
    for (k, n) in kinds {
        println!("  {n:4} × {k}");
    }
}

fn step_done(real: &Value) -> bool {
    real["end"].as_i64() != Some(0)
}
