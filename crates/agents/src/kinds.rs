//! The agent kinds, listed in one place, and [`build_agent`], the one way a config becomes
//! an agent.
//!
//! A new kind is one file in this crate that defines an [`AgentKind`] (its name, the
//! behaviour seeds of the Ab-MDPs it runs on, how to check and build it) and one line in
//! [`AGENT_KINDS`].

use mead_abstraction::{AbstractEnv, ConfigError, Goal};

use crate::{AgentError, AgentsConfig, RoundAgent};

/// Builds an agent of one kind on its Ab-MDPs (in the order of its behaviour seeds).
pub type BuildFn = fn(
    &AgentsConfig,
    Vec<Box<dyn AbstractEnv>>,
    &Goal,
    u64,
) -> Result<Box<dyn RoundAgent>, AgentError>;

/// One kind of agent.
pub struct AgentKind {
    /// Its name in `[agent] kind`.
    pub name: &'static str,
    /// One line on what it is.
    pub about: &'static str,
    /// The behaviour seeds of the Ab-MDPs it runs on, one Ab-MDP each, drawn from the run
    /// seed.
    pub behaviour_seeds: fn(&AgentsConfig, u64) -> Vec<u64>,
    /// Whether it learns from a training reward, so that `agent.reward` applies (the PPO and
    /// Dreamer baselines; MEAD explores on its own count reward whatever the setting).
    pub learns_from_reward: bool,
    /// What the kind asks of the config beyond each section's own ranges.
    pub check: fn(&AgentsConfig) -> Result<(), ConfigError>,
    /// Builds it.
    pub build: BuildFn,
}

/// Every agent kind.
pub const AGENT_KINDS: &[AgentKind] = &[
    crate::mead::MEAD,
    crate::random_explore::RANDOM_EXPLORE,
    crate::ppo_baseline::PPO,
    crate::dreamer_baseline::DREAMER,
    crate::expert_data::EXPERT_DATA,
];

/// The kind called `name`; the error (key `kind`) lists the known ones.
pub fn agent_kind(name: &str) -> Result<&'static AgentKind, ConfigError> {
    AGENT_KINDS.iter().find(|k| k.name == name).ok_or_else(|| {
        let known: Vec<String> = AGENT_KINDS
            .iter()
            .map(|k| format!("{:?} ({})", k.name, k.about))
            .collect();
        ConfigError::new(
            "kind",
            format!("{name:?} is not an agent; known: {}", known.join(", ")),
        )
    })
}

/// The agent `config` names, on Ab-MDPs of one task made by `make` (from a behaviour seed),
/// planning to `goal`, every random stream from `seed`. The config must be valid
/// ([`AgentsConfig::validate`]); the Ab-MDPs are made before the agent, so a task that
/// cannot be built fails with `make`'s own error.
pub fn build_agent<E: From<AgentError>>(
    config: &AgentsConfig,
    goal: &Goal,
    seed: u64,
    make: &mut dyn FnMut(u64) -> Result<Box<dyn AbstractEnv>, E>,
) -> Result<Box<dyn RoundAgent>, E> {
    let kind = agent_kind(&config.agent.kind).map_err(|e| E::from(e.within("agent").into()))?;
    (kind.check)(config).map_err(|e| E::from(e.into()))?;
    let abmdps = (kind.behaviour_seeds)(config, seed)
        .into_iter()
        .map(&mut *make)
        .collect::<Result<Vec<_>, E>>()?;
    Ok((kind.build)(config, abmdps, goal, seed)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_a_distinct_name_and_its_defaults_pass_its_check() {
        let mut names: Vec<&str> = AGENT_KINDS.iter().map(|k| k.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), AGENT_KINDS.len());
        for kind in AGENT_KINDS {
            let mut config = AgentsConfig::default();
            config.agent.kind = kind.name.into();
            config.validate().unwrap();
            assert!(
                !(kind.behaviour_seeds)(&config, 0).is_empty(),
                "{}",
                kind.name
            );
        }
    }
}
