//! The world graph: the model's high-probability edges reachable from one or more start states.

use std::collections::HashMap;

use mead_abstraction::{AbstractState, Behaviour, SuccessModel};

use crate::Candidates;

/// One edge X → Δ(X, b) of a [`WorldGraph`].
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// The index of X in [`WorldGraph::nodes`].
    pub from: usize,
    /// The index of Δ(X, b) in [`WorldGraph::nodes`].
    pub to: usize,
    /// b.
    pub behaviour: Behaviour,
    /// f(X, b).
    pub prob: f64,
}

/// The candidate behaviour of a start state with the largest f(X, b), above the threshold or
/// not: what tells a reader whether an empty graph is a threshold problem or a model problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrongestCandidate {
    /// b.
    pub behaviour: Behaviour,
    /// f(X, b).
    pub prob: f64,
}

/// The part of the model's world that the start states reach over edges with f > threshold
/// (paper Fig. 2b and App. "Internal World Graphs").
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldGraph {
    /// The states: first the distinct start states in the order given, then the others in
    /// breadth-first discovery order.
    pub nodes: Vec<AbstractState>,
    /// How many of the first [`nodes`](Self::nodes) are start states.
    pub starts: usize,
    /// For each node, the index of the start state the search reached it from (one at the
    /// fewest edges, the first such start on ties); a start is its own origin.
    pub origin: Vec<usize>,
    /// The edges, grouped by source in node order, each group in candidate order.
    pub edges: Vec<Edge>,
    /// Whether some edge was left out because its target would have exceeded `max_nodes`.
    pub truncated: bool,
    /// The threshold the edges' f(X, b) were above.
    pub threshold: f64,
    /// The cap on the number of nodes the graph was drawn with.
    pub max_nodes: usize,
    /// For each start state, its strongest candidate behaviour among those that would add an
    /// edge (those whose item it holds and whose Δ(X, b) differs from X); `None` when it has
    /// none.
    pub strongest: Vec<Option<StrongestCandidate>>,
}

impl WorldGraph {
    /// Whether node `i` is a start state.
    pub fn is_start(&self, i: usize) -> bool {
        i < self.starts
    }

    /// The index of the start state that node `i` was reached from, when it is known.
    pub fn origin_of(&self, i: usize) -> Option<usize> {
        self.origin.get(i).copied().filter(|&s| self.is_start(s))
    }

    /// The strongest candidate over all start states, with the start's index (the first start
    /// on ties); `None` when no start state has a candidate that would add an edge.
    pub fn strongest_overall(&self) -> Option<(usize, StrongestCandidate)> {
        let mut best: Option<(usize, StrongestCandidate)> = None;
        for (i, c) in self.strongest.iter().enumerate() {
            if let Some(c) = *c
                && best.is_none_or(|(_, b)| c.prob > b.prob)
            {
                best = Some((i, c));
            }
        }
        best
    }
}

/// Breadth-first search from `start` over the edges X → Δ(X, b) with f(X, b) > `threshold`:
/// [`extract_world_graph_from`] with one start state.
pub fn extract_world_graph(
    model: &impl SuccessModel,
    candidates: &impl Candidates,
    start: &AbstractState,
    threshold: f64,
    max_nodes: usize,
) -> WorldGraph {
    extract_world_graph_from(
        model,
        candidates,
        std::slice::from_ref(start),
        threshold,
        max_nodes,
    )
}

/// Breadth-first search from all of `starts` at once over the edges X → Δ(X, b) with
/// f(X, b) > `threshold`.
///
/// Every start state is a node (a start given twice is one node, at its first place), even
/// past `max_nodes`; further states are kept while there are fewer than `max_nodes` nodes. Each
/// state is expanded once, its candidates scored in one batched call. Every kept state is still
/// expanded, so the graph holds all high-probability edges *among* its nodes, and `truncated`
/// says whether an edge to a further state was dropped. A behaviour with Δ(X, b) = X or whose
/// item is not in X adds no edge. Each node remembers the start it was reached from, and each
/// start its strongest candidate whatever its f. The order of nodes and edges depends only on
/// the order of `starts`, the model and the candidates' order.
pub fn extract_world_graph_from(
    model: &impl SuccessModel,
    candidates: &impl Candidates,
    starts: &[AbstractState],
    threshold: f64,
    max_nodes: usize,
) -> WorldGraph {
    let mut graph = WorldGraph {
        threshold,
        max_nodes,
        ..WorldGraph::default()
    };
    // Lookup only: the node order is the BFS order kept in `graph.nodes`.
    let mut index: HashMap<AbstractState, usize> = HashMap::new();
    for start in starts {
        if !index.contains_key(start) {
            let i = graph.nodes.len();
            index.insert(start.clone(), i);
            graph.nodes.push(start.clone());
            graph.origin.push(i);
        }
    }
    graph.starts = graph.nodes.len();
    graph.strongest = vec![None; graph.starts];
    let mut probs = Vec::new();
    let mut at = 0;
    while at < graph.nodes.len() {
        let state = graph.nodes[at].clone();
        let behaviours = candidates.candidates(&state);
        model.success_probs(&state, &behaviours, &mut probs);
        for (behaviour, &prob) in behaviours.iter().zip(&probs) {
            let Some(next) = state.apply(behaviour).filter(|next| *next != state) else {
                continue;
            };
            if let Some(best) = graph.strongest.get_mut(at)
                && !prob.is_nan()
                && best.is_none_or(|b| prob > b.prob)
            {
                *best = Some(StrongestCandidate {
                    behaviour: *behaviour,
                    prob,
                });
            }
            // A NaN f is never above the threshold.
            let strong = prob > threshold;
            if !strong {
                continue;
            }
            let to = match index.get(&next) {
                Some(&to) => to,
                None if graph.nodes.len() < max_nodes => {
                    let to = graph.nodes.len();
                    index.insert(next.clone(), to);
                    graph.nodes.push(next);
                    graph.origin.push(graph.origin[at]);
                    to
                }
                None => {
                    graph.truncated = true;
                    continue;
                }
            };
            graph.edges.push(Edge {
                from: at,
                to,
                behaviour: *behaviour,
                prob,
            });
        }
        at += 1;
    }
    graph
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SingleItemBehaviours;
    use crate::toy::{ATTRIBUTES, CountingModel, MapModel, behaviour, state};

    const ALL: SingleItemBehaviours = SingleItemBehaviours {
        num_attributes: ATTRIBUTES,
    };

    /// {0,0} → {1,0} → {1,1}, {0,0} → {0,1} → {1,1}, and {1,0} ⇄ {0,0}, plus a weak edge.
    fn diamond() -> MapModel {
        MapModel::default()
            .with(&state(&[0, 0]), behaviour(0, 0, 1), 0.9)
            .with(&state(&[0, 0]), behaviour(1, 0, 1), 0.8)
            .with(&state(&[0, 0]), behaviour(0, 0, 2), 0.5)
            .with(&state(&[1, 0]), behaviour(1, 0, 1), 0.7)
            .with(&state(&[1, 0]), behaviour(0, 1, 0), 0.6)
            .with(&state(&[0, 1]), behaviour(0, 0, 1), 0.95)
    }

    fn pairs(graph: &WorldGraph) -> Vec<(usize, usize)> {
        graph.edges.iter().map(|e| (e.from, e.to)).collect()
    }

    #[test]
    fn the_graph_is_the_breadth_first_closure_over_strong_edges() {
        let model = CountingModel::new(diamond());
        let graph = extract_world_graph(&model, &ALL, &state(&[0, 0]), 0.5, 100);
        assert_eq!(
            graph.nodes,
            [
                state(&[0, 0]),
                state(&[1, 0]),
                state(&[0, 1]),
                state(&[1, 1])
            ]
        );
        // The 0.5 edge is not above the threshold; the edge back to the start is kept.
        assert_eq!(pairs(&graph), [(0, 1), (0, 2), (1, 0), (1, 3), (2, 3)]);
        assert!(!graph.truncated);
        assert_eq!(model.calls.get(), 4);
        assert_eq!((graph.starts, graph.origin.clone()), (1, vec![0, 0, 0, 0]));
        assert_eq!((graph.threshold, graph.max_nodes), (0.5, 100));
    }

    #[test]
    fn max_nodes_caps_the_graph_and_says_so() {
        let graph = extract_world_graph(&diamond(), &ALL, &state(&[0, 0]), 0.5, 2);
        assert_eq!(graph.nodes, [state(&[0, 0]), state(&[1, 0])]);
        assert_eq!(pairs(&graph), [(0, 1), (1, 0)]);
        assert!(graph.truncated);
    }

    #[test]
    fn several_starts_are_all_nodes_searched_together_and_duplicates_merge() {
        let model = CountingModel::new(diamond());
        let starts = [
            state(&[0, 1]),
            state(&[2, 2]),
            state(&[0, 1]),
            state(&[0, 0]),
        ];
        let graph = extract_world_graph_from(&model, &ALL, &starts, 0.5, 100);
        // The starts first, in the given order without the repeat, then the BFS discoveries.
        assert_eq!(
            graph.nodes,
            [
                state(&[0, 1]),
                state(&[2, 2]),
                state(&[0, 0]),
                state(&[1, 1]),
                state(&[1, 0])
            ]
        );
        assert_eq!(graph.starts, 3);
        // {1,1} is one edge from start 0; {1,0} one edge from start 2.
        assert_eq!(graph.origin, [0, 1, 2, 0, 2]);
        assert_eq!(pairs(&graph), [(0, 3), (2, 4), (2, 0), (4, 2), (4, 3)]);
        // Each state once, the repeated start included.
        assert_eq!(model.calls.get(), 5);
        assert!(model.per_state.borrow().values().all(|&n| n == 1));
    }

    #[test]
    fn the_order_of_nodes_and_edges_follows_the_starts_and_nothing_else() {
        let starts = [state(&[0, 0]), state(&[0, 1])];
        let once = extract_world_graph_from(&diamond(), &ALL, &starts, 0.5, 100);
        for _ in 0..20 {
            assert_eq!(
                extract_world_graph_from(&diamond(), &ALL, &starts, 0.5, 100),
                once
            );
        }
        let swapped = extract_world_graph_from(
            &diamond(),
            &ALL,
            &[state(&[0, 1]), state(&[0, 0])],
            0.5,
            100,
        );
        assert_eq!(swapped.nodes[..2], [state(&[0, 1]), state(&[0, 0])]);
        assert_eq!(swapped.nodes.len(), once.nodes.len());
    }

    #[test]
    fn every_start_is_kept_even_past_max_nodes() {
        let starts = [state(&[0, 0]), state(&[0, 1]), state(&[2, 2])];
        let graph = extract_world_graph_from(&diamond(), &ALL, &starts, 0.5, 2);
        assert_eq!(graph.nodes, starts);
        // {0,0} → {0,1} is an edge between starts; {1,0} and {1,1} did not fit.
        assert_eq!(pairs(&graph), [(0, 1)]);
        assert!(graph.truncated);
    }

    #[test]
    fn each_start_remembers_its_strongest_candidate_below_the_threshold_too() {
        let starts = [state(&[0, 0]), state(&[2, 2])];
        let graph = extract_world_graph_from(&diamond(), &ALL, &starts, 0.95, 100);
        assert!(graph.edges.is_empty());
        let best = StrongestCandidate {
            behaviour: behaviour(0, 0, 1),
            prob: 0.9,
        };
        // {2,2} has candidates, all at f = 0: the first of them is its strongest.
        assert_eq!(graph.strongest[0], Some(best));
        assert_eq!(graph.strongest[1].map(|c| c.prob), Some(0.0));
        assert_eq!(graph.strongest_overall(), Some((0, best)));
    }

    #[test]
    fn a_start_without_candidates_has_no_strongest_one() {
        let none = |_: &AbstractState| Vec::new();
        let graph = extract_world_graph_from(&diamond(), &none, &[state(&[0])], 0.5, 100);
        assert_eq!(graph.strongest, [None]);
        assert_eq!(graph.strongest_overall(), None);
        let empty = extract_world_graph_from(&diamond(), &ALL, &[], 0.5, 100);
        assert_eq!((empty.nodes.len(), empty.starts), (0, 0));
    }
}
