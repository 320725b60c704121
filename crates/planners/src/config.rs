//! The error a planner configuration with an out-of-range value is refused with: the
//! workspace's one config error, whose key is the field as the config struct spells it.

pub use mead_abstraction::ConfigError;
