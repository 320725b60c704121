//! Lock-step replay of real-game episodes without the real game.
//!
//! `tests/data/lockstep/<task>.jsonl` holds 25 uniformly random episodes per task recorded on
//! NetHack 3.6.6 / MiniHack 1.0.2 (`xtask/python/lockstep_trace.py`, compacted by
//! `xtask/python/compact_traces.py`): the start, the actions, and a digest of every frame up
//! to the first step whose outcome is random (a bolt, a potion's occupant, the boots'
//! enchantment, ...). The lite port, started from the same state, must produce the same
//! frames: messages, message lists, position, time, HP, condition bits, inventory, room
//! glyphs, reward and end status.

use mead_abstraction::Env;
use mead_abstraction::rng::fnv1a64;
use mead_envs::minihack::lite::{RANDOM_OUTCOMES, Scenario};
use mead_envs::minihack::{LiteEnv, NleObs, Task};
use serde_json::Value;

/// The digest string of `compact_traces.py`.
fn digest(obs: &NleObs, task: Task, reward: f64, end: i8) -> String {
    let inv: Vec<String> = obs
        .inventory()
        .map(|s| format!("{}:{}:{}", char::from(s.letter), s.glyph, s.text))
        .collect();
    let room = task.room();
    let cells: Vec<String> = (0..room.cells())
        .map(|i| {
            let (x, y) = room.pos(i);
            obs.glyph_at(x, y).to_string()
        })
        .collect();
    let (x, y) = obs.hero();
    let fields = [
        obs.message().to_owned(),
        obs.messages.join("\u{1e}"),
        format!("{x},{y}"),
        obs.time().to_string(),
        obs.blstats[10].to_string(),
        obs.blstats[25].to_string(),
        inv.join("\u{1e}"),
        cells.join(","),
        format!("{reward:.2}"),
        end.to_string(),
    ];
    format!(
        "{:08x}",
        fnv1a64(fields.join("\u{1f}").as_bytes()) & 0xFFFF_FFFF
    )
}

fn replay(task: Task) {
    let path = format!(
        "{}/tests/data/lockstep/{}.jsonl",
        env!("CARGO_MANIFEST_DIR"),
        task.slug()
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut env = LiteEnv::new(task);
    let (mut episodes, mut steps) = (0, 0);
    for line in text.lines() {
        let ep: Value = serde_json::from_str(line).expect("fixture json");
        let int = |v: &Value| v.as_i64().expect("number") as i32;
        let blessed: Vec<bool> = ep["blessed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_bool().unwrap())
            .collect();
        let scenario = Scenario {
            hero: (int(&ep["hero"][0]), int(&ep["hero"][1])),
            str125: int(&ep["str125"]),
            flint: int(&ep["flint"]) as u32,
            rocks: int(&ep["rocks"]) as u32,
            blessed: [blessed[0], blessed[1], blessed[2]],
            objects: ep["objects"]
                .as_array()
                .unwrap()
                .iter()
                .map(|o| ((int(&o[0]), int(&o[1])), int(&o[2]) as i16))
                .collect(),
            charges: 8,
        };
        let seed = ep["seed"].as_u64().unwrap();
        env.reset_to(&scenario, seed).expect("task objects");
        let actions = ep["actions"].as_array().unwrap();
        let digests = ep["digests"].as_array().unwrap();
        for (i, (action, want)) in actions.iter().zip(digests).enumerate() {
            let step = env.step(action.as_u64().unwrap() as usize).expect("step");
            let (reward, end) = (step.reward, step.info.end_status as i8);
            let obs = env.observation();
            let lite_text = obs.messages.join(" ") + obs.message();
            if RANDOM_OUTCOMES.iter().any(|e| lite_text.contains(e)) {
                break; // the lite game drew a random outcome where the real one printed nothing
            }
            let got = digest(obs, task, reward, end);
            assert_eq!(
                got,
                want.as_str().unwrap(),
                "{task:?} seed {seed} step {i} (action {action}) differs from the real game: {obs:?}, reward {reward}"
            );
            steps += 1;
        }
        episodes += 1;
    }
    assert!(
        episodes >= 20 && steps >= 2_000,
        "{task:?}: only {episodes} episodes / {steps} steps compared"
    );
}

#[test]
fn levitate_boots_replays_the_real_game() {
    replay(Task::LevitateBoots);
}

#[test]
fn levitate_potion_replays_the_real_game() {
    replay(Task::LevitatePotion);
}

#[test]
fn levitate_ring_replays_the_real_game() {
    replay(Task::LevitateRing);
}

#[test]
fn freeze_horn_replays_the_real_game() {
    replay(Task::FreezeHorn);
}

#[test]
fn freeze_wand_replays_the_real_game() {
    replay(Task::FreezeWand);
}

#[test]
fn freeze_random_replays_the_real_game() {
    replay(Task::FreezeRandom);
}

#[test]
fn sandbox_replays_the_real_game() {
    replay(Task::Sandbox);
}

#[test]
fn levitate_freeze_replays_the_real_game() {
    replay(Task::LevitateFreeze);
}
