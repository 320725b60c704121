//! Fast, faithful environments for MEAD.
//!
//! [`minihack`] holds a pure-Rust port of the MiniHack skill tasks that reproduces the
//! measured behaviour of the real game (NetHack 3.6.6 through NLE) and returns the same
//! NLE-shaped observation, and a bridge that drives the real game through Python.
//! [`crafting`] holds the 2D crafting game of *Ask Your Humans* with its recipe files and
//! its abstraction. The [`registry`] names every task (`minihack/freeze-wand`,
//! `minihack-real/freeze-wand`, `crafting/2-steps`, ...) with its environment, abstraction and
//! goal.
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
//! ```

/// The 2D crafting game, its recipe files and its Ab-MDP abstraction.
pub mod crafting;
pub mod minihack;
pub mod registry;

pub use registry::{RegistryError, TaskSpec, lookup, tasks};
