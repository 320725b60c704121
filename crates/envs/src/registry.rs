//! The task registry: task ids (`minihack/freeze-wand`, `crafting/2-steps`, ...) with their
//! low-level environment, their abstraction and their evaluation goal.

use mead_abstraction::{AbMdp, AbMdpError, Attribute, Goal, Identity, Item};
use thiserror::Error;

use crate::crafting::{CraftingAbMdp, CraftingTask};
use crate::minihack::behaviours::MiniHackBehaviours;
use crate::minihack::glyphs::AGENT;
use crate::minihack::map::{MiniHackMap, attr};
use crate::minihack::nle::{BridgeError, NleConfig, NleEnv};
use crate::minihack::{LiteEnv, MiniHackEnv, Task};

/// The low-level environment of a registered task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EnvKind {
    /// The pure-Rust MiniHack port.
    MiniHackLite(Task),
    /// The real MiniHack through the Python bridge.
    MiniHackReal(Task),
    /// The 2D crafting game.
    Crafting(CraftingTask),
}

/// The abstraction (object map M and behaviours π_b) of a registered task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AbstractionKind {
    /// The hand-crafted MiniHack map and the scripted behaviours.
    MiniHackScripted,
    /// The crafting item set and attributes (spec §10) and the scripted behaviours (§11).
    CraftingScripted,
}

/// One registered task.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskSpec {
    /// The id, e.g. `minihack/freeze-wand`.
    pub id: String,
    /// The low-level environment.
    pub env: EnvKind,
    /// The abstraction.
    pub abstraction: AbstractionKind,
    /// The goal that evaluation plans to (success itself is the environment's reward).
    pub goal: Goal,
}

/// A MiniHack task (lite or real) wrapped as an Ab-MDP with the hand-crafted abstraction.
pub type MiniHackAbMdp = AbMdp<MiniHackEnv, MiniHackMap, MiniHackBehaviours>;

/// Why the registry refused.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RegistryError {
    /// No task has this id.
    #[error("unknown task id {id:?}; the known ids are: {known}")]
    UnknownTask {
        /// The refused id.
        id: String,
        /// The known ids, comma-separated.
        known: String,
    },
    /// Building the Ab-MDP failed.
    #[error(transparent)]
    AbMdp(#[from] AbMdpError),
    /// The real game could not be started.
    #[error("starting the real MiniHack: {0}")]
    Bridge(#[from] BridgeError),
    /// The task is not of the family the call builds.
    #[error("task {id:?} is not a {family} task")]
    WrongFamily {
        /// The task id.
        id: String,
        /// The family the call builds.
        family: &'static str,
    },
    /// Behaviours may change one or two items, nothing else.
    #[error(
        "task {id:?}: behaviours change 1 or 2 items (paper App. \"Multi-Item Behaviours\"), not {items}"
    )]
    BehaviourItems {
        /// The task id.
        id: String,
        /// The refused number of items.
        items: u8,
    },
}

fn agent(attribute: Attribute) -> Goal {
    Goal::item(Item::new(Identity(AGENT as u32), attribute))
}

fn minihack_goal(task: Task) -> Goal {
    let levitating = agent(attr::LEVITATING);
    let used = Goal::any_with(attr::USED);
    match task {
        Task::LevitateBoots | Task::LevitatePotion | Task::LevitateRing => levitating,
        Task::FreezeHorn | Task::FreezeWand | Task::FreezeRandom => used,
        Task::Sandbox => Goal::Any(vec![levitating, used]),
        Task::LevitateFreeze => Goal::All(vec![levitating, used]),
    }
}

/// Every registered task, in a fixed order: `minihack/<task>` (the lite port),
/// `minihack-real/<task>` (the real game through the bridge), then `crafting/<task>`.
pub fn tasks() -> Vec<TaskSpec> {
    let lite = Task::ALL.into_iter().map(|task| TaskSpec {
        id: format!("minihack/{}", task.slug()),
        env: EnvKind::MiniHackLite(task),
        abstraction: AbstractionKind::MiniHackScripted,
        goal: minihack_goal(task),
    });
    let real = Task::ALL.into_iter().map(|task| TaskSpec {
        id: format!("minihack-real/{}", task.slug()),
        env: EnvKind::MiniHackReal(task),
        abstraction: AbstractionKind::MiniHackScripted,
        goal: minihack_goal(task),
    });
    let crafting = CraftingTask::REGISTERED.into_iter().map(|task| TaskSpec {
        id: format!("crafting/{}", task.slug()),
        env: EnvKind::Crafting(task),
        abstraction: AbstractionKind::CraftingScripted,
        goal: task.goal(),
    });
    lite.chain(real).chain(crafting).collect()
}

/// The task with this id.
pub fn lookup(id: &str) -> Result<TaskSpec, RegistryError> {
    let all = tasks();
    match all.iter().position(|t| t.id == id) {
        Some(i) => Ok(all.into_iter().nth(i).expect("found")),
        None => Err(RegistryError::UnknownTask {
            id: id.to_owned(),
            known: all
                .iter()
                .map(|t| t.id.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

impl TaskSpec {
    /// The MiniHack task behind this spec (`None` for another family).
    pub fn minihack_task(&self) -> Option<Task> {
        match self.env {
            EnvKind::MiniHackLite(task) | EnvKind::MiniHackReal(task) => Some(task),
            EnvKind::Crafting(_) => None,
        }
    }

    /// The crafting task behind this spec (`None` for another family).
    pub fn crafting_task(&self) -> Option<CraftingTask> {
        match self.env {
            EnvKind::Crafting(task) => Some(task),
            _ => None,
        }
    }

    /// Whether the task runs the real game.
    pub fn is_real(&self) -> bool {
        matches!(self.env, EnvKind::MiniHackReal(_))
    }

    /// The task as an Ab-MDP: the environment, the object map, and the behaviours with their
    /// random stream seeded from `behaviour_seed`; `k` is the unchanged-steps limit. A real
    /// task starts its bridge with the default [`NleConfig`].
    pub fn make_abmdp(&self, behaviour_seed: u64, k: u32) -> Result<MiniHackAbMdp, RegistryError> {
        self.make_abmdp_with(behaviour_seed, k, &NleConfig::default())
    }

    /// As [`make_abmdp`](Self::make_abmdp), with the bridge settings of a real task.
    pub fn make_abmdp_with(
        &self,
        behaviour_seed: u64,
        k: u32,
        bridge: &NleConfig,
    ) -> Result<MiniHackAbMdp, RegistryError> {
        let (env, map) = self.make_minihack_parts(bridge)?;
        let task = self.minihack_task().expect("the parts were built");
        Ok(AbMdp::new(
            env,
            map,
            MiniHackBehaviours::new(task, behaviour_seed),
            k,
        )?)
    }

    /// A MiniHack task's low-level environment and object map, for behaviours of the
    /// caller's choosing (learned ones, say); a real task starts its bridge with `bridge`.
    pub fn make_minihack_parts(
        &self,
        bridge: &NleConfig,
    ) -> Result<(MiniHackEnv, MiniHackMap), RegistryError> {
        let task = self
            .minihack_task()
            .ok_or_else(|| RegistryError::WrongFamily {
                id: self.id.clone(),
                family: "MiniHack",
            })?;
        let env = match self.env {
            EnvKind::MiniHackLite(_) => MiniHackEnv::Lite(Box::new(LiteEnv::new(task))),
            _ => MiniHackEnv::Real(NleEnv::new(task, bridge.clone())?),
        };
        Ok((env, MiniHackMap::new(task)))
    }

    /// A crafting task as an Ab-MDP (spec §10–§11), the behaviours' random stream seeded from
    /// `behaviour_seed`; `k` is the unchanged-steps limit, and each behaviour changes
    /// `behaviour_items` items (1, the paper's default, or 2: App. "Multi-Item Behaviours").
    pub fn make_crafting_abmdp(
        &self,
        behaviour_seed: u64,
        k: u32,
        behaviour_items: u8,
    ) -> Result<CraftingAbMdp, RegistryError> {
        let task = self
            .crafting_task()
            .ok_or_else(|| RegistryError::WrongFamily {
                id: self.id.clone(),
                family: "crafting",
            })?;
        if !(1..=2).contains(&behaviour_items) {
            return Err(RegistryError::BehaviourItems {
                id: self.id.clone(),
                items: behaviour_items,
            });
        }
        Ok(crate::crafting::make_world_abmdp(
            task.world(),
            task.config(),
            &task.abstraction(behaviour_items),
            behaviour_seed,
            k,
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_task_is_registered_by_slug() {
        let ids: Vec<String> = tasks().into_iter().map(|t| t.id).collect();
        assert_eq!(ids.len(), 20);
        assert!(ids.contains(&"crafting/stairs-and-door".to_owned()));
        assert!(ids.contains(&"minihack-real/freeze-wand".to_owned()));
        assert!(ids.contains(&"minihack/freeze-wand".to_owned()));
        assert_eq!(
            lookup("minihack/sandbox").unwrap().minihack_task(),
            Some(Task::Sandbox)
        );
        let crafting = lookup("crafting/3-steps").unwrap();
        assert_eq!(crafting.crafting_task(), Some(CraftingTask::ThreeSteps));
        assert_eq!(crafting.minihack_task(), None);
    }

    #[test]
    fn a_task_builds_only_as_its_own_family() {
        let crafting = lookup("crafting/2-steps").unwrap();
        let err = crafting.make_abmdp(0, 8).unwrap_err().to_string();
        assert!(
            err.contains("\"crafting/2-steps\" is not a MiniHack task"),
            "{err}"
        );
        assert!(crafting.make_crafting_abmdp(0, 8, 1).is_ok());
        assert!(crafting.make_crafting_abmdp(0, 8, 2).is_ok());
        let err = crafting
            .make_crafting_abmdp(0, 8, 3)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("1 or 2 items") && err.contains("not 3"),
            "{err}"
        );
        let minihack = lookup("minihack/freeze-wand").unwrap();
        assert!(matches!(
            minihack.make_crafting_abmdp(0, 8, 1),
            Err(RegistryError::WrongFamily { .. })
        ));
    }

    #[test]
    fn an_unknown_id_is_refused_with_the_known_ids() {
        let err = lookup("minihack/freez-wand").unwrap_err().to_string();
        assert!(err.contains("\"minihack/freez-wand\""), "{err}");
        assert!(err.contains("minihack/freeze-wand"), "{err}");
    }

    #[test]
    fn zero_k_is_refused() {
        let spec = lookup("minihack/freeze-wand").unwrap();
        assert!(matches!(
            spec.make_abmdp(0, 0),
            Err(RegistryError::AbMdp(AbMdpError::ZeroK))
        ));
    }
}
