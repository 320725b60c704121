//! MEAD on an expert's data: the paper's generative-vs-discriminative protocol collects its
//! transitions with a scripted expert plus noise instead of exploring, "to remove the
//! exploration problem" (App. "Generative and Discriminative Modelling"); fit and evaluation
//! are MEAD's.

use mead_abstraction::ConfigError;
use mead_abstraction::config::check_probability;
use serde::{Deserialize, Serialize};

use crate::explorer::ExplorerKind;
use crate::mead::{build_mead, explore_and_eval_seeds};
use crate::{AgentError, AgentKind};

/// `[expert]`: the data-collecting expert of `agent.kind = "expert_data"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExpertConfig {
    /// Probability of a uniformly random candidate behaviour instead of the expert's, at each
    /// abstract step, for coverage (ours: 0.2; the paper adds "a degree of action noise"
    /// without a number).
    pub noise: f64,
}

impl Default for ExpertConfig {
    fn default() -> Self {
        Self { noise: 0.2 }
    }
}

impl ExpertConfig {
    /// Checks that `noise` is a probability.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_probability("noise", self.noise)
    }
}

/// MEAD collecting with the task's scripted abstract expert.
pub(crate) const EXPERT_DATA: AgentKind = AgentKind {
    name: "expert_data",
    about: "MEAD fitted on a noisy scripted expert's transitions (the generative-vs-discriminative protocol), `[expert]`",
    behaviour_seeds: explore_and_eval_seeds,
    learns_from_reward: false,
    check: |_| Ok(()),
    build: |config, abmdps, goal, seed| {
        if abmdps.first().is_some_and(|env| env.expert().is_none()) {
            return Err(AgentError::Config(
                "agent.kind = \"expert_data\" needs a task whose behaviours have a scripted abstract expert (the MiniHack skill tasks)".into(),
            ));
        }
        let explorer = ExplorerKind::Expert {
            noise: config.expert.noise,
        };
        Ok(Box::new(build_mead(config, explorer, abmdps, goal, seed)?))
    },
};

#[cfg(test)]
mod tests {
    use crate::{AgentsConfig, build_agent};
    use mead_envs::TaskOptions;

    fn config() -> AgentsConfig {
        let mut config = AgentsConfig::default();
        config.agent.kind = "expert_data".into();
        config.agent.model = "count".into();
        config.agent.total_frames = 400;
        config.agent.frames_per_round = 400;
        config.agent.eval_episodes = 2;
        config.expert.noise = 0.0;
        config
    }

    type Made = Result<Box<dyn mead_abstraction::AbstractEnv>, Box<dyn std::error::Error>>;

    #[test]
    fn the_data_are_the_experts_choices_and_a_task_without_an_expert_is_refused() {
        let task = mead_envs::lookup("minihack/freeze-horn").unwrap();
        let make = &mut |s| -> Made { Ok(task.build(&TaskOptions::new(s, 8))?) };
        let mut agent = build_agent(&config(), &task.goal, 5, make).unwrap();
        agent.run_round().unwrap();
        let expert = agent.eval_abmdp().expert().unwrap();
        let stats = agent.transition_stats().unwrap();
        assert!(stats.len() > 3);
        for e in stats.entries() {
            if let Some(b) = expert(&e.state) {
                assert_eq!(b, e.behaviour, "from {}", e.state);
            }
        }

        let crafting = mead_envs::tasks()
            .into_iter()
            .find(|t| t.id.starts_with("crafting/"))
            .unwrap();
        let make = &mut |s| -> Made { Ok(crafting.build(&TaskOptions::new(s, 8))?) };
        let err = build_agent(&config(), &crafting.goal, 5, make)
            .err()
            .expect("crafting has no abstract expert");
        assert!(err.to_string().contains("expert_data"), "{err}");
    }
}
