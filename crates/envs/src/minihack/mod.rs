//! The MiniHack skill tasks: the observation type, the tasks, and the lite port.
//!
//! The real game (NLE) and the lite port produce the same [`NleObs`], so one object map and
//! one set of scripted behaviours drive both.

pub mod behaviours;
pub mod expert;
pub mod glyphs;
pub mod lite;
pub mod map;
pub mod obs;
pub mod parity;
pub mod rollout;
pub mod task;

pub use behaviours::MiniHackBehaviours;
pub use lite::LiteEnv;
pub use map::MiniHackMap;
pub use obs::{EndStatus, NleInfo, NleObs};
pub use task::{Command, Dir, RewardEvent, Room, Task};
