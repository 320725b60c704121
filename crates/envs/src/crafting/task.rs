//! MEAD's three crafting tasks (spec §9) and the Ab-MDP constructors.

use std::sync::{Arc, OnceLock};

use mead_abstraction::{AbMdp, AbMdpError, Goal, Item};
use serde::{Deserialize, Serialize};

use super::behaviours::CraftingBehaviours;
use super::env::{CraftingConfig, CraftingEnv};
use super::map::{AbstractionConfig, CraftingMap, attr, identity};
use super::recipes::RecipeBook;
use super::world::World;

/// A crafting environment wrapped as an Ab-MDP with the scripted abstraction.
pub type CraftingAbMdp = AbMdp<CraftingEnv, CraftingMap, CraftingBehaviours>;

/// One of MEAD's crafting tasks: the canonical recipe book with the task's spawns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum CraftingTask {
    /// "2 Steps": grab the Pickaxe, mine Gold Ore.
    TwoSteps,
    /// "3 Steps": grab the Pickaxe, mine a Diamond, craft Diamond Boots.
    ThreeSteps,
    /// "4 Steps": grab the Axe, mine Wood, craft a Wood Plank, craft Wood stairs or a Wooden
    /// Door (one goal per episode, 50/50; decision D2).
    FourSteps,
}

impl CraftingTask {
    /// The three tasks.
    pub const ALL: [CraftingTask; 3] = [
        CraftingTask::TwoSteps,
        CraftingTask::ThreeSteps,
        CraftingTask::FourSteps,
    ];

    /// The slug used in task ids (`crafting/<slug>`).
    pub const fn slug(self) -> &'static str {
        match self {
            CraftingTask::TwoSteps => "2-steps",
            CraftingTask::ThreeSteps => "3-steps",
            CraftingTask::FourSteps => "4-steps",
        }
    }

    /// The task with this slug.
    pub fn from_name(name: &str) -> Option<CraftingTask> {
        CraftingTask::ALL.into_iter().find(|t| t.slug() == name)
    }

    /// The behaviours of an optimal abstract plan (MEAD's "N Steps").
    pub const fn optimal_steps(self) -> u32 {
        match self {
            CraftingTask::TwoSteps => 2,
            CraftingTask::ThreeSteps => 3,
            CraftingTask::FourSteps => 4,
        }
    }

    /// The embedded spawn file (`crates/envs/data/crafting/<slug>.toml`).
    pub const fn spawn_file(self) -> &'static str {
        match self {
            CraftingTask::TwoSteps => include_str!("../../data/crafting/2-steps.toml"),
            CraftingTask::ThreeSteps => include_str!("../../data/crafting/3-steps.toml"),
            CraftingTask::FourSteps => include_str!("../../data/crafting/4-steps.toml"),
        }
    }

    /// The task's world: the canonical recipe book and the task's spawns (built once).
    pub fn world(self) -> Arc<World> {
        static WORLDS: [OnceLock<Arc<World>>; 3] =
            [OnceLock::new(), OnceLock::new(), OnceLock::new()];
        let cell = &WORLDS[self as usize];
        Arc::clone(cell.get_or_init(|| {
            let world = World::with_spawns_toml(RecipeBook::canonical(), self.spawn_file())
                .expect("the embedded spawn files are valid (a unit test loads them)");
            Arc::new(world)
        }))
    }

    /// The task's goal over abstract states: its goal item in the inventory (for 4 Steps,
    /// either product; only the sampled goal's station exists, so only that one is reachable).
    pub fn goal(self) -> Goal {
        world_goal(&self.world())
    }
}

/// The goal of a world over abstract states: some spawn's goal item in the inventory.
pub fn world_goal(world: &World) -> Goal {
    let mut goals: Vec<Goal> = Vec::new();
    for s in world.spawns() {
        let g = Goal::item(Item::new(identity(s.goal), attr::IN_INVENTORY));
        if !goals.contains(&g) {
            goals.push(g);
        }
    }
    if goals.len() == 1 {
        goals.remove(0)
    } else {
        Goal::Any(goals)
    }
}

/// The Ab-MDP of `task` with the default settings (spec §10): the closure item set, scripted
/// behaviours whose random fallback is seeded by `behaviour_seed`, and the unchanged-steps
/// limit `k` (MEAD uses 8; `k = 0` is an error).
pub fn make_abmdp(
    task: CraftingTask,
    behaviour_seed: u64,
    k: u32,
) -> Result<CraftingAbMdp, AbMdpError> {
    make_world_abmdp(
        task.world(),
        CraftingConfig::default(),
        &AbstractionConfig::default(),
        behaviour_seed,
        k,
    )
}

/// The Ab-MDP of any world with explicit settings.
pub fn make_world_abmdp(
    world: Arc<World>,
    config: CraftingConfig,
    abstraction: &AbstractionConfig,
    behaviour_seed: u64,
    k: u32,
) -> Result<CraftingAbMdp, AbMdpError> {
    let env = CraftingEnv::new(Arc::clone(&world), config);
    let map = CraftingMap::new(Arc::clone(&world), abstraction);
    let behaviours = CraftingBehaviours::new(world, behaviour_seed);
    AbMdp::new(env, map, behaviours, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_task_worlds_load() {
        for task in CraftingTask::ALL {
            let world = task.world();
            assert!(!world.spawns().is_empty(), "{task:?}");
            assert_eq!(CraftingTask::from_name(task.slug()), Some(task));
        }
        assert_eq!(CraftingTask::FourSteps.world().spawns().len(), 2);
        assert!(matches!(CraftingTask::FourSteps.goal(), Goal::Any(ref g) if g.len() == 2));
        assert!(matches!(
            make_abmdp(CraftingTask::TwoSteps, 0, 0),
            Err(AbMdpError::ZeroK)
        ));
    }
}
