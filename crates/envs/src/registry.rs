//! The task registry: task ids (`minihack/freeze-wand`, `crafting/2-steps`, ...) with their
//! low-level environment and evaluation goal, and the one builder that turns a task into its
//! Ab-MDP ([`TaskSpec::build`]), whatever the environment family.

use std::fmt;
use std::sync::Arc;

use mead_abstraction::{
    AbMdp, AbMdpError, AbstractEnv, Attribute, BehaviourPolicy, DataPolicy, Goal, Identity, Item,
    Labelled, LearnedBehaviours, LearnedMap, MapLearningEnv, MapPredictor, MapShapeError,
    ObjectMap, Observed, ObservedEnv, PolicyShapeError,
};
use thiserror::Error;

use crate::EnvConfig;
use crate::crafting::{
    CraftingEnv, CraftingMap, CraftingObs, CraftingPolicyInput, CraftingTask, CraftingWorldTask,
    NUM_ACTIONS, TaskFileError, make_world_abmdp,
};
use crate::minihack::behaviours::MiniHackBehaviours;
use crate::minihack::glyphs::{self, AGENT};
use crate::minihack::map::{MiniHackMap, attr};
use crate::minihack::nle::{BridgeError, NleConfig, NleEnv};
use crate::minihack::{LiteEnv, MiniHackEnv, MiniHackMapInput, MiniHackPolicyInput, NleObs, Task};

/// The id of a crafting world of your own: `[env] spawn_file` names its task file.
pub const CUSTOM_CRAFTING: &str = "crafting/custom";

/// The low-level environment of a task.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum EnvKind {
    /// The pure-Rust MiniHack port.
    MiniHackLite(Task),
    /// The real MiniHack through the Python bridge.
    MiniHackReal(Task),
    /// The 2D crafting game on a world read from a task file.
    Crafting(Arc<CraftingWorldTask>),
}

/// One task.
#[derive(Clone, Debug)]
pub struct TaskSpec {
    /// The id, e.g. `minihack/freeze-wand`.
    pub id: String,
    /// The low-level environment.
    pub env: EnvKind,
    /// The goal that evaluation plans to (success itself is the environment's reward).
    pub goal: Goal,
}

/// Where the behaviours' low-level policies come from.
#[derive(Clone, Default)]
pub enum BehaviourSource {
    /// The environment family's scripted behaviours (the default).
    #[default]
    Scripted,
    /// One learned goal-conditioned policy π(s, b) over the family's policy input.
    Learned {
        /// The policy.
        policy: Arc<dyn BehaviourPolicy>,
        /// Take its most probable action (else sample one).
        greedy: bool,
        /// The policy input's crop radius (MiniHack; crafting's input sees the whole map), as
        /// the policy was trained with.
        radius: u32,
    },
}

impl fmt::Debug for BehaviourSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BehaviourSource::Scripted => f.write_str("Scripted"),
            BehaviourSource::Learned { greedy, radius, .. } => f
                .debug_struct("Learned")
                .field("greedy", greedy)
                .field("radius", radius)
                .finish_non_exhaustive(),
        }
    }
}

/// Where the object map M comes from.
#[derive(Clone, Default)]
pub enum MapSource {
    /// The environment family's hand-crafted map (the default).
    #[default]
    HandCrafted,
    /// A trained map network over the family's map input (MiniHack only).
    Learned(Arc<dyn MapPredictor>),
}

impl fmt::Debug for MapSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MapSource::HandCrafted => "HandCrafted",
            MapSource::Learned(_) => "Learned",
        })
    }
}

/// How [`TaskSpec::build`] builds an Ab-MDP.
#[derive(Clone, Debug)]
pub struct TaskOptions {
    /// Seeds the behaviours' random stream.
    pub behaviour_seed: u64,
    /// The max-k Ab-MDP's unchanged-steps limit (paper: 8).
    pub k: u32,
    /// Items one behaviour changes: 1 (the paper's) or 2 (crafting only).
    pub behaviour_items: u8,
    /// The real game's bridge settings.
    pub bridge: NleConfig,
    /// Scripted or learned behaviours.
    pub behaviours: BehaviourSource,
    /// The hand-crafted or a learned object map.
    pub map: MapSource,
}

impl TaskOptions {
    /// Scripted single-item behaviours seeded by `behaviour_seed`, limit `k`, the default
    /// bridge.
    pub fn new(behaviour_seed: u64, k: u32) -> Self {
        Self {
            behaviour_seed,
            k,
            behaviour_items: 1,
            bridge: NleConfig::default(),
            behaviours: BehaviourSource::Scripted,
            map: MapSource::HandCrafted,
        }
    }

    /// The same options with `env`'s behaviour items and bridge settings.
    pub fn with_env(mut self, env: &EnvConfig) -> Self {
        self.behaviour_items = env.behaviour_items;
        self.bridge = env.bridge();
        self
    }

    /// The same options on `behaviours`.
    pub fn with_behaviours(mut self, behaviours: BehaviourSource) -> Self {
        self.behaviours = behaviours;
        self
    }

    /// The same options on `map`.
    pub fn with_map(mut self, map: MapSource) -> Self {
        self.map = map;
        self
    }
}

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
    /// A crafting task file could not be used.
    #[error("crafting task file: {0}")]
    TaskFile(#[from] TaskFileError),
    /// `[env] spawn_file` does not fit the task id.
    #[error("task {id:?}: {why}")]
    SpawnFile {
        /// The task id.
        id: String,
        /// What is wrong.
        why: String,
    },
    /// The task has no behaviours of that many items.
    #[error("task {id:?}: {why}")]
    BehaviourItems {
        /// The task id.
        id: String,
        /// What is wrong.
        why: String,
    },
    /// The task cannot run on learned behaviours.
    #[error("task {id:?} has no learned behaviours: {why}")]
    LearnedBehaviours {
        /// The task id.
        id: String,
        /// Why not.
        why: String,
    },
    /// The learned policy does not fit the task.
    #[error(transparent)]
    Policy(#[from] PolicyShapeError),
    /// The task cannot run on, or label data for, a learned object map.
    #[error("task {id:?} has no learned object map: {why}")]
    LearnedMap {
        /// The task id.
        id: String,
        /// Why not.
        why: String,
    },
    /// The learned map does not fit the task.
    #[error(transparent)]
    MapShape(#[from] MapShapeError),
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

fn crafting(id: String, task: CraftingWorldTask) -> TaskSpec {
    TaskSpec {
        id,
        goal: task.goal(),
        env: EnvKind::Crafting(Arc::new(task)),
    }
}

/// Every registered task, in a fixed order: `minihack/<task>` (the lite port),
/// `minihack-real/<task>` (the real game through the bridge), then `crafting/<task>`.
/// ([`CUSTOM_CRAFTING`] is resolved from a task file by [`resolve`].)
pub fn tasks() -> Vec<TaskSpec> {
    let lite = Task::ALL.into_iter().map(|task| TaskSpec {
        id: format!("minihack/{}", task.slug()),
        env: EnvKind::MiniHackLite(task),
        goal: minihack_goal(task),
    });
    let real = Task::ALL.into_iter().map(|task| TaskSpec {
        id: format!("minihack-real/{}", task.slug()),
        env: EnvKind::MiniHackReal(task),
        goal: minihack_goal(task),
    });
    let crafting = CraftingTask::REGISTERED
        .into_iter()
        .map(|task| crafting(format!("crafting/{}", task.slug()), task.setup().clone()));
    lite.chain(real).chain(crafting).collect()
}

/// The registered task with this id.
pub fn lookup(id: &str) -> Result<TaskSpec, RegistryError> {
    let all = tasks();
    match all.iter().position(|t| t.id == id) {
        Some(i) => Ok(all.into_iter().nth(i).expect("found")),
        None => Err(RegistryError::UnknownTask {
            id: id.to_owned(),
            known: all
                .iter()
                .map(|t| t.id.as_str())
                .chain([CUSTOM_CRAFTING])
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// The task an experiment names: a registered id, or [`CUSTOM_CRAFTING`] with the task file
/// (and recipe file) of `env`.
pub fn resolve(id: &str, env: &EnvConfig) -> Result<TaskSpec, RegistryError> {
    let refuse = |why: &str| RegistryError::SpawnFile {
        id: id.to_owned(),
        why: why.to_owned(),
    };
    match (id == CUSTOM_CRAFTING, &env.spawn_file) {
        (true, Some(path)) => {
            let task = CraftingWorldTask::load(path, env.recipes_file.as_deref())?;
            Ok(crafting(id.to_owned(), task))
        }
        (true, None) => Err(refuse(
            "a world of your own needs `env.spawn_file`, the path of its task file",
        )),
        (false, Some(_)) => Err(refuse(
            "`env.spawn_file` names a world of your own, which runs as task = \"crafting/custom\"",
        )),
        (false, None) if env.recipes_file.is_some() => Err(refuse(
            "`env.recipes_file` applies to task = \"crafting/custom\" only",
        )),
        (false, None) => lookup(id),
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

    /// Whether the task runs the real game.
    pub fn is_real(&self) -> bool {
        matches!(self.env, EnvKind::MiniHackReal(_))
    }

    /// Checks that the task has behaviours of `behaviour_items` items, and learned ones if
    /// `learned`, before anything is built.
    pub fn check(&self, behaviour_items: u8, learned: bool) -> Result<(), RegistryError> {
        let id = self.id.clone();
        if !(1..=2).contains(&behaviour_items) {
            return Err(RegistryError::BehaviourItems {
                id,
                why: format!(
                    "behaviours change 1 or 2 items (paper App. \"Multi-Item Behaviours\"), not {behaviour_items}"
                ),
            });
        }
        let crafting = matches!(self.env, EnvKind::Crafting(_));
        if behaviour_items == 2 && !crafting {
            return Err(RegistryError::BehaviourItems {
                id,
                why: "two-item behaviours are scripted for the crafting tasks only".into(),
            });
        }
        if learned {
            let why = match self.env {
                EnvKind::MiniHackLite(_) => return Ok(()),
                EnvKind::Crafting(_) if behaviour_items == 1 => return Ok(()),
                EnvKind::Crafting(_) => {
                    "learned behaviours change one item (the policy's behaviour input is one item and its new attribute)"
                }
                EnvKind::MiniHackReal(_) => {
                    "behaviours are learned on the MiniHack-lite (minihack/...) and crafting tasks only"
                }
            };
            return Err(RegistryError::LearnedBehaviours {
                id,
                why: why.into(),
            });
        }
        Ok(())
    }

    /// The task as an Ab-MDP: its environment (a real task starts its bridge), its object
    /// map and the behaviours `options` name, seeded from `options.behaviour_seed`.
    pub fn build(&self, options: &TaskOptions) -> Result<Box<dyn AbstractEnv>, RegistryError> {
        let learned = matches!(options.behaviours, BehaviourSource::Learned { .. });
        self.check(options.behaviour_items, learned)?;
        if matches!(options.map, MapSource::Learned(_)) {
            self.check_learned_map()?;
        }
        let (seed, k) = (options.behaviour_seed, options.k);
        let task = match &self.env {
            EnvKind::Crafting(world) => {
                let abstraction = world.abstraction(options.behaviour_items);
                return Ok(match &options.behaviours {
                    BehaviourSource::Scripted => Box::new(make_world_abmdp(
                        world.world.clone(),
                        world.config,
                        &abstraction,
                        seed,
                        k,
                    )?),
                    BehaviourSource::Learned { policy, greedy, .. } => {
                        let (env, map, input) = crafting_observed(world, &abstraction);
                        let behaviours = LearnedBehaviours::new::<CraftingObs>(
                            Arc::clone(policy),
                            Arc::new(input),
                            NUM_ACTIONS,
                            map.attributes().len(),
                            *greedy,
                            seed,
                        )?;
                        Box::new(AbMdp::new(env, map, behaviours, k)?)
                    }
                });
            }
            EnvKind::MiniHackLite(task) | EnvKind::MiniHackReal(task) => *task,
        };
        let env = match self.env {
            EnvKind::MiniHackLite(_) => MiniHackEnv::Lite(Box::new(LiteEnv::new(task))),
            _ => MiniHackEnv::Real(NleEnv::new(task, options.bridge.clone())?),
        };
        let map: Box<dyn ObjectMap<NleObs>> = match &options.map {
            MapSource::HandCrafted => Box::new(MiniHackMap::new(task)),
            MapSource::Learned(predictor) => Box::new(LearnedMap::new::<NleObs>(
                Arc::clone(predictor),
                Arc::new(MiniHackMapInput::new(task)),
                task.actions().len(),
                attr::NAMES.to_vec(),
                Arc::new(|identity: Identity| glyphs::describe(identity.0 as i16)),
            )?),
        };
        Ok(match &options.behaviours {
            BehaviourSource::Scripted => Box::new(AbMdp::new(
                env,
                map,
                MiniHackBehaviours::new(task, seed),
                k,
            )?),
            BehaviourSource::Learned {
                policy,
                greedy,
                radius,
            } => {
                let input = Arc::new(MiniHackPolicyInput::with_radius(task, *radius as i32));
                let attributes = map.attributes().len();
                let behaviours = LearnedBehaviours::new::<NleObs>(
                    Arc::clone(policy),
                    input,
                    task.actions().len(),
                    attributes,
                    *greedy,
                    seed,
                )?;
                Box::new(AbMdp::new(env, map, behaviours, k)?)
            }
        })
    }

    /// Checks that the task can run on a learned object map: the MiniHack tasks (lite or
    /// real) have a map input; crafting has none.
    pub fn check_learned_map(&self) -> Result<(), RegistryError> {
        match self.env {
            EnvKind::Crafting(_) => Err(RegistryError::LearnedMap {
                id: self.id.clone(),
                why: "the crafting game has no map input for one".into(),
            }),
            _ => Ok(()),
        }
    }

    /// Checks that a learned map's training data can be drawn from this task (the
    /// MiniHack-lite tasks), and gives its MiniHack task.
    pub fn map_data_task(&self) -> Result<Task, RegistryError> {
        match self.env {
            EnvKind::MiniHackLite(task) => Ok(task),
            _ => Err(RegistryError::LearnedMap {
                id: self.id.clone(),
                why: "map training data is drawn from the MiniHack-lite tasks (minihack/...) only"
                    .into(),
            }),
        }
    }

    /// The task's lite environment labelled by its hand-crafted map, with its family's map
    /// input and its scripted behaviours (seeded by `behaviour_seed`, run for at most `k`
    /// unchanged steps), collected by `policy`: what a learned map's training data is drawn
    /// from (the MiniHack-lite tasks).
    pub fn map_learning(
        &self,
        policy: DataPolicy,
        k: u32,
        behaviour_seed: u64,
    ) -> Result<Box<dyn MapLearningEnv>, RegistryError> {
        let task = self.map_data_task()?;
        Ok(Box::new(Labelled::new(
            LiteEnv::new(task),
            MiniHackMap::new(task),
            MiniHackBehaviours::new(task, behaviour_seed),
            Arc::new(MiniHackMapInput::new(task)),
            policy,
            k,
        )))
    }

    /// The task's low-level environment seen through its object map, with its family's
    /// policy input (MiniHack's with crop radius `radius`; the crafting map is seen whole):
    /// what behaviours are learned in.
    pub fn observed(&self, radius: u32) -> Result<Box<dyn ObservedEnv>, RegistryError> {
        self.check(1, true)?;
        if let EnvKind::Crafting(world) = &self.env {
            let (env, map, input) = crafting_observed(world, &world.abstraction(1));
            return Ok(Box::new(Observed::new(env, map, Arc::new(input))));
        }
        let task = self.minihack_task().expect("checked: a MiniHack-lite task");
        Ok(Box::new(Observed::new(
            LiteEnv::new(task),
            MiniHackMap::new(task),
            Arc::new(MiniHackPolicyInput::with_radius(task, radius as i32)),
        )))
    }
}

/// A crafting world's game, object map and policy input with `abstraction`'s item set: what
/// learned behaviours act in and learn in.
fn crafting_observed(
    world: &CraftingWorldTask,
    abstraction: &crate::crafting::AbstractionConfig,
) -> (CraftingEnv, CraftingMap, CraftingPolicyInput) {
    (
        CraftingEnv::new(Arc::clone(&world.world), world.config),
        CraftingMap::new(Arc::clone(&world.world), abstraction),
        CraftingPolicyInput::new(&world.world, abstraction),
    )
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
        assert!(matches!(crafting.env, EnvKind::Crafting(_)));
        assert_eq!(crafting.minihack_task(), None);
        assert_eq!(crafting.goal, CraftingTask::ThreeSteps.goal());
    }

    #[test]
    fn one_builder_builds_every_family_and_refuses_what_a_task_lacks() {
        let options = TaskOptions::new(0, 8);
        for id in ["crafting/2-steps", "minihack/freeze-wand"] {
            let mut abmdp = lookup(id).unwrap().build(&options).unwrap();
            abmdp.reset(3).unwrap();
            assert!(!abmdp.candidates().is_empty(), "{id}");
        }
        let two = TaskOptions {
            behaviour_items: 2,
            ..options.clone()
        };
        assert!(lookup("crafting/2-steps").unwrap().build(&two).is_ok());
        let err = lookup("minihack/freeze-wand")
            .unwrap()
            .build(&two)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("crafting tasks only"), "{err}");
        let three = TaskOptions {
            behaviour_items: 3,
            ..options
        };
        let err = lookup("crafting/2-steps")
            .unwrap()
            .build(&three)
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("1 or 2 items") && err.contains("not 3"),
            "{err}"
        );
        assert!(lookup("crafting/2-steps").unwrap().check(1, true).is_ok());
        let err = lookup("crafting/2-steps")
            .unwrap()
            .check(2, true)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("no learned behaviours") && err.contains("one item"),
            "{err}"
        );
        assert!(
            lookup("minihack/freeze-wand")
                .unwrap()
                .check(1, true)
                .is_ok()
        );
        assert!(
            lookup("minihack-real/freeze-wand")
                .unwrap()
                .check(1, true)
                .is_err()
        );
    }

    #[test]
    fn an_unknown_id_is_refused_with_the_known_ids() {
        let err = lookup("minihack/freez-wand").unwrap_err().to_string();
        assert!(err.contains("\"minihack/freez-wand\""), "{err}");
        assert!(err.contains("minihack/freeze-wand"), "{err}");
        assert!(err.contains(CUSTOM_CRAFTING), "{err}");
    }

    #[test]
    fn a_custom_world_needs_its_file_and_only_it_may_name_one() {
        let env = EnvConfig::default();
        let err = resolve(CUSTOM_CRAFTING, &env).unwrap_err().to_string();
        assert!(err.contains("env.spawn_file"), "{err}");
        let with_file = EnvConfig {
            spawn_file: Some("gold.toml".into()),
            ..EnvConfig::default()
        };
        let err = resolve("crafting/2-steps", &with_file)
            .unwrap_err()
            .to_string();
        assert!(err.contains("crafting/custom"), "{err}");
        let err = resolve(CUSTOM_CRAFTING, &with_file)
            .unwrap_err()
            .to_string();
        assert!(err.contains("gold.toml"), "{err}");
        assert!(resolve("crafting/2-steps", &env).is_ok());
    }

    #[test]
    fn zero_k_is_refused() {
        let spec = lookup("minihack/freeze-wand").unwrap();
        assert!(matches!(
            spec.build(&TaskOptions::new(0, 0)),
            Err(RegistryError::AbMdp(AbMdpError::ZeroK))
        ));
    }
}
