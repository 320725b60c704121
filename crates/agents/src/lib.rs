//! Agents over any Ab-MDP.
//!
//! [`MeadAgent`] is MEAD (paper §3, Algorithm 1): it collects frames exploring with
//! count-based MCTS in its model's imagination ([`ExplorerKind::Mcts`]), records every
//! abstract transition in [`TransitionStats`](mead_abstraction::TransitionStats), refits its
//! success model through a [`Learner`], and evaluates by planning with Dijkstra to the task's
//! goal on fresh episodes, replanning after every abstract step. The same agent with
//! [`CountLearner`] is the non-parametric comparison (Zhang et al. 2018), and with
//! [`ExplorerKind::Random`] the random-exploration ablation.
//!
//! [`PpoAgent`] is the paper's model-free baseline: PPO with a set-attention actor-critic on
//! the Ab-MDP itself ([`AbMdpLearningEnv`]), run in the same rounds and reporting the same
//! [`RoundReport`]; both agents are [`RoundAgent`]s.
//!
//! The agent is generic over the environment, object map and behaviours, so it runs on any
//! task a registry can build; evaluation success is always the environment's own reward.
//!
//! ```
//! use mead_agents::{CountLearner, ExplorerKind, MeadAgent, MeadConfig, PlannerKind};
//! use mead_planners::{DijkstraConfig, MctsConfig};
//!
//! let task = mead_envs::lookup("minihack/levitate-potion")?;
//! let config = MeadConfig {
//!     total_frames: 500,
//!     frames_per_round: 250,
//!     eval_episodes: 2,
//!     explorer: ExplorerKind::Mcts(MctsConfig::default()),
//!     dijkstra: DijkstraConfig::default(),
//!     planner: PlannerKind::Dijkstra,
//!     episode_memory: 2.0,
//! };
//! let mut agent = MeadAgent::new(
//!     task.build(&mead_envs::TaskOptions::new(1, 8))?,
//!     task.build(&mead_envs::TaskOptions::new(2, 8))?,
//!     CountLearner::new(1e-3),
//!     config,
//!     task.goal.clone(),
//!     7,
//! )?;
//! while !agent.finished() {
//!     let report = agent.run_round()?;
//!     assert!(report.metrics.frames <= 500 + 8);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod abmdp_learning_env;
mod baseline_agent;
mod checkpoint;
mod config;
mod dreamer_baseline;
mod error;
mod expert_data;
mod explorer;
mod generative_learner;
mod kinds;
mod kmeans_learner;
mod learner;
mod learners;
mod mead;
mod memory;
mod ppo_baseline;
mod random_explore;
mod rounds;

pub use abmdp_learning_env::{AbMdpLearningEnv, ExplorationCounts};
pub use baseline_agent::{BaselineAgent, BaselineLearner, Schedule, TrainingCopies};
pub use checkpoint::{EnvCall, Logged};
pub use config::{AgentSection, AgentsConfig, TrainingReward, setting_differences};
pub use dreamer_baseline::{DREAMER_DIR, DreamerAgent, DreamerBaselineConfig, DreamerLearner};
pub use error::AgentError;
pub use expert_data::ExpertConfig;
pub use explorer::{Explorer, ExplorerKind};
pub use generative_learner::GenerativeLearner;
pub use kinds::{AGENT_KINDS, AgentKind, BuildFn, agent_kind, build_agent};
pub use kmeans_learner::{KMeansConfig, KMeansLearner};
pub use learner::{FitSummary, Learner, accuracy};
pub use learners::{
    AttentionLearner, CountConfig, CountLearner, LEARNERS, LearnerBuildFn, LearnerKind,
    learner_kind,
};
pub use mead::{
    DynMeadAgent, EvalEpisode, MAX_CONSECUTIVE_INTERRUPTIONS, MODEL_DIR, MeadAgent, MeadConfig,
    PLANNERS, PlannerKind, RoundMetrics, RoundReport, RoundSeconds, STATE_FILE, TraceStep,
};
pub use memory::{Corrected, EpisodeMemory};
pub use ppo_baseline::{PPO_DIR, PpoAgent, PpoAgentConfig, PpoBaselineConfig};
pub use rounds::RoundAgent;
