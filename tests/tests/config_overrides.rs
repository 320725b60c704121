//! Random `--set` overrides of a smoke-sized config: each is refused with an error that names
//! a key, before any folder is made, or the run starts (its first round runs, or it stops with
//! an error that names the key at fault, as a PPO observation with too few item slots does
//! at its first state) — never a panic, and never a folder left behind by a refusal.

use std::path::{Path, PathBuf};

use mead_abstraction::rng::{below, component_rng};
use mead_experiments::{Existing, ExperimentConfig, RunOptions, run_seed};
use toml::Value;

/// A smoke-sized MEAD run whose every other component is smoke-sized too, so that any
/// accepted override runs its first round in seconds.
const BASE: &str = r#"
name = "overrides"
task = "minihack/levitate-potion"
seeds = [0]

[agent]
total_frames = 600
frames_per_round = 300
eval_episodes = 3

[model]
identity_dim = 16
d_hidden = 16
d_k = 16
min_steps = 10
max_steps = 40
max_batch = 128

[ppo]
num_envs = 2
identity_dim = 8

[ppo.learner]
n_steps = 16
n_minibatches = 2
n_epochs = 1

[ppo.learner.network.set_attention]
d_model = 8
heads = 2
layers = 1
ff_dim = 8

[behaviours]
frames = 256
num_envs = 2

[behaviours.ppo]
n_steps = 32
n_minibatches = 2
n_epochs = 1
hidden_sizes = [8]
"#;

/// Every key of the config, as dotted paths with their default values, and a few it does not
/// have (with a string value).
fn keys() -> Vec<(String, Value)> {
    fn walk(value: &Value, path: &str, out: &mut Vec<(String, Value)>) {
        match value {
            Value::Table(t) => {
                for (k, v) in t {
                    let here = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(v, &here, out);
                }
            }
            _ => out.push((path.to_owned(), value.clone())),
        }
    }
    let mut out = Vec::new();
    walk(
        &Value::Table(ExperimentConfig::default().to_table()),
        "",
        &mut out,
    );
    for unknown in ["mcts.sims", "agent.frames", "nmae", "ppo.learner.gama"] {
        out.push((unknown.to_owned(), Value::String(String::new())));
    }
    out
}

/// Values of every type, in and out of every range (kept small enough to run in seconds).
const INTEGERS: &[&str] = &["0", "1", "2", "3", "7", "64", "1000", "-1"];
const FLOATS: &[&str] = &[
    "0.0", "0.5", "1.0", "1.5", "-0.5", "1e-9", "nan", "inf", "2",
];
const BOOLS: &[&str] = &["true", "false"];
const STRINGS: &[&str] = &[
    "\"x\"",
    "\"\"",
    "mead",
    "ppo",
    "random_explore",
    "count",
    "attention",
    "learned",
    "scripted",
    "trainable_random",
    "relu",
    "mlp",
    "crafting/2-steps",
    "minihack/freeze-wand",
    "crafting/custom",
];
const ARRAYS: &[&str] = &["[0]", "[8]", "[]", "[8, 8]"];

/// A value for a key whose default is `default`: of its type when `same_type`, else of any.
fn value(default: &Value, same_type: bool, pick: u32) -> &'static str {
    let pool: Vec<&'static str> = match (same_type, default) {
        (true, Value::Integer(_)) => INTEGERS.to_vec(),
        (true, Value::Float(_)) => FLOATS.to_vec(),
        (true, Value::Boolean(_)) => BOOLS.to_vec(),
        (true, Value::String(_)) => STRINGS.to_vec(),
        (true, Value::Array(_)) => ARRAYS.to_vec(),
        _ => [INTEGERS, FLOATS, BOOLS, STRINGS, ARRAYS].concat(),
    };
    pool[pick as usize % pool.len()]
}

/// Whether `message` names a key in backquotes or in an override.
fn names_a_key(message: &str, sets: &[String]) -> bool {
    let quoted = message.split('`').skip(1).step_by(2).any(|k| !k.is_empty());
    quoted
        || sets.iter().any(|set| {
            let key = set.split('=').next().unwrap_or_default();
            key.split('.')
                .next_back()
                .is_some_and(|last| message.contains(last))
        })
}

fn scratch(case: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-overrides-{}-{case}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// What a case came to.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Refused before any folder was made, the error naming a key.
    Refused,
    /// Accepted, and its first round ran.
    Ran,
    /// Accepted, and the run stopped with an error naming the key at fault.
    Stopped,
}

fn check(sets: &[String], out: &Path) -> Outcome {
    match ExperimentConfig::from_str_with(BASE, "base.toml", sets) {
        Err(e) => {
            let message = e.to_string();
            assert!(names_a_key(&message, sets), "{sets:?}: {message}");
            assert!(
                !out.exists(),
                "{sets:?}: a refused config left {}",
                out.display()
            );
            Outcome::Refused
        }
        Ok(config) => {
            let opts = RunOptions {
                existing: Existing::Refuse,
                progress: false,
                max_rounds: Some(1),
                ..RunOptions::new(out)
            };
            match run_seed(&config, config.seeds[0], &opts) {
                Ok(()) => Outcome::Ran,
                Err(e) => {
                    let message = e.to_string();
                    assert!(
                        names_a_key(&message, sets),
                        "{sets:?}: accepted, then {message}"
                    );
                    Outcome::Stopped
                }
            }
        }
    }
}

#[test]
fn an_override_is_refused_naming_a_key_or_the_run_starts() {
    // A fixed stream, chosen before any result was seen: CI runs the same 40 cases every time.
    let mut rng = component_rng(15, "an_override_is_refused_naming_a_key_or_the_run_starts");
    let keys = keys();
    let mut outcomes = Vec::new();
    for _ in 0..40 {
        let sets: Vec<String> = (0..1 + below(&mut rng, 2))
            .map(|_| {
                let (key, default) = &keys[below(&mut rng, keys.len() as u32) as usize];
                let same_type = below(&mut rng, 2) == 1;
                format!(
                    "{key}={}",
                    value(default, same_type, below(&mut rng, 1 << 16))
                )
            })
            .collect();
        let case = mead_abstraction::rng::fnv1a64(sets.join(" ").as_bytes());
        let out = scratch(&format!("{case:x}"));
        let outcome = check(&sets, &out);
        let _ = std::fs::remove_dir_all(&out);
        outcomes.push(outcome);
    }
    // Both paths were exercised: some overrides were refused and some runs started.
    let count = |o: Outcome| outcomes.iter().filter(|x| **x == o).count();
    let (refused, ran) = (count(Outcome::Refused), count(Outcome::Ran));
    assert!(
        refused >= 5 && ran >= 5,
        "{refused} refused, {ran} ran, {} stopped",
        count(Outcome::Stopped)
    );
}

#[test]
fn the_overrides_a_user_tried_are_refused_before_any_folder() {
    for (set, key) in [
        ("mcts.epsilon=5", "`mcts.epsilon`"),
        ("agent.eval_episodes=0", "`agent.eval_episodes`"),
        ("ppo.learner.network=\"mlp\"", "`ppo.learner.network`"),
    ] {
        let out = scratch("known");
        let err = ExperimentConfig::from_str_with(BASE, "base.toml", &[set.to_owned()])
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{set}: {err}");
        assert!(!err.contains("0000000000"), "{set}: {err}");
        assert!(!out.exists());
    }
}
