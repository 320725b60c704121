//! [`BehavioursConfig`]: where MEAD's behaviours come from, and how they are learned (paper
//! App. "Learning Low Level Policies"); the `[behaviours]` section of an experiment file.

use mead_abstraction::ConfigError;
use mead_abstraction::config::{check_count, check_number, check_probability};
use serde::{Deserialize, Serialize};

use crate::{Activation, PpoConfig};

/// Where the behaviours' low-level policies π_b come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviourKind {
    /// The hand-written policies of each environment family (the default).
    #[default]
    Scripted,
    /// One goal-conditioned policy π(s, b), trained by PPO on the ±1 reward of the abstract
    /// transition before MEAD starts (paper §4.4; [`learn_behaviours`](crate::learn_behaviours)).
    Learned,
}

/// The behaviours' settings; every field but `kind` applies to learned behaviours.
///
/// `Default` is what this project measured behaviour learning with (see the crate docs).
/// Read from TOML or JSON, missing keys take the defaults and unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BehavioursConfig {
    /// Scripted or learned behaviours.
    pub kind: BehaviourKind,
    /// A policy trained by an earlier run (its `behaviour_policy` folder); absent trains one
    /// in the run folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<std::path::PathBuf>,
    /// Primitive steps of behaviour learning, counted apart from MEAD's frames (1.5M).
    pub frames: u64,
    /// Environment copies trained on together (8).
    pub num_envs: usize,
    /// Probability that the attempt after a success proposes a behaviour of the item it
    /// changed, as a plan goes on with it (ours: the paper does not say how it proposes; 0.5).
    pub follow_through: f64,
    /// Share of proposals uniform over the candidates; the rest are weighted by their kind's
    /// success so far (1 is all uniform; 0.2).
    pub uniform_proposals: f64,
    /// The success rate at which a kind counts as possible and is proposed at full weight;
    /// rarer kinds are proposed in proportion (0.05).
    pub possible_rate: f64,
    /// Extra penalty of a failed attempt that ended the low-level episode in an abstract
    /// state where the task's goal holds (0 is the paper's ±1; 1).
    pub ending_penalty: f64,
    /// Share of the behaviour-learning frames trained on the paper's ±1 before the ending
    /// penalty applies (0).
    pub ending_penalty_from: f64,
    /// Radius of the policy input's crop around the hero (MiniHack; 7 sees the whole room).
    pub radius: u32,
    /// An attempt's unchanged-steps limit during behaviour learning (ours); absent, the
    /// agent's k. A longer one lets the policy learn steps that change no item (crafting's
    /// door) on the way to a change; MEAD still acts with its own k.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<u32>,
    /// MEAD's behaviours take the policy's most probable action (true) or sample it (false).
    pub greedy: bool,
    /// The learner (an MLP over the policy input; ReLU, two layers of 128, γ = 1).
    pub ppo: PpoConfig,
}

impl Default for BehavioursConfig {
    fn default() -> Self {
        Self {
            kind: BehaviourKind::Scripted,
            path: None,
            frames: 1_500_000,
            num_envs: 8,
            follow_through: 0.5,
            uniform_proposals: 0.2,
            possible_rate: 0.05,
            ending_penalty: 1.0,
            ending_penalty_from: 0.0,
            radius: 7,
            k: None,
            greedy: false,
            ppo: PpoConfig {
                learning_rate: 5e-4,
                gamma: 1.0,
                hidden_sizes: vec![128, 128],
                activation: Activation::Relu,
                ..PpoConfig::default()
            },
        }
    }
}

impl BehavioursConfig {
    /// The most behaviour-learning frames a config may ask for.
    pub const MAX_FRAMES: u64 = 10_000_000_000;

    /// Checks every field's range; the error names the first offending key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("frames", self.frames, 1, Self::MAX_FRAMES)?;
        check_count("num_envs", self.num_envs as u64, 1, 1024)?;
        check_probability("follow_through", self.follow_through)?;
        check_probability("uniform_proposals", self.uniform_proposals)?;
        if !(self.possible_rate > 0.0 && self.possible_rate <= 1.0) {
            return Err(ConfigError::new(
                "possible_rate",
                format!("must be a number in (0, 1], got {}", self.possible_rate),
            ));
        }
        check_number("ending_penalty", self.ending_penalty, 0.0, 1e6)?;
        check_probability("ending_penalty_from", self.ending_penalty_from)?;
        check_count("radius", u64::from(self.radius), 0, 20)?;
        if let Some(k) = self.k {
            check_count("k", u64::from(k), 1, 10_000)?;
        }
        if self.kind == BehaviourKind::Scripted && self.path.is_some() {
            return Err(ConfigError::new(
                "path",
                "names a learned policy, but `kind` is \"scripted\"",
            ));
        }
        match self.ppo.validate_for(self.num_envs) {
            Ok(()) => Ok(()),
            Err(crate::PpoError::InvalidConfig(e)) => Err(e.within("ppo")),
            Err(e) => Err(ConfigError::new("num_envs", e.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_are_named() {
        BehavioursConfig::default().validate().unwrap();
        let d = BehavioursConfig::default;
        for (config, key) in [
            (BehavioursConfig { frames: 0, ..d() }, "frames"),
            (BehavioursConfig { k: Some(0), ..d() }, "k"),
            (
                BehavioursConfig {
                    possible_rate: 0.0,
                    ..d()
                },
                "possible_rate",
            ),
            (
                BehavioursConfig {
                    ppo: PpoConfig {
                        n_minibatches: 7,
                        ..d().ppo
                    },
                    ..d()
                },
                "ppo.n_minibatches",
            ),
        ] {
            assert_eq!(config.validate().unwrap_err().key, key);
        }
    }
}
