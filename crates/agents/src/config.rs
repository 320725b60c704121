//! [`AgentsConfig`]: every agent's settings, each section owned by the crate whose type it is
//! and checked by that type's own `validate` — the `[agent]`, `[mcts]`, `[dijkstra]`,
//! `[model]`, `[count]`, `[kmeans]`, `[ppo]` and `[expert]` sections of an experiment file.

use mead_abstraction::ConfigError;
use mead_abstraction::config::{check_count, check_number};
use mead_planners::{DijkstraConfig, MctsConfig};
use mead_world_model::AttentionConfig;
use serde::{Deserialize, Serialize};

use crate::{
    CountConfig, DreamerBaselineConfig, ExpertConfig, KMeansConfig, PlannerKind, PpoBaselineConfig,
    agent_kind, learner_kind,
};

/// `[agent]`: which agent runs, its schedule, and what every kind shares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentSection {
    /// The agent: a name of [`AGENT_KINDS`](crate::AGENT_KINDS) ("mead").
    pub kind: String,
    /// Exploration (or training) frames in all, primitive steps (50 000).
    pub total_frames: u64,
    /// Frames between two evaluations (paper: 2500).
    pub frames_per_round: u64,
    /// Evaluation episodes per round; their frames are counted apart (paper: 100).
    pub eval_episodes: usize,
    /// The max-k Ab-MDP's k: a transition ends after k unchanged primitive steps (paper: 8).
    pub k: u32,
    /// The success model of a model-based agent: a name of [`LEARNERS`](crate::LEARNERS)
    /// ("attention", the paper's discriminative model).
    pub model: String,
    /// Weight, in tries, of the model against an evaluation episode's own outcomes
    /// ([`EpisodeMemory`](crate::EpisodeMemory); ours, 2; 0 is the paper's plain replanning).
    pub episode_memory: f64,
    /// The evaluation planner of a model-based agent: a name of
    /// [`PLANNERS`](crate::PLANNERS) ("dijkstra", the paper's).
    pub planner: String,
    /// The reward a learning baseline (PPO, Dreamer) trains on: the environment's, or the
    /// count-based exploration reward alone (the paper's reward-free pre-training); written
    /// out only where it is not the default.
    #[serde(skip_serializing_if = "TrainingReward::is_extrinsic")]
    pub reward: TrainingReward,
}

/// `agent.reward`: what a learning baseline's training steps are rewarded with. Evaluation
/// always counts the environment's own reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainingReward {
    /// The environment's extrinsic reward (the default).
    #[default]
    Extrinsic,
    /// Only the count-based intrinsic reward of the abstract transition taken,
    /// r(X, b) = √(T / (N(X, b) + εT)) with `[mcts] epsilon`'s ε (paper Eq. 4), the counts
    /// shared by the training copies; the environment's reward is never read.
    Count,
}

impl TrainingReward {
    /// Whether it is the environment's reward.
    pub fn is_extrinsic(&self) -> bool {
        *self == Self::Extrinsic
    }
}

impl Default for AgentSection {
    fn default() -> Self {
        Self {
            kind: "mead".into(),
            total_frames: 50_000,
            frames_per_round: 2500,
            eval_episodes: 100,
            k: mead_abstraction::DEFAULT_K,
            model: "attention".into(),
            episode_memory: 2.0,
            planner: "dijkstra".into(),
            reward: TrainingReward::Extrinsic,
        }
    }
}

impl AgentSection {
    /// The most frames a run may ask for.
    pub const MAX_FRAMES: u64 = 100_000_000_000;

    /// Checks every field's range and that the kind and the model exist.
    pub fn validate(&self) -> Result<(), ConfigError> {
        agent_kind(&self.kind)?;
        learner_kind(&self.model)?;
        PlannerKind::parse(&self.planner)?;
        check_count("total_frames", self.total_frames, 1, Self::MAX_FRAMES)?;
        check_count(
            "frames_per_round",
            self.frames_per_round,
            1,
            Self::MAX_FRAMES,
        )?;
        check_count("eval_episodes", self.eval_episodes as u64, 1, 1_000_000)?;
        check_count("k", u64::from(self.k), 1, 100_000)?;
        check_number("episode_memory", self.episode_memory, 0.0, 1e9)
    }
}

/// Every agent's settings; `Default` is the paper's where it gives them (each field's type
/// says which of its values are ours), and what this project measured elsewhere.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentsConfig {
    /// Which agent, its schedule.
    pub agent: AgentSection,
    /// MCTS exploration (MEAD).
    pub mcts: MctsConfig,
    /// Dijkstra evaluation (MEAD).
    pub dijkstra: DijkstraConfig,
    /// The discriminative attention model (`agent.model = "attention"`).
    pub model: AttentionConfig,
    /// The non-parametric count model (`agent.model = "count"`).
    pub count: CountConfig,
    /// NCS's k-means model (`agent.model = "kmeans"`).
    pub kmeans: KMeansConfig,
    /// The PPO baseline (`agent.kind = "ppo"`).
    pub ppo: PpoBaselineConfig,
    /// The Dreamer baseline (`agent.kind = "dreamer"`); written out only where it differs
    /// from the defaults, so configs resolved before it existed read back the same.
    #[serde(skip_serializing_if = "DreamerBaselineConfig::is_default")]
    pub dreamer: DreamerBaselineConfig,
    /// The data-collecting expert (`agent.kind = "expert_data"`).
    pub expert: ExpertConfig,
}

impl AgentsConfig {
    /// The name of every section, as an experiment file spells it (some are written out only
    /// where they differ from the defaults).
    pub const SECTIONS: &'static [&'static str] = &[
        "agent", "mcts", "dijkstra", "model", "count", "kmeans", "ppo", "dreamer", "expert",
    ];

    /// Checks every section with its own `validate`, then what the agent kind asks of them;
    /// the error names the key as the TOML spells it ("mcts.epsilon").
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.agent.validate().map_err(|e| e.within("agent"))?;
        self.mcts.validate().map_err(|e| e.within("mcts"))?;
        self.dijkstra.validate().map_err(|e| e.within("dijkstra"))?;
        self.model.validate().map_err(|e| e.within("model"))?;
        self.count.validate().map_err(|e| e.within("count"))?;
        self.kmeans.validate().map_err(|e| e.within("kmeans"))?;
        self.ppo.validate().map_err(|e| e.within("ppo"))?;
        self.dreamer.validate().map_err(|e| e.within("dreamer"))?;
        self.expert.validate().map_err(|e| e.within("expert"))?;
        let kind = agent_kind(&self.agent.kind)?;
        if !self.agent.reward.is_extrinsic() && !kind.learns_from_reward {
            return Err(ConfigError::new(
                "agent.reward",
                format!(
                    "applies to the agents that learn from a reward (ppo, dreamer), not to {:?}, which explores on its own count reward",
                    kind.name
                ),
            ));
        }
        (kind.check)(self)
    }
}

/// The settings in which two config sections differ, key by key: (key, `theirs`' value,
/// `ours`' value), the values as JSON; empty when they agree. A key only `theirs` has is not
/// listed (every section has the same keys).
pub fn setting_differences(
    ours: &impl Serialize,
    theirs: &impl Serialize,
) -> Vec<(String, String, String)> {
    let (Ok(serde_json::Value::Object(ours)), Ok(serde_json::Value::Object(theirs))) =
        (serde_json::to_value(ours), serde_json::to_value(theirs))
    else {
        return vec![("settings".into(), "?".into(), "?".into())];
    };
    ours.iter()
        .filter(|(key, value)| theirs.get(*key) != Some(value))
        .map(|(key, value)| {
            let other = theirs.get(key).map_or("none".into(), ToString::to_string);
            (key.clone(), other, value.to_string())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_list_names_every_section() {
        let mut config = AgentsConfig::default();
        config.dreamer.num_envs = 2;
        let value = serde_json::to_value(&config).unwrap();
        let mut keys: Vec<&str> = value
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut sections = AgentsConfig::SECTIONS.to_vec();
        keys.sort_unstable();
        sections.sort_unstable();
        assert_eq!(keys, sections);
    }

    #[test]
    fn the_defaults_are_valid_and_errors_name_the_section_and_key() {
        AgentsConfig::default().validate().unwrap();
        let mut c = AgentsConfig::default();
        c.mcts.epsilon = 5.0;
        let err = c.validate().unwrap_err();
        assert_eq!(err.key, "mcts.epsilon");
        assert!(err.reason.contains("(0, 1]"), "{err}");
        let mut c = AgentsConfig::default();
        c.agent.eval_episodes = 0;
        assert_eq!(c.validate().unwrap_err().key, "agent.eval_episodes");
        let mut c = AgentsConfig::default();
        c.agent.kind = "muzero".into();
        let err = c.validate().unwrap_err();
        assert_eq!(err.key, "agent.kind");
        assert!(
            err.reason.contains("mead") && err.reason.contains("ppo"),
            "{err}"
        );
        let mut c = AgentsConfig::default();
        c.ppo.learner.n_minibatches = 7;
        assert_eq!(c.validate().unwrap_err().key, "ppo.learner.n_minibatches");
    }
}
