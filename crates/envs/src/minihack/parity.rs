//! Parity of the lite port with the real game: the numbers measured on the real game, and the
//! same numbers measured on the lite port, each with a tolerance of three standard errors
//! derived from both episode counts.
//!
//! The real numbers come from NetHack 3.6.6 / NLE 1.3.0 / MiniHack 1.0.2, measured by
//! `xtask/python/measure_real.py` (`cargo xtask measure-real`), which writes the data file
//! `crates/envs/data/minihack/parity-real.json`; this module compiles that file in
//! ([`real::REAL_JSON`]) and reads every real value and episode count from it. The groups:
//! a uniformly random policy on all eight tasks, the scripted experts, single uses of the wand
//! and the horn by direction and distance, and seeded resets. `docs/minihack-lite.md`
//! describes the measurements and holds the table.
//!
//! Every row is a parity test except the flint-stone count at reset: the lite port draws that
//! count from a histogram of real resets instead of modelling it, so its row only checks the
//! copied histogram against the measured mean. It is a [`Check::Consistency`] row, shown in
//! the table but not counted among the parity rows ([`summary`]).

use std::fmt::Write as _;

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{Env, EnvError};

use super::LiteEnv;
use super::expert::DirRule;
use super::glyphs;
use super::obs::NleObs;
use super::rollout::{self, RolloutStats};
use super::task::{Dir, Task};

pub mod real;

pub use real::{RealData, RealDataError};

/// Why the parity rows cannot be computed.
#[derive(Debug, thiserror::Error)]
pub enum ParityError {
    /// The real-game data file is unusable.
    #[error(transparent)]
    Real(#[from] RealDataError),
    /// The lite port failed.
    #[error("the lite port failed: {0}")]
    Lite(#[from] EnvError),
}

/// What a row's tolerance check means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Check {
    /// The lite port against the real game: a parity test.
    Parity,
    /// The lite port against a distribution it copies from the real game: a consistency check
    /// of the copy, not a parity test.
    Consistency,
}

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
    /// Parity test or consistency check.
    pub check: Check,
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

    fn consistency(mut self) -> Self {
        self.check = Check::Consistency;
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
            check: Check::Parity,
        }
    }
}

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

/// The success and death rows of one task and group: the real game's (success, death) of
/// `real_n` episodes against the lite port's rollouts `s`.
fn outcome_rows<'a>(
    key: &impl Fn(&'a str) -> Key<'a>,
    (success, death, real_n): (f64, f64, f64),
    s: &RolloutStats,
    rows: &mut Vec<Row>,
) {
    let n = s.n() as f64;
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
}

fn random_rows(effort: &Effort, real: &RealData, rows: &mut Vec<Row>) -> Result<(), ParityError> {
    for task in Task::ALL {
        let r = real.random_row(task)?;
        let real_n = f64::from(r.episodes);
        let mut env = LiteEnv::new(task);
        let s = rollout::random_policy(&mut env, task, 1_000_000, effort.random_episodes, 7)?;
        let n = s.n() as f64;
        let e = &s.episodes;
        let key = |metric| Key("random", task, metric);
        outcome_rows(&key, (r.success, r.death, real_n), &s, rows);
        rows.push(Row::proportion(
            key("time limit"),
            (r.time_limit, real_n),
            (s.time_limit(), n),
        ));
        if task == Task::LevitateFreeze {
            let v = (s.ended_no_reward(), n);
            rows.push(Row::proportion(
                key("froze unlevitated"),
                (r.ended_no_reward, real_n),
                v,
            ));
        }
        let len_sd = sd(e.iter().map(|x| f64::from(x.steps)));
        rows.push(Row::mean(
            key("mean len"),
            (r.mean_len, real_n),
            (s.mean_len(), n),
            len_sd,
        ));
        let ret_sd = sd(e.iter().map(|x| x.ret));
        rows.push(Row::mean(
            key("mean return"),
            (r.mean_return, real_n),
            (s.mean_return(), n),
            ret_sd,
        ));
        // The no-time fraction, compared as no-time steps per episode over the mean length.
        let pen_sd = sd(e.iter().map(|x| f64::from(x.penalty_steps))) / s.mean_len();
        let pen = (s.penalty_step_fraction(), n);
        rows.push(Row::mean(
            key("no-time fraction"),
            (r.no_time_fraction, real_n),
            pen,
            pen_sd,
        ));
        let flint_sd = sd(e.iter().map(|x| f64::from(x.flint_thrown)));
        let flint = (s.mean_flint_thrown(), n);
        rows.push(Row::mean(
            key("flint thrown"),
            (r.mean_flint_thrown, real_n),
            flint,
            flint_sd,
        ));
    }
    Ok(())
}

fn expert_rows(effort: &Effort, real: &RealData, rows: &mut Vec<Row>) -> Result<(), ParityError> {
    for r in &real.expert.rows {
        let (task, rule) = (r.task, r.rule);
        let real_n = f64::from(r.episodes);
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
        outcome_rows(&key, (r.success, r.death, real_n), &s, rows);
        if let Some(steps) = r.mean_steps_to_success {
            let (mean, steps_sd) = s.steps_to_success();
            let real = (steps, f64::from(r.successes));
            let lite = (mean, n * s.success());
            rows.push(Row::mean(key("steps to success"), real, lite, steps_sd));
        }
    }
    Ok(())
}

/// One freeze trial as in the bolt group of `xtask/python/measure_real.py`: pick the tool up,
/// walk to a uniform cell, use it once in a uniform direction. Returns (orthogonal, d,
/// success, death).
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

fn bolt_rows(effort: &Effort, real: &RealData, rows: &mut Vec<Row>) -> Result<(), ParityError> {
    for task in [Task::FreezeWand, Task::FreezeHorn] {
        let measured = real.bolt_tool(task)?;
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
        let tool = if task == Task::FreezeWand {
            "wand"
        } else {
            "horn"
        };
        let n_f = f64::from(n);
        let real_n = f64::from(measured.trials);
        let success = format!("{tool} success, uniform use");
        let dead = format!("{tool} death, uniform use");
        let lite_success = (f64::from(succ) / n_f, n_f);
        let lite_death = (f64::from(death) / n_f, n_f);
        rows.push(Row::proportion(
            Key("bolt", task, &success),
            (measured.success, real_n),
            lite_success,
        ));
        rows.push(Row::proportion(
            Key("bolt", task, &dead),
            (measured.death, real_n),
            lite_death,
        ));
        let kinds = [
            (0usize, "orthogonal", &measured.by_distance.orthogonal),
            (1, "diagonal", &measured.by_distance.diagonal),
        ];
        for (kind, name, cells) in kinds {
            for cell in cells {
                // A distance the real trials never met has nothing to compare.
                let Some(value) = cell.success.filter(|_| cell.trials > 0) else {
                    continue;
                };
                let (trials, hits) = by_d[kind][cell.d.min(7)];
                let lite = (
                    f64::from(hits) / f64::from(trials.max(1)),
                    f64::from(trials),
                );
                let metric = format!("{tool} {name} d={}", cell.d);
                let real = (value, f64::from(cell.trials));
                rows.push(Row::proportion(Key("bolt", task, &metric), real, lite));
            }
        }
    }
    Ok(())
}

fn reset_rows(effort: &Effort, real: &RealData, rows: &mut Vec<Row>) -> Result<(), ParityError> {
    for task in [Task::FreezeWand, Task::LevitateBoots] {
        let measured = real.reset_row(task)?;
        let n = f64::from(measured.resets);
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
            (measured.object_under_start, n),
            lite,
        ));
        if task == Task::FreezeWand {
            let mean = |v: &[f64]| (v.iter().sum::<f64>() / v.len() as f64, r);
            // The lite port draws the flint count from a histogram of real resets: this row
            // checks that copy, it does not test the port.
            let flint_sd = sd(flint.iter().copied());
            rows.push(
                Row::mean(
                    key("flint stones"),
                    (measured.flint.mean, n),
                    mean(&flint),
                    flint_sd,
                )
                .consistency(),
            );
            // The rocks are modelled (three stacks of rn1(6, 6)): a parity row.
            let rocks_sd = sd(rocks.iter().copied());
            rows.push(Row::mean(
                key("rocks"),
                (measured.rocks.mean, n),
                mean(&rocks),
                rocks_sd,
            ));
        }
    }
    Ok(())
}

/// Measures every row on the lite port, against the compiled-in real data.
pub fn rows(effort: &Effort) -> Result<Vec<Row>, ParityError> {
    rows_against(&RealData::embedded()?, effort)
}

/// Measures every row on the lite port, against `real`.
pub fn rows_against(real: &RealData, effort: &Effort) -> Result<Vec<Row>, ParityError> {
    let mut rows = Vec::new();
    random_rows(effort, real, &mut rows)?;
    expert_rows(effort, real, &mut rows)?;
    bolt_rows(effort, real, &mut rows)?;
    reset_rows(effort, real, &mut rows)?;
    Ok(rows)
}

/// The rows as a text table: group, task, metric, real, lite, tolerance, verdict (a
/// consistency check says so), followed by the [`summary`].
pub fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:16} {:16} {:28} {:>9} {:>9} {:>9} {:>9}  ok",
        "group", "task", "metric", "real", "lite", "|diff|", "tol"
    );
    for r in rows {
        let verdict = if r.ok() { "yes" } else { "NO" };
        let note = match r.check {
            Check::Parity => "",
            Check::Consistency => " (consistency check, not a parity test)",
        };
        let _ = writeln!(
            out,
            "{:16} {:16} {:28} {:>9.3} {:>9.3} {:>9.3} {:>9.3}  {verdict}{note}",
            r.group,
            r.task.slug(),
            r.metric,
            r.real,
            r.lite,
            (r.lite - r.real).abs(),
            r.tolerance,
        );
    }
    out.push_str(&summary(rows));
    out
}

/// Counts of the rows within tolerance: "parity rows: 138 of 138 within tolerance;
/// consistency checks (not parity tests): 1 of 1".
pub fn summary(rows: &[Row]) -> String {
    let count = |check: Check| {
        let of: Vec<_> = rows.iter().filter(|r| r.check == check).collect();
        (of.iter().filter(|r| r.ok()).count(), of.len())
    };
    let (parity_ok, parity) = count(Check::Parity);
    let (consistent, checks) = count(Check::Consistency);
    format!(
        "parity rows: {parity_ok} of {parity} within tolerance; consistency checks (not parity tests): {consistent} of {checks}\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn real() -> RealData {
        RealData::embedded().expect("the compiled-in data file parses")
    }

    #[test]
    fn the_data_file_holds_every_row_the_table_needs() {
        let real = real();
        for task in Task::ALL {
            let r = real.random_row(task).expect("a random row");
            assert!(r.episodes > 0 && r.steps > 0, "{task:?}");
        }
        let mut expert: Vec<_> = real.expert.rows.iter().map(|r| (r.task, r.rule)).collect();
        assert_eq!(expert.len(), 14);
        expert.dedup();
        assert_eq!(expert.len(), 14, "no row twice");
        for task in [Task::FreezeHorn, Task::FreezeWand, Task::FreezeRandom] {
            for rule in [DirRule::Best, DirRule::RandomDiagonal, DirRule::Uniform] {
                assert!(expert.contains(&(task, rule)), "{task:?} {rule:?}");
            }
        }
        for task in [Task::FreezeWand, Task::FreezeHorn] {
            let bolt = real.bolt_tool(task).expect("a bolt row");
            let cells = bolt
                .by_distance
                .orthogonal
                .iter()
                .chain(&bolt.by_distance.diagonal);
            assert_eq!(cells.clone().count(), 16);
            assert_eq!(cells.map(|c| c.trials).sum::<u32>(), bolt.trials);
        }
        for task in [Task::FreezeWand, Task::LevitateBoots] {
            let reset = real.reset_row(task).expect("a reset row");
            let counted: u32 = reset.flint.histogram.iter().map(|&(_, c)| c).sum();
            assert_eq!(counted, reset.resets);
        }
        for (group, settings) in real.settings() {
            let v = &settings.versions;
            assert_eq!(
                (v.nle.as_str(), v.minihack.as_str()),
                ("1.3.0", "1.0.2"),
                "{group}"
            );
        }
    }

    #[test]
    fn a_malformed_data_file_is_an_error() {
        assert!(matches!(
            RealData::parse("{}"),
            Err(RealDataError::Parse(_))
        ));
        let mut real = real();
        real.random.tasks.retain(|r| r.task != Task::Sandbox);
        let effort = Effort {
            random_episodes: 2,
            expert_episodes: 2,
            bolt_trials: 2,
            resets: 2,
        };
        assert!(matches!(
            rows_against(&real, &effort),
            Err(ParityError::Real(RealDataError::Missing(_)))
        ));
    }

    #[test]
    fn the_flint_row_is_a_consistency_check_outside_the_parity_count() {
        let real = real();
        let mut rows = Vec::new();
        let effort = Effort {
            resets: 20_000,
            ..Effort::default()
        };
        reset_rows(&effort, &real, &mut rows).expect("the lite port resets");
        let checks: Vec<_> = rows
            .iter()
            .filter(|r| r.check == Check::Consistency)
            .collect();
        assert_eq!(checks.len(), 1);
        assert_eq!(checks[0].metric, "flint stones");
        assert!(checks[0].ok(), "{}", table(&rows));
        let rocks = rows.iter().find(|r| r.metric == "rocks").expect("rocks");
        assert_eq!(rocks.check, Check::Parity);
        let text = table(&rows);
        assert!(
            text.contains("flint stones") && text.contains("consistency check, not a parity test")
        );
        assert!(
            summary(&rows).starts_with(&format!(
                "parity rows: {n} of {n} within tolerance; consistency checks (not parity tests): 1 of 1",
                n = rows.len() - 1
            )),
            "{}",
            summary(&rows)
        );
    }
}
