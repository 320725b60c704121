//! Low-level learning for MEAD (GX-Chen, Marino and Fergus, ICLR 2025): proximal policy
//! optimisation over primitive actions, with per-state action masks.
//!
//! [`Ppo`] is the learner: an actor-critic network in burn (Flex CPU backend; an MLP, or a
//! masked set-attention encoder for observations that are padded sets, see [`Network`]) with a categorical
//! policy over the legal actions, trained by clipped-surrogate PPO with GAE(γ, λ), per-minibatch
//! advantage normalisation, an entropy bonus, global gradient-norm clipping and Adam.
//! [`PpoConfig`] holds the hyper-parameters (CleanRL's defaults) and refuses out-of-range
//! values by name. [`Ppo::train`] returns one [`UpdateStats`] per update, and
//! [`Ppo::save`]/[`Ppo::load`] keep a learner in a folder.
//!
//! Environments are learned from through [`VecEnv`]: N copies stepped together, fixed-size
//! `f32` observations, discrete actions with per-copy masks, rewards and terminated/truncated
//! flags, with the autoreset convention described at [`VecEnv`] (an ended
//! copy hands back its last step's reward and flags, its final observation for bootstrapping
//! a truncation, and the next episode's first observation). [`SyncVecEnv`] builds one from N
//! copies of a single [`LearningEnv`], each seeded from its own ChaCha stream of the run seed.
//! The [`probes`] are the standard PPO debugging environments, one per part of the learner.
//!
//! [`Dreamer`] is Dreamer-v3 (Hafner et al., 2023) for the same masked discrete actions, on
//! observations made of item slots (each ending in a presence flag): a set-attention encoder,
//! an RSSM with categorical latents, two-hot symlog reward and critic heads, an actor-critic
//! trained in imagination, sequence replay and [`DreamerConfig`]'s model sizes; see the
//! [`dreamer`] module.
//!
//! Behaviour learning (paper §4.4): [`BehaviourLearningEnv`] turns a low-level environment
//! seen through its object map ([`ObservedEnv`](mead_abstraction::ObservedEnv), of any
//! family) into a [`LearningEnv`] whose episodes are attempts of one proposed behaviour b,
//! rewarded +1 when the abstract transition succeeds and −1 when it fails; the observation is
//! the family's policy input encoding of (s, b). [`learn_behaviours`] runs it from start to
//! end with a [`BehavioursConfig`]. The trained [`Ppo`] is a
//! [`BehaviourPolicy`](mead_abstraction::BehaviourPolicy), which
//! [`LearnedBehaviours`](mead_abstraction::LearnedBehaviours) acts with, so an Ab-MDP (and
//! MEAD) runs on it.
//!
//! ```
//! use mead_low_level::probes::ActionReward;
//! use mead_low_level::{Ppo, PpoConfig, SyncVecEnv};
//!
//! // Probe 4: action 0 pays +1, action 1 pays −1.
//! let mut env = SyncVecEnv::from_fn(4, 7, |_| ActionReward::default());
//! let config = PpoConfig { n_steps: 16, learning_rate: 1e-2, ..PpoConfig::default() };
//! let mut ppo = Ppo::new(config, 1, 2, 42)?;
//! let stats = ppo.train(&mut env, 1024, |s| {
//!     if let Some(r) = s.mean_episode_return { println!("update {}: return {r:.2}", s.update) }
//! })?;
//! assert_eq!(stats.len(), 16);
//!
//! let out = ppo.evaluate(&[0.0], &[true, true])?;
//! assert!(out.probs[0] > 0.9, "π(0) = {}", out.probs[0]);
//! # Ok::<(), mead_low_level::PpoError>(())
//! ```

mod behaviour_config;
mod behaviour_learning;
mod checkpoint;
mod clip;
mod config;
pub mod dreamer;
mod error;
mod gae;
mod init;
mod learn_behaviours;
pub mod map_learning;
mod network;
mod policy;
mod ppo;
pub mod probes;
mod rollout;
mod set_attention;
mod stats;
mod sync_vec_env;
mod update;
mod vec_env;

pub use behaviour_config::{BehaviourKind, BehavioursConfig};
pub use behaviour_learning::{AttemptTally, BehaviourLearningEnv, FAILURE_REWARD, SUCCESS_REWARD};
pub use checkpoint::{PPO_FILE, PPO_WEIGHTS_FILE};
pub use config::{Activation, Network, PpoConfig, SetAttentionConfig};
pub use dreamer::{
    ACTOR_FILE, ActMode, CRITIC_FILE, DREAMER_FILE, Dreamer, DreamerConfig, DreamerError,
    DreamerSession, DreamerSize, Filter, TrainStats, TrainStep, WORLD_MODEL_FILE,
};
pub use error::PpoError;
pub use learn_behaviours::{BehaviourCurveRow, LearnedPolicy, learn_behaviours};
pub use map_learning::{
    LearnedObjectMap, MapAccuracy, MapConfig, MapKind, MapLearningError, collect_map_data,
};
pub use policy::PolicyOutput;
pub use ppo::{Ppo, TrainingSession};
pub use stats::UpdateStats;
pub use sync_vec_env::SyncVecEnv;
pub use vec_env::{LearningEnv, Outcome, VecEnv, VecStep};
