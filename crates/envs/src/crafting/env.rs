//! The gymnasium-style crafting environment: reset, step, reward and the time limit
//! (`docs/crafting.md`, "A step: goal, reward, time limit").

use std::sync::Arc;

use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{Env, EnvError, Step};
use serde::{Deserialize, Serialize};

use super::game::{Action, CraftingObs};
use super::spawn::{self, Scenario, ScenarioError};
use super::world::World;

/// The name of the environment's random stream: `component_rng(seed, STREAM)`.
pub const STREAM: &str = "crafting-env";

/// The number of primitive actions.
pub const NUM_ACTIONS: usize = 8;

/// The AYH gym time limit (MEAD gives none: `docs/crafting.md`, "Episode length").
pub const MAX_STEPS: u32 = 100;

/// The AYH gym success reward (MEAD gives none: `docs/crafting.md`, "Success reward 5").
pub const SUCCESS_REWARD: f64 = 5.0;

/// Settings of the low-level game.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CraftingConfig {
    /// The episode is truncated after this many steps (default 100).
    pub max_steps: u32,
    /// The reward of the step that reaches the goal (default 5.0).
    pub success_reward: f64,
    /// Fonts hold one use and vanish when emptied (default `false`: infinite, as in the
    /// original code; `docs/crafting.md`, "Fonts are infinite").
    pub deplete_fonts: bool,
    /// Every font vanishes at the episode's first successful craft, so no more resources
    /// can be mined once crafting has started (paper App. "Analysis of Assumptions", the
    /// adversarial stairs-and-door task; default `false`).
    pub close_fonts_on_craft: bool,
}

impl Default for CraftingConfig {
    fn default() -> Self {
        Self {
            max_steps: MAX_STEPS,
            success_reward: SUCCESS_REWARD,
            deplete_fonts: false,
            close_fonts_on_craft: false,
        }
    }
}

impl CraftingConfig {
    /// A font's capacity at spawn: the spawn count (1) when fonts deplete, else infinite.
    fn font_uses(&self) -> Option<u32> {
        self.deplete_fonts.then_some(1)
    }
}

/// The per-step info (AYH's `{'episode': {'l', 'r'}}`, plus the success flag).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CraftingInfo {
    /// Steps taken in the episode so far.
    pub steps: u32,
    /// The goal has been reached.
    pub success: bool,
    /// The sum of rewards so far.
    pub episode_return: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    Fresh,
    Running,
    Over,
}

/// The 2D crafting game as an [`Env`]; see the [module docs](super).
#[derive(Clone, Debug)]
pub struct CraftingEnv {
    config: CraftingConfig,
    obs: CraftingObs,
    rng: ComponentRng,
    status: Status,
    episode_return: f64,
}

impl CraftingEnv {
    /// The game of `world` with `config`; call [`Env::reset`] before stepping.
    pub fn new(world: Arc<World>, config: CraftingConfig) -> Self {
        let mut obs = CraftingObs::blank(world);
        obs.set_close_fonts_on_craft(config.close_fonts_on_craft);
        Self {
            config,
            obs,
            rng: component_rng(0, STREAM),
            status: Status::Fresh,
            episode_return: 0.0,
        }
    }

    /// Starts an episode from an explicit layout instead of a random one.
    pub fn reset_to(&mut self, scenario: &Scenario) -> Result<&CraftingObs, ScenarioError> {
        scenario.load(&mut self.obs, self.config.font_uses())?;
        self.status = Status::Running;
        self.episode_return = 0.0;
        Ok(&self.obs)
    }

    /// The world.
    pub fn world(&self) -> &Arc<World> {
        self.obs.world()
    }

    /// The settings.
    pub fn config(&self) -> &CraftingConfig {
        &self.config
    }

    /// Steps taken in the current episode.
    pub fn steps(&self) -> u32 {
        self.obs.steps()
    }

    fn info(&self) -> CraftingInfo {
        CraftingInfo {
            steps: self.obs.steps(),
            success: self.obs.is_finished(),
            episode_return: self.episode_return,
        }
    }
}

impl Env for CraftingEnv {
    type Obs = CraftingObs;
    type Info = CraftingInfo;

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    fn reset(&mut self, seed: u64) -> Result<(&CraftingObs, CraftingInfo), EnvError> {
        self.rng = component_rng(seed, STREAM);
        spawn::sample(&mut self.obs, &mut self.rng, self.config.font_uses());
        self.status = Status::Running;
        self.episode_return = 0.0;
        let info = self.info();
        Ok((&self.obs, info))
    }

    fn step(&mut self, action: usize) -> Result<Step<'_, CraftingObs, CraftingInfo>, EnvError> {
        match self.status {
            Status::Fresh => return Err(EnvError::NotReset),
            Status::Over => {
                return Err(EnvError::EpisodeFinished {
                    steps: self.obs.steps(),
                });
            }
            Status::Running => {}
        }
        let Some(a) = Action::from_index(action) else {
            return Err(EnvError::ActionOutOfRange {
                action,
                num_actions: NUM_ACTIONS,
            });
        };
        self.obs.apply(a);
        let terminated = self.obs.is_finished();
        let truncated = !terminated && self.obs.steps() >= self.config.max_steps;
        let reward = if terminated {
            self.config.success_reward
        } else {
            0.0
        };
        self.episode_return += reward;
        if terminated || truncated {
            self.status = Status::Over;
        }
        let info = self.info();
        Ok(Step {
            obs: &self.obs,
            reward,
            terminated,
            truncated,
            info,
        })
    }

    fn observation(&self) -> &CraftingObs {
        &self.obs
    }
}
