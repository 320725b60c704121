//! Behaviour learning before MEAD (paper §4.4): train one goal-conditioned policy π(s, b) on
//! the task's low-level environment, write its success curve into the run folder, and hand
//! it to MEAD as the behaviours.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use mead_abstraction::{AbMdp, ObjectMap, PolicyInput};
use mead_envs::TaskSpec;
use mead_envs::minihack::map::attr;
use mead_envs::minihack::{LiteEnv, MiniHackEnv, MiniHackMap, MiniHackPolicyInput, NleObs, Task};
use mead_low_level::{
    AttemptTally, BehaviourLearningEnv, LearnedBehaviours, PPO_FILE, Ppo, SyncVecEnv,
};

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::folder::RunFolder;
use crate::plot::learning_curve_svg;

/// The folder of a run that holds its trained behaviour policy.
pub const BEHAVIOUR_POLICY_DIR: &str = "behaviour_policy";
/// The behaviour success curve: one row per PPO update.
pub const BEHAVIOUR_CURVE_FILE: &str = "behaviour_learning.csv";
/// The behaviour success curve as SVG.
pub const BEHAVIOUR_SVG_FILE: &str = "behaviour_learning.svg";
/// Attempts and successes per (attribute → new attribute) kind.
pub const BEHAVIOUR_KINDS_FILE: &str = "behaviour_kinds.csv";
/// The header of [`BEHAVIOUR_CURVE_FILE`].
pub const BEHAVIOUR_CURVE_HEADER: &str =
    "update,frames,attempts,successes,success_rate,entropy,value_loss,approx_kl\n";

/// The MiniHack policy input of a config.
pub fn minihack_policy_input(config: &ExperimentConfig, task: Task) -> MiniHackPolicyInput {
    MiniHackPolicyInput::with_radius(task, config.behaviours.radius as i32)
}

/// The Ab-MDP of a MiniHack task on learned behaviours.
pub type LearnedAbMdp = AbMdp<MiniHackEnv, MiniHackMap, LearnedBehaviours<MiniHackPolicyInput>>;

/// `spec`'s Ab-MDP (a MiniHack task) whose behaviours run `policy` over `input`, greedily or
/// by sampling as `behaviours.greedy` says, with their own `behaviour_seed`.
pub fn learned_abmdp(
    config: &ExperimentConfig,
    spec: &TaskSpec,
    policy: &Arc<Ppo>,
    input: &Arc<MiniHackPolicyInput>,
    behaviour_seed: u64,
) -> Result<LearnedAbMdp, ExperimentError> {
    let agent = |e: &dyn std::fmt::Display| ExperimentError::Agent(e.to_string());
    let (env, map) = spec
        .make_minihack_parts(&config.env.bridge())
        .map_err(|e| agent(&e))?;
    let behaviours = LearnedBehaviours::new::<NleObs>(
        policy.clone(),
        input.clone(),
        env.task().actions().len(),
        map.attributes().len(),
        config.behaviours.greedy,
        behaviour_seed,
    )
    .map_err(|e| agent(&e))?;
    AbMdp::new(env, map, behaviours, config.agent.k).map_err(|e| agent(&e))
}

/// The behaviour policy of a run: loaded from the run folder if an earlier run of it trained
/// one (training is deterministic, so it is the one this run would train), else trained for
/// `behaviours.frames` primitive steps on MiniHack-lite `task` over `input`, with its curve,
/// its per-kind table and its weights written into the folder.
pub fn behaviour_policy(
    config: &ExperimentConfig,
    task: Task,
    input: &Arc<MiniHackPolicyInput>,
    seed: u64,
    folder: &RunFolder,
    progress: bool,
) -> Result<Arc<Ppo>, ExperimentError> {
    let dir = folder.dir().join(BEHAVIOUR_POLICY_DIR);
    let learn_seed = mead_abstraction::rng::fnv1a64(format!("behaviours/{seed}").as_bytes());
    if dir.join(PPO_FILE).exists() && folder.dir().join(BEHAVIOUR_CURVE_FILE).exists() {
        return Ppo::load(&dir, learn_seed)
            .map(Arc::new)
            .map_err(|e| ExperimentError::Io(e.to_string()));
    }
    let b = &config.behaviours;
    let k = config.agent.k;
    // Per copy: the copies step together, each taking 1/num_envs of the frames.
    let penalty_after = (b.frames as f64 * b.ending_penalty_from) as u64 / b.num_envs as u64;
    let mut env = SyncVecEnv::from_fn(b.num_envs, learn_seed, |_| {
        BehaviourLearningEnv::new(LiteEnv::new(task), MiniHackMap::new(task), input.clone(), k)
            .with_follow_through(b.follow_through)
            .with_success_weighting(b.uniform_proposals, b.possible_rate)
            .with_ending_penalty(b.ending_penalty as f32, penalty_after)
    });
    let agent = |e: mead_low_level::PpoError| ExperimentError::Agent(e.to_string());
    let dim = PolicyInput::<NleObs>::dim(&**input);
    let mut ppo = Ppo::new(b.ppo_config(), dim, task.actions().len(), learn_seed).map_err(agent)?;
    let mut session = ppo.start_training(&mut env).map_err(agent)?;
    let mut csv = String::from(BEHAVIOUR_CURVE_HEADER);
    let mut curve = Vec::new();
    let mut last = AttemptTally::default();
    let mut late = AttemptTally::default();
    let started = Instant::now();
    while ppo.env_steps() < b.frames {
        let stats = ppo.update(&mut env, &mut session).map_err(agent)?;
        let mut tally = AttemptTally::default();
        for copy in env.envs() {
            tally.add(&copy.tally());
        }
        let new = tally.since(&last);
        let (attempts, successes) = new.total();
        let rate = successes as f64 / attempts.max(1) as f64;
        let _ = writeln!(
            csv,
            "{},{},{attempts},{successes},{rate:.4},{:.4},{:.5},{:.5}",
            stats.update, stats.env_steps, stats.entropy, stats.value_loss, stats.approx_kl
        );
        curve.push((stats.env_steps as f64, rate));
        if stats.env_steps * 4 >= b.frames * 3 {
            late.add(&new);
        }
        last = tally;
        if progress && stats.update % 50 == 0 {
            eprintln!(
                "[{} seed {seed}] behaviour learning: frames {}/{} attempt success {rate:.3} entropy {:.2}, {:.0} frames/s",
                config.name,
                stats.env_steps,
                b.frames,
                stats.entropy,
                stats.env_steps as f64 / started.elapsed().as_secs_f64().max(1e-9)
            );
        }
    }
    folder.write(BEHAVIOUR_KINDS_FILE, &kinds_csv(&last, &late, &attr::NAMES))?;
    folder.write(
        BEHAVIOUR_SVG_FILE,
        &learning_curve_svg(
            &format!("{}: behaviour attempt success per PPO update", config.name),
            &[seed],
            &[curve],
        ),
    )?;
    ppo.save(&dir)
        .map_err(|e| ExperimentError::Io(e.to_string()))?;
    // The curve last: with it written, the policy is complete and a resume loads it.
    folder.write(BEHAVIOUR_CURVE_FILE, &csv)?;
    Ok(Arc::new(ppo))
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
