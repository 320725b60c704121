//! [`learn_behaviours`]: behaviour learning from start to end (paper §4.4), over copies of
//! any [`ObservedEnv`]; the caller decides what to write where.

use mead_abstraction::{Goal, ObservedEnv};

use crate::{AttemptTally, BehaviourLearningEnv, BehavioursConfig, Ppo, PpoError, SyncVecEnv};
use crate::{UpdateStats, VecEnv as _};

/// One PPO update of behaviour learning: the attempts it finished and how they went.
#[derive(Clone, Debug, PartialEq)]
pub struct BehaviourCurveRow {
    /// The update's statistics.
    pub stats: UpdateStats,
    /// Attempts finished during the update.
    pub attempts: u64,
    /// Of those, the successful ones.
    pub successes: u64,
}

impl BehaviourCurveRow {
    /// The update's attempt success rate (0 without attempts).
    pub fn success_rate(&self) -> f64 {
        self.successes as f64 / self.attempts.max(1) as f64
    }
}

/// A trained behaviour policy and how its training went.
pub struct LearnedPolicy {
    /// The policy (a [`BehaviourPolicy`](mead_abstraction::BehaviourPolicy)).
    pub ppo: Ppo,
    /// One row per PPO update.
    pub curve: Vec<BehaviourCurveRow>,
    /// Every attempt, by (attribute, new attribute) kind.
    pub all: AttemptTally,
    /// The attempts of the last quarter of the frames.
    pub late: AttemptTally,
}

/// Trains one goal-conditioned policy π(s, b) on `envs` (the copies, each one
/// [`BehaviourLearningEnv`] with `config`'s proposals and its ending penalty for reaching
/// `goal`, the task's goal, by accident; `k` the max-k limit) for `config.frames` primitive
/// steps, every random stream from `seed`; `progress` sees each update with its attempt
/// success rate. The environments' rewards are never read.
///
/// # Panics
///
/// If `envs` is empty or `k` is 0 (callers validate `config` first, which refuses both).
pub fn learn_behaviours<O: ObservedEnv>(
    config: &BehavioursConfig,
    envs: Vec<O>,
    goal: &Goal,
    k: u32,
    seed: u64,
    mut progress: impl FnMut(&BehaviourCurveRow),
) -> Result<LearnedPolicy, PpoError> {
    // Per copy: the copies step together, each taking 1/num_envs of the frames.
    let copies = envs.len() as u64;
    let penalty_after = (config.frames as f64 * config.ending_penalty_from) as u64 / copies;
    let copies: Vec<BehaviourLearningEnv<O>> = envs
        .into_iter()
        .map(|env| {
            BehaviourLearningEnv::new(env, k)
                .with_follow_through(config.follow_through)
                .with_success_weighting(config.uniform_proposals, config.possible_rate)
                .with_ending_penalty(config.ending_penalty as f32, penalty_after, goal.clone())
        })
        .collect();
    let mut env = SyncVecEnv::new(copies, seed);
    let mut ppo = Ppo::new(config.ppo.clone(), env.obs_dim(), env.num_actions(), seed)?;
    let mut session = ppo.start_training(&mut env)?;
    let mut curve = Vec::new();
    let mut last = AttemptTally::default();
    let mut late = AttemptTally::default();
    while ppo.env_steps() < config.frames {
        let stats = ppo.update(&mut env, &mut session)?;
        let mut tally = AttemptTally::default();
        for copy in env.envs() {
            tally.add(&copy.tally());
        }
        let new = tally.since(&last);
        let (attempts, successes) = new.total();
        if stats.env_steps * 4 >= config.frames * 3 {
            late.add(&new);
        }
        last = tally;
        let row = BehaviourCurveRow {
            stats,
            attempts,
            successes,
        };
        progress(&row);
        curve.push(row);
    }
    Ok(LearnedPolicy {
        ppo,
        curve,
        all: last,
        late,
    })
}
