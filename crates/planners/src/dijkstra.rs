//! Planning for a goal (paper §3.3): Dijkstra over the model's graph, edge weight −log f.

use std::cmp::{Ordering, Reverse};
use std::collections::HashMap;

use mead_abstraction::{AbstractState, Behaviour, Goal, Outcome, SuccessModel};
use priority_queue::PriorityQueue;

use crate::Candidates;
use mead_abstraction::config::{check_count, check_probability};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// Settings of [`plan_to_goal`]; `Default` is the paper's "Eval Planning" block (App.
/// "Training Details and Hyperparameters"). Read from TOML or JSON, missing keys take the
/// defaults and unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DijkstraConfig {
    /// "Dijkstra low probability cut-off": edges with f(X, b) < `min_prob` are pruned (an edge
    /// with exactly `min_prob` is kept). Paper: 0.1.
    pub min_prob: f64,
    /// "Dijkstra max iters": at most this many nodes are popped from the queue (each pop is one
    /// expansion, the pop that finds the goal included). Paper: 100.
    pub max_expansions: usize,
}

impl Default for DijkstraConfig {
    fn default() -> Self {
        Self {
            min_prob: 0.1,
            max_expansions: 100,
        }
    }
}

impl DijkstraConfig {
    /// The most expansions per plan a config may ask for.
    pub const MAX_EXPANSIONS: usize = 10_000_000;

    /// `Ok` when `min_prob` is in [0, 1] and `max_expansions` in 1 to
    /// [`MAX_EXPANSIONS`](Self::MAX_EXPANSIONS).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_probability("min_prob", self.min_prob)?;
        check_count(
            "max_expansions",
            self.max_expansions as u64,
            1,
            Self::MAX_EXPANSIONS as u64,
        )
    }
}

/// A behaviour sequence from a start state to a goal state, with the states the model expects.
///
/// The agent replans after every abstract step (the outcome may differ from the model's
/// expectation, paper App. "Robustness through re-planning"), so it only ever executes
/// [`Plan::first_behaviour`]; the rest of the plan is for inspection.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// b_0 … b_{n−1}; empty when the start already satisfies the goal.
    pub behaviours: Vec<Behaviour>,
    /// X_0 (the start) … X_n (a goal state), with X_{i+1} the model's outcome of b_i from X_i
    /// (Δ(X_i, b_i) for a discriminative model): n + 1 states.
    pub states: Vec<AbstractState>,
    /// The product of the steps' probabilities (Π f(X_i, b_i) for a discriminative model): the
    /// model's probability that every step goes as planned (1 for an empty plan).
    pub success_prob: f64,
}

impl Plan {
    /// The empty plan of a start that already satisfies the goal.
    pub fn reached(start: &AbstractState) -> Self {
        Self {
            behaviours: Vec::new(),
            states: vec![start.clone()],
            success_prob: 1.0,
        }
    }

    /// The behaviour to execute now, `None` when the start already satisfies the goal.
    pub fn first_behaviour(&self) -> Option<Behaviour> {
        self.behaviours.first().copied()
    }

    /// The number of behaviours n.
    pub fn len(&self) -> usize {
        self.behaviours.len()
    }

    /// Whether the plan has no behaviour (the start satisfies the goal).
    pub fn is_empty(&self) -> bool {
        self.behaviours.is_empty()
    }
}

/// The most probable behaviour sequence from `start` to a state satisfying `goal`, by Dijkstra's
/// algorithm on the graph with edges X → Δ(X, b) weighted d = −log f(X, b) (paper Eq. 5).
///
/// Returns `None` when no goal state is reachable over edges with f ≥ `config.min_prob`
/// within `config.max_expansions` pops. A start that already satisfies the goal gives the empty
/// plan with probability 1, whatever the budget.
///
/// Details, so that the result is reproducible and matches the paper:
/// - the goal test is made when a node is popped (so the returned path is the most probable
///   one), and every pop counts against `max_expansions`;
/// - all candidates of a state are scored with *one* [`SuccessModel::outcomes`] call, made
///   when the state is expanded; each state is expanded at most once;
/// - the edges are the model's outcomes: Δ(X, b) with f(X, b) for a discriminative model, the
///   modal next state for a generative one; a behaviour whose item is not in X, or whose
///   outcome is X itself, adds no edge; probabilities above 1 are read as 1 (weights stay
///   non-negative), and NaN is pruned;
/// - ties in cost are broken by discovery order (the queue key is (cost, discovery index)), and
///   a node keeps its first parent unless a strictly cheaper one is found.
pub fn plan_to_goal(
    model: &impl SuccessModel,
    candidates: &impl Candidates,
    start: &AbstractState,
    goal: &Goal,
    config: &DijkstraConfig,
) -> Option<Plan> {
    if goal.is_reached(start) {
        return Some(Plan::reached(start));
    }
    let mut nodes = vec![Node {
        state: start.clone(),
        cost: 0.0,
        parent: None,
        settled: false,
    }];
    // Lookup only: nothing iterates this map, so its order never reaches the result.
    let mut index: HashMap<AbstractState, usize> = HashMap::from([(start.clone(), 0)]);
    let mut queue: PriorityQueue<usize, Reverse<(Cost, usize)>> = PriorityQueue::new();
    queue.push(0, Reverse((Cost(0.0), 0)));
    let mut outcomes = Vec::new();

    for _ in 0..config.max_expansions {
        let Some((at, _)) = queue.pop() else { break };
        nodes[at].settled = true;
        if goal.is_reached(&nodes[at].state) {
            return Some(reconstruct(&nodes, at));
        }
        let state = nodes[at].state.clone();
        let behaviours = candidates.candidates(&state);
        model.outcomes(&state, &behaviours, config.min_prob, &mut outcomes);
        let kept = behaviours.iter().zip(outcomes.drain(..));
        for (behaviour, outcome) in kept {
            let Some(Outcome { next, prob }) = outcome else {
                continue;
            };
            let prob = prob.min(1.0);
            let cost = nodes[at].cost - prob.ln();
            let parent = Some(Parent {
                node: at,
                behaviour: *behaviour,
                prob,
            });
            match index.get(&next) {
                None => {
                    let id = nodes.len();
                    index.insert(next.clone(), id);
                    nodes.push(Node {
                        state: next,
                        cost,
                        parent,
                        settled: false,
                    });
                    queue.push(id, Reverse((Cost(cost), id)));
                }
                Some(&id) if !nodes[id].settled && cost < nodes[id].cost => {
                    nodes[id].cost = cost;
                    nodes[id].parent = parent;
                    queue.change_priority(&id, Reverse((Cost(cost), id)));
                }
                Some(_) => {}
            }
        }
    }
    None
}

/// One discovered state of the search.
struct Node {
    state: AbstractState,
    /// The best known −log probability from the start.
    cost: f64,
    parent: Option<Parent>,
    /// Popped: its cost is final.
    settled: bool,
}

/// The edge a node was reached by.
struct Parent {
    node: usize,
    behaviour: Behaviour,
    prob: f64,
}

/// The path from the start to `at`, read back through the parents.
fn reconstruct(nodes: &[Node], mut at: usize) -> Plan {
    let mut behaviours = Vec::new();
    let mut states = vec![nodes[at].state.clone()];
    let mut success_prob = 1.0;
    while let Some(parent) = &nodes[at].parent {
        behaviours.push(parent.behaviour);
        success_prob *= parent.prob;
        at = parent.node;
        states.push(nodes[at].state.clone());
    }
    behaviours.reverse();
    states.reverse();
    Plan {
        behaviours,
        states,
        success_prob,
    }
}

/// A path cost, totally ordered (costs are never NaN: pruned probabilities never get here).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cost(f64);

impl Eq for Cost {}

impl PartialOrd for Cost {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cost {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SingleItemBehaviours;
    use crate::toy::{
        ATTRIBUTES, CASES, Cases, CountingModel, MapModel, TableModel, behaviour, item,
        num_behaviours, num_states, state,
    };
    use mead_abstraction::Attribute;

    const ALL: SingleItemBehaviours = SingleItemBehaviours {
        num_attributes: ATTRIBUTES,
    };

    fn config(min_prob: f64, max_expansions: usize) -> DijkstraConfig {
        DijkstraConfig {
            min_prob,
            max_expansions,
        }
    }

    #[test]
    fn defaults_are_the_paper_values() {
        assert_eq!(DijkstraConfig::default(), config(0.1, 100));
        assert!(DijkstraConfig::default().validate().is_ok());
        assert_eq!(config(1.1, 100).validate().unwrap_err().key, "min_prob");
        assert_eq!(config(0.1, 0).validate().unwrap_err().key, "max_expansions");
    }

    #[test]
    fn a_start_that_satisfies_the_goal_gives_the_empty_plan() {
        let x = state(&[1, 0]);
        let goal = Goal::item(item(0, 1));
        let plan = plan_to_goal(&MapModel::default(), &ALL, &x, &goal, &config(0.1, 0)).unwrap();
        assert!(plan.is_empty());
        assert_eq!(plan.first_behaviour(), None);
        assert_eq!(plan.states, [x]);
        assert_eq!(plan.success_prob, 1.0);
    }

    #[test]
    fn a_reliable_two_step_path_beats_a_risky_shortcut() {
        let x0 = state(&[0]);
        let x1 = state(&[1]);
        // 0 → 2 directly at 0.5, or 0 → 1 → 2 at 0.9 · 0.9 = 0.81.
        let model = MapModel::default()
            .with(&x0, behaviour(0, 0, 2), 0.5)
            .with(&x0, behaviour(0, 0, 1), 0.9)
            .with(&x1, behaviour(0, 1, 2), 0.9);
        let plan = plan_to_goal(
            &model,
            &ALL,
            &x0,
            &Goal::item(item(0, 2)),
            &DijkstraConfig::default(),
        )
        .unwrap();
        assert_eq!(plan.behaviours, [behaviour(0, 0, 1), behaviour(0, 1, 2)]);
        assert_eq!(plan.states, [x0, x1, state(&[2])]);
        assert!((plan.success_prob - 0.81).abs() < 1e-12);
        assert_eq!(plan.first_behaviour(), Some(behaviour(0, 0, 1)));
    }

    #[test]
    fn edges_below_the_cut_off_are_pruned_and_an_edge_at_it_is_kept() {
        let x0 = state(&[0]);
        let goal = Goal::item(item(0, 1));
        let below = MapModel::default().with(&x0, behaviour(0, 0, 1), 0.099);
        assert!(plan_to_goal(&below, &ALL, &x0, &goal, &DijkstraConfig::default()).is_none());
        let at = MapModel::default().with(&x0, behaviour(0, 0, 1), 0.1);
        let plan = plan_to_goal(&at, &ALL, &x0, &goal, &DijkstraConfig::default()).unwrap();
        assert_eq!(plan.success_prob, 0.1);
        // A zero cut-off still refuses impossible (f = 0) edges.
        let zero = MapModel::default();
        assert!(plan_to_goal(&zero, &ALL, &x0, &goal, &config(0.0, 100)).is_none());
    }

    #[test]
    fn the_expansion_limit_counts_every_pop_including_the_goal() {
        // A chain 0 → 1 → … → 5 (identity i goes 0 → 1 at step i); the goal is popped sixth.
        let mut model = MapModel::default();
        let mut attrs = [0u8; 5];
        for i in 0..5 {
            model = model.with(&state(&attrs), behaviour(i as u32, 0, 1), 0.9);
            attrs[i] = 1;
        }
        let goal = Goal::item(item(4, 1));
        let start = state(&[0; 5]);
        assert!(plan_to_goal(&model, &ALL, &start, &goal, &config(0.1, 5)).is_none());
        let plan = plan_to_goal(&model, &ALL, &start, &goal, &config(0.1, 6)).unwrap();
        assert_eq!(plan.len(), 5);
    }

    #[test]
    fn every_expanded_state_is_scored_in_one_batched_call() {
        let model = CountingModel::new(TableModel {
            table: vec![0.5; num_states(2) * num_behaviours(2)],
            n_items: 2,
        });
        // Unreachable goal: the whole 9-state space is expanded.
        let goal = Goal::any_with(Attribute(7));
        assert!(plan_to_goal(&model, &ALL, &state(&[0, 0]), &goal, &config(0.1, 1000)).is_none());
        assert_eq!(model.calls.get(), 9);
        assert!(model.per_state.borrow().values().all(|&n| n == 1));
    }

    #[test]
    fn equal_probability_paths_are_broken_by_candidate_order() {
        // Two routes to {(0,1), (1,1)} with probability 0.81 each; identity 0 comes first.
        let model = MapModel::default()
            .with(&state(&[0, 0]), behaviour(0, 0, 1), 0.9)
            .with(&state(&[0, 0]), behaviour(1, 0, 1), 0.9)
            .with(&state(&[1, 0]), behaviour(1, 0, 1), 0.9)
            .with(&state(&[0, 1]), behaviour(0, 0, 1), 0.9);
        let goal = Goal::All(vec![Goal::item(item(0, 1)), Goal::item(item(1, 1))]);
        for _ in 0..3 {
            let plan = plan_to_goal(
                &model,
                &ALL,
                &state(&[0, 0]),
                &goal,
                &DijkstraConfig::default(),
            )
            .unwrap();
            assert_eq!(plan.behaviours, [behaviour(0, 0, 1), behaviour(1, 0, 1)]);
        }
    }

    /// The best product of probabilities over *every* behaviour sequence of at most `depth`
    /// steps, with the same pruning as the planner (f ≥ min_prob, f > 0, Δ(X, b) ≠ X).
    fn brute_force(
        model: &TableModel,
        candidates: &impl Candidates,
        x: &AbstractState,
        goal: &Goal,
        min_prob: f64,
        depth: usize,
    ) -> Option<f64> {
        if goal.is_reached(x) {
            return Some(1.0);
        }
        if depth == 0 {
            return None;
        }
        let mut best: Option<f64> = None;
        for b in candidates.candidates(x) {
            let p = model.prob(x, &b);
            let kept = p >= min_prob && p > 0.0;
            if !kept {
                continue;
            }
            let Some(next) = x.apply(&b).filter(|next| next != x) else {
                continue;
            };
            if let Some(rest) = brute_force(model, candidates, &next, goal, min_prob, depth - 1) {
                let total = p.min(1.0) * rest;
                best = Some(best.map_or(total, |b: f64| b.max(total)));
            }
        }
        best
    }

    /// A probability: impossible, below the cut-off, exactly at it, likely, or certain.
    fn prob(cases: &mut Cases) -> f64 {
        match cases.below(10) {
            0 | 1 => 0.0,
            2 | 3 => 0.1 * cases.unit(),
            4 => 0.1,
            5..=8 => 0.1 + 0.9 * cases.unit(),
            _ => 1.0,
        }
    }

    /// A goal over `n_items` toy items: one item, two items, or any item with an attribute.
    fn goal(cases: &mut Cases, n_items: usize) -> Goal {
        let item_goal =
            |c: &mut Cases| Goal::item(item(c.below(n_items) as u32, c.below(ATTRIBUTES) as u8));
        match cases.below(3) {
            0 => item_goal(cases),
            1 => Goal::All(vec![item_goal(cases), item_goal(cases)]),
            _ => Goal::any_with(Attribute(cases.below(ATTRIBUTES) as u8)),
        }
    }

    /// A random case over `n_items` items: the model's table, the start and the goal.
    fn random_case(cases: &mut Cases, n_items: usize) -> (TableModel, AbstractState, Goal) {
        let table = (0..num_states(n_items) * num_behaviours(n_items))
            .map(|_| prob(cases))
            .collect();
        let start = state(&cases.attrs(n_items));
        let goal = goal(cases, n_items);
        (TableModel { table, n_items }, start, goal)
    }

    /// Checks the plan against the model and the brute force.
    fn check(
        model: &TableModel,
        candidates: &impl Candidates,
        start: &AbstractState,
        goal: &Goal,
        depth: usize,
    ) {
        let config = config(0.1, 10_000);
        let plan = plan_to_goal(model, candidates, start, goal, &config);
        let best = brute_force(model, candidates, start, goal, config.min_prob, depth);
        let case = format!("from {start:?} to {goal:?}");
        assert_eq!(plan.is_some(), best.is_some(), "{case}");
        if let (Some(plan), Some(best)) = (plan, best) {
            assert!(
                (plan.success_prob - best).abs() <= 1e-9 * best.max(1e-300),
                "{case}: plan {} vs brute force {}",
                plan.success_prob,
                best
            );
            assert_eq!(plan.states.len(), plan.behaviours.len() + 1, "{case}");
            assert!(goal.is_reached(plan.states.last().unwrap()), "{case}");
            let mut product = 1.0;
            for (i, b) in plan.behaviours.iter().enumerate() {
                let p = model.prob(&plan.states[i], b);
                assert!(p >= config.min_prob, "{case}");
                assert!(candidates.candidates(&plan.states[i]).contains(b), "{case}");
                let next = Some(plan.states[i + 1].clone());
                assert_eq!(plan.states[i].apply(b), next, "{case}");
                product *= p.min(1.0);
            }
            assert!((product - plan.success_prob).abs() <= 1e-12, "{case}");
        }
    }

    /// Two items, every behaviour allowed (so the graph has cycles): 9 states, so the best path
    /// is among the sequences of at most 8 steps, and the brute force enumerates them all.
    #[test]
    fn dijkstra_finds_the_most_probable_path_in_cyclic_two_item_worlds() {
        let mut cases =
            Cases::new("dijkstra_finds_the_most_probable_path_in_cyclic_two_item_worlds");
        for _ in 0..CASES {
            let (model, start, goal) = random_case(&mut cases, 2);
            check(&model, &ALL, &start, &goal, num_states(2) - 1);
        }
    }

    /// Three items whose attributes only rise (0 → 1 → 2): every path has at most 6 steps.
    #[test]
    fn dijkstra_finds_the_most_probable_path_in_three_item_progressions() {
        let mut cases =
            Cases::new("dijkstra_finds_the_most_probable_path_in_three_item_progressions");
        let rising = |x: &AbstractState| -> Vec<Behaviour> {
            ALL.candidates(x)
                .into_iter()
                .filter(|b| b.to > b.item.attribute)
                .collect()
        };
        for _ in 0..CASES {
            let (model, start, goal) = random_case(&mut cases, 3);
            check(&model, &rising, &start, &goal, 2 * 3);
        }
    }
}
