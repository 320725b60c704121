//! `crafting`: the 2D crafting game of *Ask Your Humans* (Chen et al. 2020/2021), the third
//! MEAD environment, with its Ab-MDP abstraction.
//!
//! The game's rules, the recipe, spawn and task file formats, episode generation, MEAD's
//! tasks, the abstraction and behaviours, the numbers measured on the original game and the
//! port's decisions are written up in full in `docs/crafting.md` in the repository; this
//! page summarises them.
//!
//! # The game
//!
//! A fully observed 5 × 5 map (x = column, y = row, `up` = y + 1) is split into two rooms by
//! a straight wall of four Blocks and one Door. The door starts closed; a **switch** (the door
//! is open exactly while it is in state 1) or a **key** (grab it, stand next to the door and
//! toggle: the door opens for good) on the agent's side opens it, 50/50. Each episode draws
//! one *spawn* of the [`World`]: a goal such as `"Make Gold Ore (Gold Ore=1)"` and named
//! objects placed on free cells of either room: resource **fonts** (infinite by default),
//! crafting **stations** and ground **items** (tools). Eight primitive [`Action`]s, by AYH
//! index: 0 up, 1 down, 2 right, 3 left, 4 toggle_switch, 5 grab, 6 mine, 7 craft. There is
//! no facing direction: grab, mine and craft act on the agent's own cell. Rules
//! ([`RecipeBook`]) are data: `mine` at a font with a tool creates a resource, `craft` at
//! `"<Product> Station"` consumes ingredients. The episode succeeds (reward 5, terminated)
//! when the inventory holds exactly the goal count, and is truncated after 100 steps.
//!
//! The 33 canonical rules live in `crates/envs/data/crafting/recipes.toml` and MEAD's task
//! spawns in `2-steps.toml`, `3-steps.toml`, `4-steps.toml` beside it, all embedded with
//! `include_str!` and validated on load; [`World::from_toml`] reads a world of your own
//! (rules and spawns in one file) and names the rule and field of any mistake
//! ([`RecipeError`]).
//!
//! # The abstraction (`docs/crafting.md`, "The abstraction" and "Behaviours")
//!
//! [`CraftingMap`] gives every item of a fixed, ordered item set ([`item_set`]: the closure
//! over the spawns, 3 / 5 / 9 items for the three tasks) one attribute: in the inventory
//! (count > 0), else in the world, else absent. Identities are the recipe book's
//! [`NameId`]s, shared by the three tasks. [`CraftingBehaviours`] are stateless closed-loop
//! scripts (BFS navigation that opens the door when needed, then grab / mine / craft); an
//! impossible change acts at random until the Ab-MDP's k-step rule ends the option.
//! [`make_abmdp`] builds the whole thing for a [`CraftingTask`].
//!
//! ```
//! use mead_abstraction::Env;
//! use mead_envs::crafting::{CraftingEnv, CraftingTask, make_abmdp, rollout};
//!
//! let mut env = CraftingEnv::new(CraftingTask::TwoSteps.world(), Default::default());
//! let (obs, _) = env.reset(7).unwrap();
//! assert_eq!(obs.world().name(obs.goal()), "Gold Ore");
//! let step = env.step(5).unwrap(); // grab
//! assert!(!step.done());
//!
//! let mut abmdp = make_abmdp(CraftingTask::TwoSteps, 1, 8).unwrap();
//! let episode = rollout::oracle_episode(&mut abmdp, 7).unwrap();
//! assert!(episode.success);
//! ```
//!
//! # Decisions
//!
//! Where the original is ambiguous, contradicts MEAD, or the port had to choose; each is
//! argued under its name in `docs/crafting.md`, "Port decisions".
//!
//! - **Fonts are infinite**, as in the original code; [`CraftingConfig::deplete_fonts`] gives
//!   each font one use, after which it vanishes (its attribute becomes absent).
//! - **4 Steps is two spawns**, drawn 50/50 (Wood stairs or Wooden Door); only the sampled
//!   goal's station is placed; the task goal ([`CraftingTask::goal`]) accepts either product.
//! - **Episode length**: 100 steps, reported as `truncated` (gym's `TimeLimit`); the Ab-MDP
//!   episode ends with it.
//! - **The key is not an item** by default ([`AbstractionConfig::include_key_item`] adds it);
//!   the behaviours open the door themselves.
//! - **The item set is the spawns' closure**; [`ItemSetKind::AllRules`] takes every name the
//!   rules mention.
//! - **Impossible behaviours act at random**: uniformly random primitive actions from a
//!   seeded stream.
//! - **Item vectors are tiled**: they are built outside this module, by
//!   `mead_abstraction::embedding::item_features` (the crate-wide tiled one-hot), where MEAD
//!   speaks of a repeated one-hot; either carries the same information.
//! - **A symbolic input for learned policies**: [`SymbolicEncoder`] (agent, walls, door
//!   state, switch state, key, one channel per name, inventory counts, goal) beside the AYH
//!   encoding ([`ObsEncoder`], whose one-hot grid is AYH's seven channels).
//! - **Success reward 5** by default ([`CraftingConfig::success_reward`]).
//! - **The original's quirks are kept**: the "Door" substring channel (so "Wooden Door
//!   Station" lights it), zero-count inventory entries kept and embedded, the `== 5` / `== 10`
//!   caps, uncapped grab. (No per-quirk flags: none changes the three tasks.)
//! - **AYH action indices** for the eight actions.
//! - **The port's own random streams**: ChaCha streams from `mead_abstraction::rng`
//!   (`"crafting-env"` per reset seed, `"crafting-behaviours"` per behaviour seed), no CPython
//!   stream.
//! - **Bad calls are errors**: stepping before `reset` or after the episode ended, or with an
//!   action outside 0..8, is a typed [`EnvError`](mead_abstraction::EnvError). (Inside the
//!   engine a finished game ignores actions, as AYH's does.)
//! - **Rule ambiguity**: when several font rules at one location are satisfied, the first in
//!   file order fires (AYH raises an error); a station must host exactly one rule and a
//!   location can never be an item (both checked on load). `chop` rules load but never fire:
//!   no primitive action chops.
//! - **Goal text and goal embedding**: the goal item is the trimmed text between the first
//!   `(` and `=`; the goal embedding is E of the goal item's first two words (AYH's 2nd and 3rd
//!   goal-text tokens for every canonical goal, and defined for one-word goals, on which AYH
//!   would crash).
//! - **Behaviour candidates and station choice**: only changes to another attribute are
//!   offered (N × 2 per state; a change to the current attribute is a no-op). Among several
//!   usable stations the nearest in BFS order wins (a tie-break by item-set order would
//!   matter only with two usable stations, which no MEAD task has).
//!
//! # Stairs-and-door (paper App. "Analysis of Assumptions")
//!
//! [`CraftingTask::StairsAndDoor`] (`crafting/stairs-and-door`) is the paper's adversarial
//! task, which it describes but does not publish, built here from its description: the goal
//! is Wood stairs *and* a Wooden Door at once (a spawn goal text may list several goals,
//! `"(Wood stairs=1, Wooden Door=1)"`, all needed: [`Spawn::also`]); each takes one Wood
//! Plank, made from one Wood; "once we start crafting, we can no longer collect additional"
//! wood ([`CraftingConfig::close_fonts_on_craft`]: the Tree vanishes at the first craft); and
//! "the attribute here is the quantity of the item in the inventory"
//! ([`AttributeKind::Count`]: `count_0` … `count_5`, items = the inventory items Axe, Wood,
//! Wood Plank, Wood stairs, Wooden Door). Behaviours ask for ±1 of an item; with
//! [`AbstractionConfig::behaviour_items`] = 2 they are also pairs of such changes (paper App.
//! "Multi-Item Behaviours"), and succeed only when X′ = Δ(X, b) (see [`behaviours`]). Every
//! transition of this task changes at most two items, so the two-item set holds an exact
//! prediction of each; single-item Δ keeps the ingredient a craft used up, and a planner
//! that trusts it mines one wood only.

pub mod behaviours;
mod env;
pub mod game;
pub mod map;
pub mod obs;
mod policy_input;
pub mod recipes;
pub mod rollout;
mod spawn;
mod task;
mod task_file;
pub mod world;

pub use behaviours::CraftingBehaviours;
pub use env::{
    CraftingConfig, CraftingEnv, CraftingInfo, MAX_STEPS, NUM_ACTIONS, STREAM, SUCCESS_REWARD,
};
pub use game::{Action, Cell, CraftingObs, Gate, Object, ObjectKind, Pos, Wall};
pub use map::{AbstractionConfig, AttributeKind, CraftingMap, ItemSetKind, attr, item_set};
pub use obs::{HashedWords, ObsEncoder, SymbolicEncoder, WordEmbedding};
pub use policy_input::CraftingPolicyInput;
pub use recipes::{NameId, NameKind, RecipeBook, RecipeError, Rule, Verb};
pub use spawn::{Scenario, ScenarioError};
pub use task::{CraftingAbMdp, CraftingTask, make_abmdp, make_world_abmdp, world_goal};
pub use task_file::{CraftingWorldTask, TaskFileError};
pub use world::{Spawn, SpawnSpec, World};
