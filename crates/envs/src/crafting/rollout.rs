//! Episode statistics: the uniform-random policy on the low-level game, and the scripted
//! behaviours driven by an oracle plan through the Ab-MDP (the numbers measured on the
//! original game are in `docs/crafting.md`, "Measured on the original").

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{AbMdpError, Behaviour, Env, EnvError, Item};

use super::env::CraftingEnv;
use super::game::Action;
use super::map::{attr, identity};
use super::recipes::{NameId, NameKind};
use super::task::CraftingAbMdp;
use super::world::World;

/// The stream of the random policy's actions: `component_rng(seed, RANDOM_POLICY_STREAM)`.
pub const RANDOM_POLICY_STREAM: &str = "crafting-random-policy";

/// Aggregates of uniform-random episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RandomStats {
    /// Episodes played.
    pub episodes: u64,
    /// Episodes that reached the goal.
    pub successes: u64,
    /// Primitive steps taken in all.
    pub steps: u64,
}

impl RandomStats {
    /// The fraction of successful episodes.
    pub fn success_rate(&self) -> f64 {
        self.successes as f64 / self.episodes.max(1) as f64
    }

    /// The mean episode length.
    pub fn mean_steps(&self) -> f64 {
        self.steps as f64 / self.episodes.max(1) as f64
    }
}

/// Plays `episodes` episodes of uniformly random actions until each ends (goal or time
/// limit). Episode i resets with seed `seed + i`; actions come from one stream seeded by `seed`.
pub fn random_policy(
    env: &mut CraftingEnv,
    episodes: u64,
    seed: u64,
) -> Result<RandomStats, EnvError> {
    let mut rng = component_rng(seed, RANDOM_POLICY_STREAM);
    let n = env.num_actions() as u32;
    let mut stats = RandomStats::default();
    for ep in 0..episodes {
        env.reset(seed.wrapping_add(ep))?;
        loop {
            let step = env.step(below(&mut rng, n) as usize)?;
            stats.steps += 1;
            if step.terminated {
                stats.successes += 1;
            }
            if step.done() {
                break;
            }
        }
        stats.episodes += 1;
    }
    Ok(stats)
}

/// The items to bring into the inventory, in order, to reach the goal of `spawn`: for every
/// rule on the way (the first producer in file order whose location the spawn places), its
/// tools once, then its ingredients, then its product. `None` when the goal cannot be made
/// from the spawn's objects, or a rule needs more than one of an input (one behaviour brings
/// in one item; the abstraction hides counts).
pub fn oracle_plan(world: &World, spawn: usize) -> Option<Vec<NameId>> {
    fn add(
        world: &World,
        objects: &[NameId],
        item: NameId,
        plan: &mut Vec<NameId>,
        depth: u32,
    ) -> Option<()> {
        if depth > 64 {
            return None;
        }
        if world.kind(item) == NameKind::Item && objects.contains(&item) {
            if !plan.contains(&item) {
                plan.push(item);
            }
            return Some(());
        }
        let book = world.book();
        let rule = book
            .producers(item)
            .iter()
            .map(|&r| book.rule(usize::from(r)))
            .find(|r| objects.contains(&r.location) && Action::of_verb(r.verb).is_some())?;
        if rule.inputs().any(|(_, c)| c != 1) {
            return None;
        }
        for &(tool, _) in &rule.requires {
            if !plan.contains(&tool) {
                add(world, objects, tool, plan, depth + 1)?;
            }
        }
        for &(ingredient, _) in &rule.consumes {
            add(world, objects, ingredient, plan, depth + 1)?;
        }
        plan.push(item);
        Some(())
    }
    let s = world.spawns().get(spawn)?;
    let mut plan = Vec::new();
    add(world, &s.objects, s.goal, &mut plan, 0)?;
    Some(plan)
}

/// One oracle-driven episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OracleEpisode {
    /// The environment rewarded the episode (its goal was reached).
    pub success: bool,
    /// Primitive steps.
    pub frames: u32,
    /// Abstract steps (options executed).
    pub abstract_steps: u32,
    /// Options that ended without reaching their target (k unchanged steps or a side change).
    pub failed_options: u32,
}

/// Resets `abmdp` with `seed` and follows the oracle plan with the scripted behaviours: each
/// plan item's behaviour (item → in_inventory) is re-selected until it succeeds, as MEAD's
/// planner would after a timeout, until the low-level episode ends.
pub fn oracle_episode(abmdp: &mut CraftingAbMdp, seed: u64) -> Result<OracleEpisode, AbMdpError> {
    abmdp.reset(seed)?;
    let obs = abmdp.env().observation();
    let plan = oracle_plan(obs.world(), obs.spawn_index()).unwrap_or_default();
    let mut ep = OracleEpisode::default();
    let mut reward = 0.0;
    'plan: for target in plan {
        let id = identity(target);
        loop {
            if abmdp.is_done() {
                break 'plan;
            }
            let Some(current) = abmdp
                .state()
                .items()
                .iter()
                .find(|x| x.identity == id)
                .map(|x| x.attribute)
            else {
                break 'plan;
            };
            if current == attr::IN_INVENTORY {
                break;
            }
            let b = Behaviour::new(Item::new(id, current), attr::IN_INVENTORY);
            let out = abmdp.step(&b)?;
            ep.abstract_steps += 1;
            ep.frames += out.frames;
            reward += out.reward;
            if !out.success {
                ep.failed_options += 1;
            }
        }
    }
    ep.success = reward > 0.0;
    Ok(ep)
}

/// Aggregates of oracle-driven episodes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OracleStats {
    /// The episodes.
    pub episodes: Vec<OracleEpisode>,
}

impl OracleStats {
    /// The number of episodes.
    pub fn n(&self) -> usize {
        self.episodes.len()
    }

    /// The fraction of successful episodes.
    pub fn success_rate(&self) -> f64 {
        let s = self.episodes.iter().filter(|e| e.success).count();
        s as f64 / self.n().max(1) as f64
    }

    /// Mean and sample standard deviation of the primitive steps per episode.
    pub fn frames(&self) -> (f64, f64) {
        mean_sd(self.episodes.iter().map(|e| f64::from(e.frames)))
    }

    /// The most primitive steps any episode took.
    pub fn max_frames(&self) -> u32 {
        self.episodes.iter().map(|e| e.frames).max().unwrap_or(0)
    }

    /// Mean and sample standard deviation of the abstract steps per episode.
    pub fn abstract_steps(&self) -> (f64, f64) {
        mean_sd(self.episodes.iter().map(|e| f64::from(e.abstract_steps)))
    }

    /// The mean number of failed options per episode.
    pub fn mean_failed_options(&self) -> f64 {
        mean_sd(self.episodes.iter().map(|e| f64::from(e.failed_options))).0
    }
}

/// Runs `episodes` oracle episodes; episode i resets with seed `seed + i`.
pub fn oracle(
    abmdp: &mut CraftingAbMdp,
    episodes: u64,
    seed: u64,
) -> Result<OracleStats, AbMdpError> {
    let mut stats = OracleStats::default();
    for ep in 0..episodes {
        stats
            .episodes
            .push(oracle_episode(abmdp, seed.wrapping_add(ep))?);
    }
    Ok(stats)
}

/// The mean and the sample standard deviation.
pub fn mean_sd(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = xs.collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}
