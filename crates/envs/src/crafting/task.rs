//! MEAD's three crafting tasks (`docs/crafting.md`, "MEAD's tasks") and the Ab-MDP
//! constructors.

use std::sync::{Arc, OnceLock};

use mead_abstraction::{AbMdp, AbMdpError, Goal};
use serde::{Deserialize, Serialize};

use super::behaviours::CraftingBehaviours;
use super::env::{CraftingConfig, CraftingEnv};
use super::map::{AbstractionConfig, AttributeKind, CraftingMap, spawn_goal};
use super::recipes::RecipeBook;
use super::task_file::CraftingWorldTask;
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
    /// Door (one goal per episode, 50/50, as two spawns: `docs/crafting.md`, "4 Steps is two
    /// spawns").
    FourSteps,
    /// The adversarial task of MEAD's App. "Analysis of Assumptions": hold Wood stairs and a
    /// Wooden Door at once, with no more wood once crafting starts; attributes are inventory
    /// counts. Single-item behaviours mislead the planner here, two-item ones do not.
    StairsAndDoor,
}

impl CraftingTask {
    /// MEAD's three evaluation tasks ("2/3/4 Steps").
    pub const ALL: [CraftingTask; 3] = [
        CraftingTask::TwoSteps,
        CraftingTask::ThreeSteps,
        CraftingTask::FourSteps,
    ];

    /// Every registered task: the three of [`ALL`](Self::ALL) and stairs-and-door.
    pub const REGISTERED: [CraftingTask; 4] = [
        CraftingTask::TwoSteps,
        CraftingTask::ThreeSteps,
        CraftingTask::FourSteps,
        CraftingTask::StairsAndDoor,
    ];

    /// The slug used in task ids (`crafting/<slug>`).
    pub const fn slug(self) -> &'static str {
        match self {
            CraftingTask::TwoSteps => "2-steps",
            CraftingTask::ThreeSteps => "3-steps",
            CraftingTask::FourSteps => "4-steps",
            CraftingTask::StairsAndDoor => "stairs-and-door",
        }
    }

    /// The task with this slug.
    pub fn from_name(name: &str) -> Option<CraftingTask> {
        CraftingTask::REGISTERED
            .into_iter()
            .find(|t| t.slug() == name)
    }

    /// The behaviours of an optimal abstract plan (MEAD's "N Steps").
    pub const fn optimal_steps(self) -> u32 {
        match self {
            CraftingTask::TwoSteps => 2,
            CraftingTask::ThreeSteps => 3,
            CraftingTask::FourSteps => 4,
            CraftingTask::StairsAndDoor => 7,
        }
    }

    /// The embedded task file (`crates/envs/data/crafting/<slug>.toml`).
    pub const fn spawn_file(self) -> &'static str {
        match self {
            CraftingTask::TwoSteps => include_str!("../../data/crafting/2-steps.toml"),
            CraftingTask::ThreeSteps => include_str!("../../data/crafting/3-steps.toml"),
            CraftingTask::FourSteps => include_str!("../../data/crafting/4-steps.toml"),
            CraftingTask::StairsAndDoor => {
                include_str!("../../data/crafting/stairs-and-door.toml")
            }
        }
    }

    /// The task as its file defines it, read (once) by the loader of any task file against
    /// the canonical rules.
    pub fn setup(self) -> &'static CraftingWorldTask {
        static TASKS: [OnceLock<CraftingWorldTask>; 4] = [
            OnceLock::new(),
            OnceLock::new(),
            OnceLock::new(),
            OnceLock::new(),
        ];
        TASKS[self as usize].get_or_init(|| {
            CraftingWorldTask::parse(self.spawn_file(), RecipeBook::canonical())
                .expect("the embedded task files are valid (a unit test loads them)")
        })
    }

    /// The task's game settings (its file's `[task]` table: fonts that close at the first
    /// craft for stairs-and-door).
    pub fn config(self) -> CraftingConfig {
        self.setup().config
    }

    /// What the task's attributes say: presence, or inventory counts for stairs-and-door.
    pub fn attributes(self) -> AttributeKind {
        self.setup().attributes
    }

    /// The task's abstraction with `behaviour_items` items per behaviour (1 or 2) and its
    /// [`attributes`](Self::attributes).
    pub fn abstraction(self, behaviour_items: u8) -> AbstractionConfig {
        self.setup().abstraction(behaviour_items)
    }

    /// The task's world: the canonical recipe book and the task's spawns (built once).
    pub fn world(self) -> Arc<World> {
        Arc::clone(&self.setup().world)
    }

    /// The task's goal over abstract states: its goal item in the inventory (for 4 Steps,
    /// either product; only the sampled goal's station exists, so only that one is reachable;
    /// for stairs-and-door, one of each).
    pub fn goal(self) -> Goal {
        self.setup().goal()
    }
}

/// The goal of a world over abstract states with `kind` attributes: some spawn's goal items
/// in the inventory.
pub fn world_goal(world: &World, kind: AttributeKind) -> Goal {
    let mut goals: Vec<Goal> = Vec::new();
    for s in world.spawns() {
        let g = spawn_goal(s, kind);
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

/// The Ab-MDP of `task` with the default settings: the closure item set,
/// single-item scripted behaviours whose random fallback is seeded by `behaviour_seed`, and
/// the unchanged-steps limit `k` (MEAD uses 8; `k = 0` is an error).
pub fn make_abmdp(
    task: CraftingTask,
    behaviour_seed: u64,
    k: u32,
) -> Result<CraftingAbMdp, AbMdpError> {
    make_world_abmdp(
        task.world(),
        task.config(),
        &task.abstraction(1),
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
    let behaviours = CraftingBehaviours::with_abstraction(world, abstraction, behaviour_seed);
    AbMdp::new(env, map, behaviours, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_task_worlds_load() {
        for task in CraftingTask::REGISTERED {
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
