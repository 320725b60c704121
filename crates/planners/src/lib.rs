//! Planners over any success model f(X, b): Dijkstra to a goal (and NCS's greedy one-step
//! planner, [`greedy_to_goal`], for comparison), count-based MCTS exploration, and world-graph
//! extraction (GX-Chen, Marino and Fergus, ICLR 2025, §3.2–3.3).
//!
//! Every planner sees the world only through a [`SuccessModel`] and a [`Candidates`] set: the
//! graph it searches has an edge X → Δ(X, b) for each candidate behaviour b, and the model's
//! f(X, b) is the edge's probability (one batched call per state). [`plan_to_goal`] returns the
//! most probable [`Plan`] to a [`Goal`] (edge weight −log f, the agent executes only the first
//! behaviour and replans); [`Mcts`] picks the behaviour that leads, in the model's imagination,
//! towards the least-visited (X, b) pairs, scored by the [`intrinsic_reward`] over real
//! [`VisitCounts`]; [`extract_world_graph_from`] collects the high-probability edges reachable
//! from some start states for inspection, and [`WorldGraph::to_dot`] writes them as Graphviz
//! DOT, each node labelled with what differs from its start, and says why when it is empty.
//!
//! The defaults of [`DijkstraConfig`] and [`MctsConfig`] are the paper's (App. "Training
//! Details and Hyperparameters"). Everything is deterministic: the only randomness is the
//! ChaCha stream `component_rng(seed, "mcts")`, and exact ties are broken by candidate or
//! discovery order, never by hash order. The crate knows nothing of any environment or
//! learning library.
//!
//! ```
//! use mead_abstraction::{AbstractState, Attribute, Behaviour, Goal, Identity, Item};
//! use mead_abstraction::{SuccessModel, TransitionStats};
//! use mead_planners::{Candidates, DijkstraConfig, Mcts, MctsConfig, SingleItemBehaviours};
//! use mead_planners::{extract_world_graph, extract_world_graph_from, plan_to_goal};
//!
//! const IN_WORLD: Attribute = Attribute(0);
//! const IN_INVENTORY: Attribute = Attribute(2);
//! const USED: Attribute = Attribute(4);
//!
//! /// A toy model: pick-ups succeed 90% of the time, using a held item 80%.
//! struct Wand;
//! impl SuccessModel for Wand {
//!     fn success_probs(&self, _: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
//!         out.clear();
//!         out.extend(bs.iter().map(|b| match (b.item.attribute, b.to) {
//!             (IN_WORLD, IN_INVENTORY) => 0.9,
//!             (IN_INVENTORY, USED) => 0.8,
//!             _ => 0.01,
//!         }));
//!     }
//! }
//!
//! let wand = Identity(2305);
//! let start = AbstractState::new([Item::new(wand, IN_WORLD)]);
//! let candidates = SingleItemBehaviours { num_attributes: 5 };
//!
//! // Evaluation: the most probable way to use the wand, pick up then zap.
//! let goal = Goal::any_with(USED);
//! let plan = plan_to_goal(&Wand, &candidates, &start, &goal, &DijkstraConfig::default()).unwrap();
//! assert_eq!(plan.first_behaviour(), Some(Behaviour::new(Item::new(wand, IN_WORLD), IN_INVENTORY)));
//! assert!((plan.success_prob - 0.72).abs() < 1e-12);
//!
//! // Exploration: a behaviour among the candidates, towards rarely tried pairs.
//! let mut mcts = Mcts::new(MctsConfig::default(), 7);
//! let b = mcts.choose(&Wand, &candidates, &TransitionStats::new(), &start).unwrap();
//! assert!(candidates.candidates(&start).contains(&b));
//!
//! // Inspection: the world graph over edges with f > 0.5.
//! let graph = extract_world_graph(&Wand, &candidates, &start, 0.5, 100);
//! assert_eq!(graph.nodes.len(), 3);
//! let names = ["in_world", "on_hero", "in_inventory", "levitating", "used"];
//! let dot = graph.to_dot(|_| "ebony wand".to_owned(), &names);
//! assert!(dot.contains("ebony wand: in_inventory → used (0.80)"));
//! assert!(dot.contains("+ ebony wand: used"));
//!
//! // An empty graph says what came closest: here the pick-up, at f = 0.9.
//! let strict = extract_world_graph_from(&Wand, &candidates, &[start.clone()], 0.95, 100);
//! assert!(strict.edges.is_empty());
//! let notes = strict.notes(|_| "ebony wand".to_owned(), &names);
//! let closest = "the largest f among them is 0.900, for ebony wand: in_world → in_inventory";
//! assert!(notes[0].contains(closest));
//! ```
//!
//! [`SuccessModel`]: mead_abstraction::SuccessModel
//! [`Goal`]: mead_abstraction::Goal

mod candidates;
mod config;
mod dijkstra;
mod dot;
mod graph;
mod greedy;
mod imagination;
mod mcts;
mod reward;
#[cfg(test)]
mod toy;

pub use candidates::{Candidates, SingleItemBehaviours, TwoItemBehaviours};
pub use config::ConfigError;
pub use dijkstra::{DijkstraConfig, Plan, plan_to_goal};
pub use graph::{
    Edge, StrongestCandidate, WorldGraph, extract_world_graph, extract_world_graph_from,
};
pub use greedy::{goal_progress, greedy_to_goal};
pub use mcts::{Decision, Mcts, MctsConfig, Reason, RootChild};
pub use reward::{VisitCounts, intrinsic_reward, max_intrinsic_reward};
