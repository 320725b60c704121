//! The MiniHack skill tasks: the observation type, the tasks, and the lite port.
//!
//! The real game ([`nle`], through a Python bridge) and the lite port ([`lite`]) produce the
//! same [`NleObs`], so one object map and one set of scripted behaviours drive both;
//! [`MiniHackEnv`] is either.

pub mod behaviours;
mod env;
pub mod expert;
pub mod glyphs;
pub mod lite;
pub mod map;
pub mod map_input;
pub mod nle;
pub mod obs;
pub mod parity;
pub mod policy_input;
pub mod rollout;
pub mod task;

pub use behaviours::MiniHackBehaviours;
pub use env::MiniHackEnv;
pub use lite::LiteEnv;
pub use map::MiniHackMap;
pub use map_input::MiniHackMapInput;
pub use obs::{EndStatus, NleInfo, NleObs};
pub use policy_input::MiniHackPolicyInput;
pub use task::{Command, Dir, RewardEvent, Room, Task};
