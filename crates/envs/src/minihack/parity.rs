//! Parity of the lite port with the real game: the measured numbers, and the same numbers
//! measured on the lite port, each with a tolerance of three standard errors derived from
//! both episode counts.
//!
//! The real numbers come from NetHack 3.6.6 / NLE 1.3.0 / MiniHack 1.0.2 on this project's
//! machines, with the scripts of `shared/tools/minihack` (spec §15): the random-policy rows
//! from `random_policy_stats.py 3000` (3000 episodes, seeds 10000..12999; the spec's §14
//! table is its first 500), the expert rows from `expert.py 3000` and `expert_custom.py
//! 3000`, the bolt rows from `freeze_stats.py` (spec §7.2, 5000 trials per tool), and the
//! reset rows from 1000 seeded resets (`measure/s1_reset.py`, spec §2 and §6).

use std::fmt::Write as _;

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{Env, EnvError};

use super::LiteEnv;
use super::expert::DirRule;
use super::glyphs;
use super::obs::NleObs;
use super::rollout::{self, RolloutStats};
use super::task::{Dir, Task};

/// One compared quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The group ("random", "expert best", "bolt", "reset").
    pub group: String,
    /// The task.
    pub task: Task,
    /// What is compared ("success", "mean len", ...).
    pub metric: String,
    /// The real game's value.
    pub real: f64,
    /// Episodes (or trials) behind it.
    pub real_n: f64,
    /// The lite port's value.
    pub lite: f64,
    /// Episodes behind it.
    pub lite_n: f64,
    /// The allowed |lite − real|: three standard errors of the difference.
    pub tolerance: f64,
}

impl Row {
    /// Whether the lite value is within tolerance.
    pub fn ok(&self) -> bool {
        (self.lite - self.real).abs() <= self.tolerance
    }

    /// A proportion: `real` and `lite` are (value, episodes).
    fn proportion(key: Key<'_>, real: (f64, f64), lite: (f64, f64)) -> Self {
        let ((rv, rn), (lv, ln)) = (real, lite);
        // Pooled p, kept one half-event away from 0 and 1 so that rare events get a tolerance.
        let pooled = (rv * rn + lv * ln) / (rn + ln);
        let floor = 0.5 / rn;
        let p = pooled.clamp(floor, 1.0 - floor);
        let tolerance = 3.0 * (p * (1.0 - p) * (1.0 / rn + 1.0 / ln)).sqrt();
        key.row(real, lite, tolerance)
    }

    /// A mean, with the lite side's standard deviation `lite_sd`.
    fn mean(key: Key<'_>, real: (f64, f64), lite: (f64, f64), lite_sd: f64) -> Self {
        let tolerance = 3.0 * lite_sd * (1.0 / real.1 + 1.0 / lite.1).sqrt();
        key.row(real, lite, tolerance)
    }

    fn widened(mut self, by: f64) -> Self {
        self.tolerance += by;
        self
    }
}

/// What a row compares.
#[derive(Clone, Copy)]
struct Key<'a>(&'a str, Task, &'a str);

impl Key<'_> {
    fn row(self, (real, real_n): (f64, f64), (lite, lite_n): (f64, f64), tolerance: f64) -> Row {
        Row {
            group: self.0.into(),
            task: self.1,
            metric: self.2.into(),
            real,
            real_n,
            lite,
            lite_n,
            tolerance,
        }
    }
}

/// Real uniform-random-policy rows (3000 episodes): success, death, time limit, froze without
/// levitating, mean length, mean return, no-time step fraction, flint thrown per episode.
const RANDOM: [(Task, [f64; 8]); 8] = [
    (
        Task::LevitateBoots,
        [0.352, 0.0, 0.648, 0.0, 204.5, -0.590, 0.461, 8.5],
    ),
    (
        Task::LevitatePotion,
        [0.350, 0.0, 0.650, 0.0, 205.7, -0.600, 0.462, 8.6],
    ),
    (
        Task::LevitateRing,
        [0.328, 0.0, 0.672, 0.0, 210.5, -0.740, 0.507, 7.5],
    ),
    (
        Task::FreezeHorn,
        [0.066, 0.039, 0.895, 0.0, 239.6, -0.916, 0.410, 11.5],
    ),
    (
        Task::FreezeWand,
        [0.111, 0.051, 0.837, 0.0, 232.1, -0.836, 0.408, 11.2],
    ),
    (
        Task::FreezeRandom,
        [0.056, 0.059, 0.885, 0.0, 238.3, -1.020, 0.451, 9.9],
    ),
    (
        Task::Sandbox,
        [0.239, 0.054, 0.707, 0.0, 218.0, -1.145, 0.635, 4.4],
    ),
    (
        Task::LevitateFreeze,
        [0.000, 0.033, 0.945, 0.022, 244.5, -1.537, 0.629, 5.1],
    ),
];
const RANDOM_N: f64 = 3000.0;

/// Real expert rows: task, direction rule, episodes, success, death, mean steps to success.
#[allow(clippy::approx_constant)] // 6.28 is a step count, not τ
const EXPERT: [(Task, DirRule, f64, f64, f64, f64); 14] = [
    (Task::LevitateBoots, DirRule::Best, 3000.0, 1.000, 0.0, 5.30),
    (
        Task::LevitatePotion,
        DirRule::Best,
        3000.0,
        0.997,
        0.0,
        5.30,
    ),
    (Task::LevitateRing, DirRule::Best, 3000.0, 1.000, 0.0, 6.28),
    (Task::FreezeHorn, DirRule::Best, 3000.0, 0.927, 0.073, 8.67),
    (
        Task::FreezeHorn,
        DirRule::RandomDiagonal,
        3000.0,
        0.850,
        0.150,
        8.80,
    ),
    (
        Task::FreezeHorn,
        DirRule::Uniform,
        3000.0,
        0.641,
        0.359,
        8.98,
    ),
    (Task::FreezeWand, DirRule::Best, 3000.0, 0.935, 0.065, 7.74),
    (
        Task::FreezeWand,
        DirRule::RandomDiagonal,
        3000.0,
        0.868,
        0.132,
        7.86,
    ),
    (
        Task::FreezeWand,
        DirRule::Uniform,
        3000.0,
        0.665,
        0.335,
        7.95,
    ),
    (
        Task::FreezeRandom,
        DirRule::Best,
        3000.0,
        0.936,
        0.064,
        8.24,
    ),
    (
        Task::FreezeRandom,
        DirRule::RandomDiagonal,
        3000.0,
        0.867,
        0.133,
        8.35,
    ),
    (
        Task::FreezeRandom,
        DirRule::Uniform,
        3000.0,
        0.663,
        0.337,
        8.49,
    ),
    (Task::Sandbox, DirRule::Best, 2883.0, 0.969, 0.030, 6.10),
    (
        Task::LevitateFreeze,
        DirRule::Best,
        2900.0,
        0.932,
        0.066,
        15.41,
    ),
];

/// Real bolt rows (spec §7.2): success by free cells ahead d = 0..7, for
/// (orthogonal wand, orthogonal horn, diagonal wand, diagonal horn).
const BOLT_BY_DISTANCE: [[f64; 8]; 4] = [
    [0.120, 0.096, 0.106, 0.369, 0.613, 0.742, 0.727, 0.573],
    [0.033, 0.016, 0.042, 0.296, 0.585, 0.726, 0.733, 0.537],
    [0.826, 0.831, 0.821, 0.858, 0.902, 0.868, 0.651, 0.480],
    [0.845, 0.812, 0.819, 0.863, 0.892, 0.800, 0.750, 0.595],
];
/// Real overall bolt success and death of a use from a uniform cell in a uniform direction
/// (wand, horn), 5000 trials each.
const BOLT_ALL: [(f64, f64); 2] = [(0.626, 0.305), (0.604, 0.324)];
const BOLT_N: f64 = 5000.0;

/// How many episodes the lite side plays.
#[derive(Clone, Copy, Debug)]
pub struct Effort {
    /// Uniform-random-policy episodes per task.
    pub random_episodes: usize,
    /// Expert episodes per row.
    pub expert_episodes: usize,
    /// Freeze trials per tool.
    pub bolt_trials: usize,
    /// Resets per task for the reset rows.
    pub resets: usize,
}

impl Default for Effort {
    fn default() -> Self {
        Self {
            random_episodes: 10_000,
            expert_episodes: 10_000,
            bolt_trials: 50_000,
            resets: 20_000,
        }
    }
}

fn sd(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    (values.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt()
}

fn random_rows(effort: &Effort, rows: &mut Vec<Row>) -> Result<(), EnvError> {
    for (task, real) in RANDOM {
        let mut env = LiteEnv::new(task);
        let s = rollout::random_policy(&mut env, task, 1_000_000, effort.random_episodes, 7)?;
        let n = s.n() as f64;
        let e = &s.episodes;
        let key = |metric| Key("random", task, metric);
        let r = |i: usize| (real[i], RANDOM_N);
        rows.push(Row::proportion(key("success"), r(0), (s.success(), n)));
        rows.push(Row::proportion(key("death"), r(1), (s.death(), n)));
        rows.push(Row::proportion(
            key("time limit"),
            r(2),
            (s.time_limit(), n),
        ));
        if task == Task::LevitateFreeze {
            let v = (s.ended_no_reward(), n);
            rows.push(Row::proportion(key("froze unlevitated"), r(3), v));
        }
        let len_sd = sd(e.iter().map(|x| f64::from(x.steps)));
        rows.push(Row::mean(key("mean len"), r(4), (s.mean_len(), n), len_sd));
        let ret_sd = sd(e.iter().map(|x| x.ret));
        rows.push(Row::mean(
            key("mean return"),
            r(5),
            (s.mean_return(), n),
            ret_sd,
        ));
        // The no-time fraction, compared as no-time steps per episode over the mean length.
        let pen_sd = sd(e.iter().map(|x| f64::from(x.penalty_steps))) / s.mean_len();
        let pen = (s.penalty_step_fraction(), n);
        rows.push(Row::mean(key("no-time fraction"), r(6), pen, pen_sd));
        let flint_sd = sd(e.iter().map(|x| f64::from(x.flint_thrown)));
        let flint = (s.mean_flint_thrown(), n);
        // The real column is rounded to 0.1: widen by the rounding.
        rows.push(Row::mean(key("flint thrown"), r(7), flint, flint_sd).widened(0.05));
    }
    Ok(())
}

fn expert_rows(effort: &Effort, rows: &mut Vec<Row>) -> Result<(), EnvError> {
    for (task, rule, real_n, success, death, steps) in EXPERT {
        let mut env = LiteEnv::new(task);
        let s: RolloutStats =
            rollout::expert(&mut env, task, rule, 2_000_000, effort.expert_episodes, 11)?;
        let n = s.n() as f64;
        let group = match (task, rule) {
            (Task::FreezeHorn | Task::FreezeWand | Task::FreezeRandom, DirRule::Best) => {
                "expert best"
            }
            (_, DirRule::RandomDiagonal) => "expert diagonal",
            (_, DirRule::Uniform) => "expert uniform",
            _ => "expert",
        };
        let key = |metric| Key(group, task, metric);
        rows.push(Row::proportion(
            key("success"),
            (success, real_n),
            (s.success(), n),
        ));
        rows.push(Row::proportion(
            key("death"),
            (death, real_n),
            (s.death(), n),
        ));
        let (mean, steps_sd) = s.steps_to_success();
        let real = (steps, real_n * success);
        let lite = (mean, n * s.success());
        // The real column is rounded to 0.01.
        rows.push(Row::mean(key("steps to success"), real, lite, steps_sd).widened(0.005));
    }
    Ok(())
}

/// One freeze trial as in `freeze_stats.py`: pick the tool up, walk to a uniform cell, use it
/// once in a uniform direction. Returns (orthogonal, d, success, death).
fn freeze_trial(
    env: &mut LiteEnv,
    task: Task,
    seed: u64,
    rng: &mut mead_abstraction::rng::ComponentRng,
) -> Result<Option<(bool, usize, bool, bool)>, EnvError> {
    let room = task.room();
    let obs = env.reset(seed)?.0;
    let Some(tool) = find_task_object(obs) else {
        return Ok(None); // under the hero at reset
    };
    let horn = tool.1 == glyphs::FROST_HORN;
    let target = room.pos(below(rng, room.cells() as u32) as usize);
    let dir = Dir::ALL[below(rng, 8) as usize];
    let mut keys = walk_keys(env.observation().hero(), tool.0);
    keys.push(b',');
    keys.extend(walk_keys(tool.0, target));
    keys.extend(if horn {
        b"afy".to_vec()
    } else {
        b"zf".to_vec()
    });
    keys.push(dir.key());
    let mut last = None;
    for key in keys {
        let action = task.action_of_key(key).expect("key of the task");
        let step = env.step(action)?;
        last = Some((step.reward, step.info.end_status));
        if step.done() {
            break;
        }
    }
    let (reward, end) = last.expect("at least one key");
    let (dx, dy) = dir.delta();
    let (x, y) = target;
    let ahead =
        |d: i32, pos: i32, lo: i32, size: i32| if d > 0 { lo + size - 1 - pos } else { pos - lo };
    let d = match (dx, dy) {
        (0, _) => ahead(dy, y, room.y0, room.h),
        (_, 0) => ahead(dx, x, room.x0, room.w),
        _ => ahead(dx, x, room.x0, room.w).min(ahead(dy, y, room.y0, room.h)),
    };
    Ok(Some((
        !dir.is_diagonal(),
        d as usize,
        reward > 0.5,
        end == super::obs::EndStatus::Death,
    )))
}

fn find_task_object(obs: &NleObs) -> Option<((i32, i32), i16)> {
    for (y, row) in obs.glyphs.iter().enumerate() {
        for (x, &g) in row.iter().enumerate() {
            if glyphs::TaskObject::of(g).is_some_and(glyphs::TaskObject::freezes) {
                return Some(((x as i32, y as i32), g));
            }
        }
    }
    None
}

fn walk_keys(mut from: (i32, i32), to: (i32, i32)) -> Vec<u8> {
    let mut keys = Vec::new();
    while from != to {
        let (dx, dy) = ((to.0 - from.0).signum(), (to.1 - from.1).signum());
        keys.push(Dir::from_delta(dx, dy).expect("moving").key());
        from = (from.0 + dx, from.1 + dy);
    }
    keys
}

fn bolt_rows(effort: &Effort, rows: &mut Vec<Row>) -> Result<(), EnvError> {
    for (t, task) in [Task::FreezeWand, Task::FreezeHorn].into_iter().enumerate() {
        let mut env = LiteEnv::new(task);
        let mut rng = component_rng(5, "parity-bolt");
        // [orth/diag][d] -> (trials, successes); and overall (trials, successes, deaths).
        let mut by_d = [[(0u32, 0u32); 8]; 2];
        let (mut n, mut succ, mut death) = (0u32, 0u32, 0u32);
        let mut seed = 3_000_000;
        while n < effort.bolt_trials as u32 {
            seed += 1;
            let Some((orth, d, s, dead)) = freeze_trial(&mut env, task, seed, &mut rng)? else {
                continue;
            };
            let cell = &mut by_d[usize::from(!orth)][d];
            cell.0 += 1;
            cell.1 += u32::from(s);
            n += 1;
            succ += u32::from(s);
            death += u32::from(dead);
        }
        let tool = if t == 0 { "wand" } else { "horn" };
        let n_f = f64::from(n);
        let success = format!("{tool} success, uniform use");
        let dead = format!("{tool} death, uniform use");
        let lite_success = (f64::from(succ) / n_f, n_f);
        let lite_death = (f64::from(death) / n_f, n_f);
        let (real_success, real_death) = BOLT_ALL[t];
        rows.push(Row::proportion(
            Key("bolt", task, &success),
            (real_success, BOLT_N),
            lite_success,
        ));
        rows.push(Row::proportion(
            Key("bolt", task, &dead),
            (real_death, BOLT_N),
            lite_death,
        ));
        for (kind, name) in [(0usize, "orthogonal"), (1, "diagonal")] {
            for d in 0..8 {
                // Real trials per d: uniform cells and directions over the 8 x 8 room give
                // 1/8 of the orthogonal half for each d, and (15 - 2d)/64 of the diagonal half.
                let share = if kind == 0 {
                    1.0 / 8.0
                } else {
                    (15.0 - 2.0 * d as f64) / 64.0
                };
                let real_n = match (kind, d, t) {
                    (1, 7, 0) => 50.0,
                    (1, 7, 1) => 42.0,
                    _ => BOLT_N / 2.0 * share,
                };
                let (trials, hits) = by_d[kind][d];
                let lite = (
                    f64::from(hits) / f64::from(trials.max(1)),
                    f64::from(trials),
                );
                let real = (BOLT_BY_DISTANCE[kind * 2 + t][d], real_n);
                let metric = format!("{tool} {name} d={d}");
                // The real column is rounded to 0.001.
                rows.push(Row::proportion(Key("bolt", task, &metric), real, lite).widened(0.0005));
            }
        }
    }
    Ok(())
}

fn reset_rows(effort: &Effort, rows: &mut Vec<Row>) -> Result<(), EnvError> {
    // Spec §2 and measure/REPORT.md §1: the object lies under the start square.
    for (task, under, n) in [
        (Task::FreezeWand, 16.0 / 1000.0, 1000.0),
        (Task::LevitateBoots, 35.0 / 1000.0, 1000.0),
    ] {
        let mut env = LiteEnv::new(task);
        let mut hidden = 0;
        let mut flint = Vec::new();
        let mut rocks = Vec::new();
        for seed in 0..effort.resets as u64 {
            let obs = env.reset(4_000_000 + seed)?.0;
            hidden += usize::from(obs.message().starts_with("There is a staircase up here."));
            let count = |g: i16| -> f64 {
                obs.inventory()
                    .find(|s| s.glyph == g)
                    .and_then(|s| s.text.split_whitespace().next()?.parse().ok())
                    .unwrap_or(0.0)
            };
            flint.push(count(glyphs::FLINT));
            rocks.push(count(glyphs::ROCK));
        }
        let r = effort.resets as f64;
        let key = |metric| Key("reset", task, metric);
        let lite = (hidden as f64 / r, r);
        rows.push(Row::proportion(
            key("object under the start"),
            (under, n),
            lite,
        ));
        if task == Task::FreezeWand {
            // Means of the measured histograms (1000 resets).
            let mean = |v: &[f64]| (v.iter().sum::<f64>() / v.len() as f64, r);
            let flint_sd = sd(flint.iter().copied());
            rows.push(Row::mean(
                key("flint stones"),
                (17.637, 1000.0),
                mean(&flint),
                flint_sd,
            ));
            let rocks_sd = sd(rocks.iter().copied());
            rows.push(Row::mean(
                key("rocks"),
                (25.330, 1000.0),
                mean(&rocks),
                rocks_sd,
            ));
        }
    }
    Ok(())
}

/// Measures every row on the lite port.
pub fn rows(effort: &Effort) -> Result<Vec<Row>, EnvError> {
    let mut rows = Vec::new();
    random_rows(effort, &mut rows)?;
    expert_rows(effort, &mut rows)?;
    bolt_rows(effort, &mut rows)?;
    reset_rows(effort, &mut rows)?;
    Ok(rows)
}

/// The rows as a text table: group, task, metric, real, lite, tolerance, verdict.
pub fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:16} {:16} {:28} {:>9} {:>9} {:>9} {:>9}  ok",
        "group", "task", "metric", "real", "lite", "|diff|", "tol"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:16} {:16} {:28} {:>9.3} {:>9.3} {:>9.3} {:>9.3}  {}",
            r.group,
            r.task.slug(),
            r.metric,
            r.real,
            r.lite,
            (r.lite - r.real).abs(),
            r.tolerance,
            if r.ok() { "yes" } else { "NO" }
        );
    }
    out
}
