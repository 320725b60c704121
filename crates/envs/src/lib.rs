//! Fast, faithful environments for MEAD.
//!
//! [`minihack`] holds a pure-Rust port of the MiniHack skill tasks that reproduces the
//! measured behaviour of the real game (NetHack 3.6.6 through NLE) and returns the same
//! NLE-shaped observation, and a bridge that drives the real game through Python.
//! [`crafting`] holds the 2D crafting game of *Ask Your Humans* with its recipe files and
//! its abstraction. The [`registry`] names every task (`minihack/freeze-wand`,
//! `minihack-real/freeze-wand`, `crafting/2-steps`, a crafting world of your own as
//! `crafting/custom`) with its environment and goal, and [`TaskSpec::build`] turns any of
//! them into its Ab-MDP, a `Box<dyn AbstractEnv>`, on scripted or learned behaviours.
//!
//! ```
//! use mead_abstraction::Env;
//! use mead_envs::minihack::{LiteEnv, Task};
//!
//! let mut env = LiteEnv::new(Task::FreezeWand);
//! let (obs, _) = env.reset(7).unwrap();
//! assert_eq!(obs.time(), 1);
//! let step = env.step(8).unwrap(); // PICKUP
//! assert!(!step.terminated);
//!
//! // Any task, one builder: behaviour seed 1, k = 8, scripted behaviours.
//! let task = mead_envs::lookup("crafting/2-steps").unwrap();
//! let mut abmdp = task.build(&mead_envs::TaskOptions::new(1, 8)).unwrap();
//! let x0 = abmdp.reset(7).unwrap().clone();
//! let out = abmdp.step(&abmdp.candidates()[0]).unwrap();
//! assert!(out.frames >= 1 && x0.len() > 0);
//! ```

pub mod crafting;
mod env_config;
pub mod minihack;
pub mod registry;

pub use env_config::EnvConfig;
pub use registry::{
    BehaviourSource, CUSTOM_CRAFTING, EnvKind, MapSource, RegistryError, TaskOptions, TaskSpec,
    lookup, resolve, tasks,
};
