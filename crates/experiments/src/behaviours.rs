//! Behaviour learning before MEAD (paper §4.4): the task's own observed environment is
//! handed to [`learn_behaviours`], and this writes what came out into the run folder.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use mead_envs::{BehaviourSource, TaskSpec};
use mead_low_level::{AttemptTally, BehaviourCurveRow, PPO_FILE, Ppo, learn_behaviours};

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::folder::RunFolder;
use crate::plot::learning_curve_svg;
use crate::tensorboard::write_event_file;

/// The folder of a run that holds its trained behaviour policy.
pub const BEHAVIOUR_POLICY_DIR: &str = "behaviour_policy";
/// The behaviour success curve: one row per PPO update.
pub const BEHAVIOUR_CURVE_FILE: &str = "behaviour_learning.csv";
/// The behaviour success curve as SVG.
pub const BEHAVIOUR_SVG_FILE: &str = "behaviour_learning.svg";
/// Attempts and successes per (attribute → new attribute) kind.
pub const BEHAVIOUR_KINDS_FILE: &str = "behaviour_kinds.csv";
/// The behaviour curve for TensorBoard: every number of each PPO update's row of
/// `behaviour_learning.csv` as `behaviours/<column>`, at step = behaviour-learning frames.
pub const BEHAVIOUR_EVENTS_FILE: &str = "events.out.tfevents.behaviours";

/// The header of the behaviour curve's CSV.
pub const BEHAVIOUR_CURVE_HEADER: &str =
    "update,frames,attempts,successes,success_rate,entropy,value_loss,approx_kl\n";

/// The learned behaviours of a run, as the task builder takes them: the policy
/// `behaviours.path` names, else the one loaded from the run folder if an earlier run of it
/// trained one (training is deterministic, so it is
/// the one this run would train), else trained for `behaviours.frames` primitive steps on
/// copies of the task's observed environment, with its curve, its per-kind table and its
/// weights written into the folder.
pub fn learned_behaviours(
    config: &ExperimentConfig,
    spec: &TaskSpec,
    seed: u64,
    folder: &RunFolder,
    progress: bool,
) -> Result<BehaviourSource, ExperimentError> {
    let b = &config.behaviours;
    let source = |policy: Ppo| BehaviourSource::Learned {
        policy: Arc::new(policy),
        greedy: b.greedy,
        radius: b.radius,
    };
    let dir = folder.dir().join(BEHAVIOUR_POLICY_DIR);
    let learn_seed = mead_abstraction::rng::fnv1a64(format!("behaviours/{seed}").as_bytes());
    if let Some(path) = &b.path {
        return Ok(source(Ppo::load(path, learn_seed)?));
    }
    if dir.join(PPO_FILE).exists() && folder.dir().join(BEHAVIOUR_CURVE_FILE).exists() {
        return Ok(source(Ppo::load(&dir, learn_seed)?));
    }
    let envs = (0..b.num_envs)
        .map(|_| spec.observed(b.radius))
        .collect::<Result<Vec<_>, _>>()?;
    let names: Vec<&'static str> = envs[0].attributes().to_vec();
    let started = Instant::now();
    let k = b.k.unwrap_or(config.agents.agent.k);
    let learned = learn_behaviours(b, envs, &spec.goal, k, learn_seed, |row| {
        let stats = &row.stats;
        if progress && stats.update % 50 == 0 {
            eprintln!(
                "[{} seed {seed}] behaviour learning: frames {}/{} attempt success {:.3} entropy {:.2}, {:.0} frames/s",
                config.name,
                stats.env_steps,
                b.frames,
                row.success_rate(),
                stats.entropy,
                stats.env_steps as f64 / started.elapsed().as_secs_f64().max(1e-9)
            );
        }
    })?;
    folder.write(
        BEHAVIOUR_KINDS_FILE,
        &kinds_csv(&learned.all, &learned.late, &names),
    )?;
    let curve: Vec<(f64, f64)> = learned
        .curve
        .iter()
        .map(|r| (r.stats.env_steps as f64, r.success_rate()))
        .collect();
    folder.write(
        BEHAVIOUR_SVG_FILE,
        &learning_curve_svg(
            &format!("{}: behaviour attempt success per PPO update", config.name),
            &[seed],
            &[curve],
        ),
    )?;
    write_event_file(
        &folder.dir().join(BEHAVIOUR_EVENTS_FILE),
        learned.curve.iter().map(|r| {
            let s = &r.stats;
            let scalars = [
                ("attempts", r.attempts as f32),
                ("successes", r.successes as f32),
                ("success_rate", r.success_rate() as f32),
                ("entropy", s.entropy as f32),
                ("value_loss", s.value_loss as f32),
                ("approx_kl", s.approx_kl as f32),
            ];
            let tagged = scalars
                .iter()
                .map(|&(tag, v)| (format!("behaviours/{tag}"), v))
                .collect();
            (s.env_steps as i64, tagged)
        }),
    )?;
    learned.ppo.save(&dir)?;
    // The curve last: with it written, the policy is complete and a resume loads it.
    folder.write(BEHAVIOUR_CURVE_FILE, &curve_csv(&learned.curve))?;
    Ok(source(learned.ppo))
}

/// The behaviour success curve, one row per PPO update.
fn curve_csv(rows: &[BehaviourCurveRow]) -> String {
    let mut csv = String::from(BEHAVIOUR_CURVE_HEADER);
    for r in rows {
        let s = &r.stats;
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.4},{:.4},{:.5},{:.5}",
            s.update,
            s.env_steps,
            r.attempts,
            r.successes,
            r.success_rate(),
            s.entropy,
            s.value_loss,
            s.approx_kl
        );
    }
    csv
}

/// The per-kind table: every attempt, and those of the last quarter of training.
fn kinds_csv(all: &AttemptTally, late: &AttemptTally, names: &[&str]) -> String {
    let name = |a: mead_abstraction::Attribute| names.get(a.0 as usize).copied().unwrap_or("?");
    let mut out = String::from(
        "attribute,new_attribute,attempts,successes,last_quarter_attempts,last_quarter_successes,last_quarter_rate\n",
    );
    for (&(from, to), &(n, s)) in &all.kinds {
        let (ln, ls) = late.kinds.get(&(from, to)).copied().unwrap_or_default();
        let _ = writeln!(
            out,
            "{},{},{n},{s},{ln},{ls},{:.4}",
            name(from),
            name(to),
            ls as f64 / ln.max(1) as f64
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use mead_envs::lookup;
    use mead_low_level::{PPO_FILE, Ppo};

    use crate::{Existing, ExperimentConfig, RunOptions, run_seed};

    #[test]
    fn a_policy_saved_by_an_earlier_run_is_loaded_by_path_and_a_bad_one_is_refused() {
        let root = std::env::temp_dir().join(format!("mead-behaviours-{}", std::process::id()));
        let spec = lookup("minihack/freeze-wand").unwrap();
        let config = ExperimentConfig::default().behaviours;
        let obs_dim = spec.observed(config.radius).unwrap().input_dim();
        let actions = spec.minihack_task().unwrap().actions().len();
        let policy = root.join("policy");
        Ppo::new(config.ppo.clone(), obs_dim, actions, 1)
            .unwrap()
            .save(&policy)
            .unwrap();
        let narrow = root.join("narrow");
        Ppo::new(config.ppo, obs_dim - 1, actions, 1)
            .unwrap()
            .save(&narrow)
            .unwrap();
        // A tiny MEAD run named `name` on `task` on learned behaviours, with `sets` besides.
        let run_with = |task: &str, name: &str, sets: &[String]| {
            let mut all: Vec<String> = [
                "behaviours.kind=\"learned\"",
                "agent.total_frames=500",
                "agent.frames_per_round=500",
                "agent.eval_episodes=2",
                "model.min_steps=20",
                "model.max_steps=20",
            ]
            .map(str::to_owned)
            .into();
            all.extend_from_slice(sets);
            let text = format!("name = \"{name}\"\ntask = \"{task}\"\nseeds = [0]\n");
            let config = ExperimentConfig::from_str_with(&text, "lb.toml", &all)?;
            let opts = RunOptions {
                progress: false,
                existing: Existing::Refuse,
                ..RunOptions::new(root.join("runs"))
            };
            run_seed(&config, 0, &opts)
        };
        let run_on = |task: &str, dir: &std::path::Path, name: &str| {
            run_with(
                task,
                name,
                &[format!("behaviours.path=\"{}\"", dir.display())],
            )
        };
        let run = |dir: &std::path::Path, name: &str| run_on("minihack/freeze-wand", dir, name);
        run("policy".as_ref(), "relative").unwrap_err();
        run(&policy, "loads").unwrap();
        let folder = root.join("runs/loads/0");
        assert!(folder.join("metrics.jsonl").is_file());
        assert!(
            !folder.join(super::BEHAVIOUR_CURVE_FILE).exists(),
            "loaded, not trained"
        );
        let err = run(&narrow, "narrow").unwrap_err().to_string();
        assert!(
            err.contains(&format!("{}", obs_dim - 1)) && err.contains(&obs_dim.to_string()),
            "{err}"
        );
        // A MiniHack policy does not fit a crafting task's input: refused, naming both sizes.
        let crafting = lookup("crafting/2-steps").unwrap();
        let crafting_dim = crafting.observed(config.radius).unwrap().input_dim();
        let err = run_on("crafting/2-steps", &policy, "crafting")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&obs_dim.to_string()) && err.contains(&crafting_dim.to_string()),
            "{err}"
        );
        // A crafting task trains its own policy on its own input, and MEAD runs on it.
        let tiny = [
            "behaviours.frames=2048",
            "behaviours.num_envs=2",
            "behaviours.ppo.n_steps=64",
            "behaviours.ppo.n_minibatches=2",
            "behaviours.ppo.hidden_sizes=[16]",
        ]
        .map(str::to_owned);
        run_with("crafting/2-steps", "trained", &tiny).unwrap();
        let folder = root.join("runs/trained/0");
        assert!(folder.join(super::BEHAVIOUR_CURVE_FILE).is_file());
        let policy = Ppo::load(folder.join(super::BEHAVIOUR_POLICY_DIR), 0).unwrap();
        assert_eq!(policy.obs_dim(), crafting_dim);
        std::fs::write(narrow.join(PPO_FILE), "{").unwrap();
        let err = run(&narrow, "corrupt").unwrap_err().to_string();
        assert!(err.contains(PPO_FILE), "{err}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
