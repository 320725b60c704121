//! The Abstracted Item-Attribute MDP (Ab-MDP) of GX-Chen, Marino and Fergus (ICLR 2025).
//!
//! An agent sees an [`AbstractState`]: a multiset of [`Item`]s, each an [`Identity`]
//! ("ebony wand") with an [`Attribute`] ("in inventory"). It acts through [`Behaviour`]s, each of
//! which tries to give one item a new attribute. An [`ObjectMap`] turns low-level observations of
//! an [`Env`] into abstract states, a [`Behaviours`] set supplies the candidate behaviours and
//! their low-level policies π_b, and [`AbMdp`] runs a behaviour until an abstract transition:
//! the state changed, or `k` primitive steps passed with no change (paper App. "Abstracted MDP").
//!
//! World models implement [`SuccessModel`] (the probability that a behaviour succeeds from a
//! state) and are fitted to [`TransitionStats`]; planners reach a [`Goal`]. This crate knows
//! nothing of any concrete environment, planner or learning library.
//!
//! ```
//! use mead_abstraction::{AbstractState, Attribute, Behaviour, Goal, Identity, Item, TransitionStats};
//!
//! const IN_WORLD: Attribute = Attribute(0);
//! const IN_INVENTORY: Attribute = Attribute(2);
//! let wand = Identity(2305);
//! let x = AbstractState::new([Item::new(Identity(329), IN_WORLD), Item::new(wand, IN_WORLD)]);
//!
//! // b = (wand, in_inventory); Δ(X, b) swaps that one item.
//! let pick_up = Behaviour::new(Item::new(wand, IN_WORLD), IN_INVENTORY);
//! let next = x.apply(&pick_up).expect("the wand is in X");
//! assert!(pick_up.succeeded(&x, &next));
//! assert!(Goal::item(Item::new(wand, IN_INVENTORY)).is_reached(&next));
//!
//! // ρ(X, b) from counts, smoothed with ε.
//! let mut stats = TransitionStats::new();
//! stats.record(&x, &pick_up, true);
//! assert!(stats.rho(&x, &pick_up, 1e-3) > 0.99);
//! ```

mod abmdp;
mod abstract_env;
mod behaviour;
pub mod config;
pub mod embedding;
mod env;
mod goal;
mod item;
mod learned;
mod learned_map;
mod model;
mod object_map;
mod observed;
mod policy_input;
pub mod rng;
mod state;
mod stats;

pub use abmdp::{AbMdp, AbMdpError, AbstractStep, DEFAULT_K};
pub use abstract_env::AbstractEnv;
pub use behaviour::{
    Behaviour, Change, other_attributes, single_item_behaviours, single_item_behaviours_with,
    two_item_behaviours, two_item_behaviours_with, up_to_two_changes_with,
};
pub use config::ConfigError;
pub use embedding::{
    EmbeddingError, GloveEmbedder, GloveVectors, HashedTextEmbedder, IdentityEmbedder,
};
pub use env::{Env, EnvError, Step};
pub use goal::Goal;
pub use item::{Attribute, Identity, Item};
pub use learned::{BehaviourPolicy, LearnedBehaviours, PolicyShapeError};
pub use learned_map::{
    ABSENT_TOKEN, DataPolicy, Describe, EncodedObs, Labelled, LearnedMap, MapInput, MapInputShape,
    MapLearningEnv, MapPredictor, MapShapeError,
};
pub use model::{Outcome, SuccessModel};
pub use object_map::{AbstractExpert, Behaviours, ObjectMap};
pub use observed::{Observed, ObservedEnv, ObservedStep};
pub use policy_input::PolicyInput;
pub use state::AbstractState;
pub use stats::{Counts, DEFAULT_RHO_EPSILON, Entry, TransitionStats};
