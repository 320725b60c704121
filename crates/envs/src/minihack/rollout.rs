//! Episode statistics of a policy on any MiniHack environment: the numbers the parity tests
//! compare with the measured real game (`docs/minihack-game.md`, "Experts" and "Random
//! policy"; the rows themselves are the parity table of `docs/minihack-lite.md`).

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{Env, EnvError};

use super::expert::{DirRule, Expert};
use super::glyphs;
use super::obs::{EndStatus, NleInfo, NleObs};
use super::task::Task;

/// How one episode ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// The end status.
    pub end: EndStatus,
    /// The reward of the final step was positive.
    pub success: bool,
    /// Steps taken.
    pub steps: u32,
    /// The sum of rewards.
    pub ret: f64,
    /// Steps that took no game time (reward −0.01).
    pub penalty_steps: u32,
    /// Flint stones thrown and not picked up again.
    pub flint_thrown: u32,
}

/// Aggregates over episodes (the random-policy columns of the parity table in
/// `docs/minihack-lite.md`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RolloutStats {
    /// The episodes.
    pub episodes: Vec<EpisodeRecord>,
}

impl RolloutStats {
    /// The number of episodes.
    pub fn n(&self) -> usize {
        self.episodes.len()
    }

    fn fraction(&self, f: impl Fn(&EpisodeRecord) -> bool) -> f64 {
        self.episodes.iter().filter(|e| f(e)).count() as f64 / self.n().max(1) as f64
    }

    fn mean(&self, f: impl Fn(&EpisodeRecord) -> f64) -> f64 {
        self.episodes.iter().map(f).sum::<f64>() / self.n().max(1) as f64
    }

    /// Fraction of episodes whose last reward was positive.
    pub fn success(&self) -> f64 {
        self.fraction(|e| e.success)
    }

    /// Fraction of deaths.
    pub fn death(&self) -> f64 {
        self.fraction(|e| e.end == EndStatus::Death)
    }

    /// Fraction of episodes ended by the time limit.
    pub fn time_limit(&self) -> f64 {
        self.fraction(|e| e.end == EndStatus::Aborted)
    }

    /// Fraction that ended with the task's event but no reward (LevitateFreeze: froze
    /// without levitating).
    pub fn ended_no_reward(&self) -> f64 {
        self.fraction(|e| e.end == EndStatus::TaskSuccessful && !e.success)
    }

    /// Mean episode length.
    pub fn mean_len(&self) -> f64 {
        self.mean(|e| f64::from(e.steps))
    }

    /// Mean return.
    pub fn mean_return(&self) -> f64 {
        self.mean(|e| e.ret)
    }

    /// Fraction of all steps that took no game time.
    pub fn penalty_step_fraction(&self) -> f64 {
        let steps: u32 = self.episodes.iter().map(|e| e.steps).sum();
        let pen: u32 = self.episodes.iter().map(|e| e.penalty_steps).sum();
        f64::from(pen) / f64::from(steps.max(1))
    }

    /// Mean flint stones thrown per episode.
    pub fn mean_flint_thrown(&self) -> f64 {
        self.mean(|e| f64::from(e.flint_thrown))
    }

    /// Mean steps of the successful episodes, with their standard deviation.
    pub fn steps_to_success(&self) -> (f64, f64) {
        let steps: Vec<f64> = self
            .episodes
            .iter()
            .filter(|e| e.success)
            .map(|e| f64::from(e.steps))
            .collect();
        let n = steps.len().max(1) as f64;
        let mean = steps.iter().sum::<f64>() / n;
        let var = steps.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        (mean, var.sqrt())
    }
}

fn flint_held(obs: &NleObs) -> u32 {
    obs.inventory()
        .filter(|s| s.glyph == glyphs::FLINT)
        .map(|s| {
            s.text
                .split_whitespace()
                .next()
                .and_then(|w| w.parse().ok())
                .unwrap_or(1)
        })
        .sum()
}

/// Runs episodes with seeds `first_seed..`, choosing actions with `policy` (called with the
/// observation). `start` is called after each reset and may skip the episode (return
/// false); skipped episodes are not counted, and `episodes` counts the played ones.
pub fn run_episodes<E>(
    env: &mut E,
    first_seed: u64,
    episodes: usize,
    mut start: impl FnMut(&NleObs) -> bool,
    mut policy: impl FnMut(&NleObs) -> usize,
) -> Result<RolloutStats, EnvError>
where
    E: Env<Obs = NleObs, Info = NleInfo>,
{
    let mut stats = RolloutStats::default();
    let mut seed = first_seed;
    while stats.n() < episodes {
        let (obs, _) = env.reset(seed)?;
        seed += 1;
        if !start(obs) {
            continue;
        }
        let flint_start = flint_held(obs);
        let mut flint_before_last;
        let (mut ret, mut steps, mut penalty_steps) = (0.0, 0u32, 0u32);
        loop {
            flint_before_last = flint_held(env.observation());
            let action = policy(env.observation());
            let step = env.step(action)?;
            steps += 1;
            ret += step.reward;
            penalty_steps += u32::from((step.reward + 0.01).abs() < 1e-9);
            if step.done() {
                stats.episodes.push(EpisodeRecord {
                    end: step.info.end_status,
                    success: step.reward > 0.5,
                    steps,
                    ret,
                    penalty_steps,
                    flint_thrown: flint_start.saturating_sub(flint_before_last),
                });
                break;
            }
        }
    }
    Ok(stats)
}

/// A uniformly random policy on `task`, with actions from the stream `seed`.
pub fn random_policy<E>(
    env: &mut E,
    task: Task,
    first_seed: u64,
    episodes: usize,
    seed: u64,
) -> Result<RolloutStats, EnvError>
where
    E: Env<Obs = NleObs, Info = NleInfo>,
{
    let mut rng = component_rng(seed, "random-policy");
    let n = task.actions().len() as u32;
    run_episodes(
        env,
        first_seed,
        episodes,
        |_| true,
        |_| below(&mut rng, n) as usize,
    )
}

/// The scripted expert on `task` (`docs/minihack-game.md`, "Experts"). As in the measurements
/// of the real game, episodes where the expert cannot see what it needs at reset (Sandbox: no
/// object; LevitateFreeze: an object under the hero) are skipped.
pub fn expert<E>(
    env: &mut E,
    task: Task,
    rule: DirRule,
    first_seed: u64,
    episodes: usize,
    seed: u64,
) -> Result<RolloutStats, EnvError>
where
    E: Env<Obs = NleObs, Info = NleInfo>,
{
    let expert = std::cell::RefCell::new(Expert::new(task, rule, seed));
    run_episodes(
        env,
        first_seed,
        episodes,
        |obs| expert.borrow_mut().reset(obs),
        |obs| expert.borrow_mut().act(obs),
    )
}
