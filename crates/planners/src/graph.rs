//! The world graph: the model's high-probability edges reachable from a start state.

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

/// The part of the model's world that a start state reaches over edges with f > threshold
/// (paper Fig. 2b and App. "Internal World Graphs").
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorldGraph {
    /// The states, in breadth-first discovery order; `nodes[0]` is the start.
    pub nodes: Vec<AbstractState>,
    /// The edges, grouped by source in node order, each group in candidate order.
    pub edges: Vec<Edge>,
    /// Whether some edge was left out because its target would have exceeded `max_nodes`.
    pub truncated: bool,
}

/// Breadth-first search from `start` over the edges X → Δ(X, b) with f(X, b) > `threshold`.
///
/// Each state is expanded once, its candidates scored in one batched call. At most
/// `max_nodes` states are kept (the start always is); every kept state is still expanded, so
/// the graph holds all high-probability edges *among* its nodes, and `truncated` says whether
/// an edge to a further state was dropped. A behaviour with Δ(X, b) = X or whose item is not in
/// X adds no edge. The order of nodes and edges depends only on the model and the candidates'
/// order.
pub fn extract_world_graph(
    model: &impl SuccessModel,
    candidates: &impl Candidates,
    start: &AbstractState,
    threshold: f64,
    max_nodes: usize,
) -> WorldGraph {
    let mut graph = WorldGraph {
        nodes: vec![start.clone()],
        ..WorldGraph::default()
    };
    // Lookup only: the node order is the BFS order kept in `graph.nodes`.
    let mut index: HashMap<AbstractState, usize> = HashMap::from([(start.clone(), 0)]);
    let mut probs = Vec::new();
    let mut at = 0;
    while at < graph.nodes.len() {
        let state = graph.nodes[at].clone();
        let behaviours = candidates.candidates(&state);
        model.success_probs(&state, &behaviours, &mut probs);
        let strong = behaviours
            .iter()
            .zip(&probs)
            .filter(|&(_, &prob)| prob > threshold);
        for (behaviour, &prob) in strong {
            let Some(next) = state.apply(behaviour).filter(|next| *next != state) else {
                continue;
            };
            let to = match index.get(&next) {
                Some(&to) => to,
                None if graph.nodes.len() < max_nodes => {
                    let to = graph.nodes.len();
                    index.insert(next.clone(), to);
                    graph.nodes.push(next);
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
        let edges: Vec<(usize, usize)> = graph.edges.iter().map(|e| (e.from, e.to)).collect();
        // The 0.5 edge is not above the threshold; the edge back to the start is kept.
        assert_eq!(edges, [(0, 1), (0, 2), (1, 0), (1, 3), (2, 3)]);
        assert!(!graph.truncated);
        assert_eq!(model.calls.get(), 4);
    }

    #[test]
    fn max_nodes_caps_the_graph_and_says_so() {
        let graph = extract_world_graph(&diamond(), &ALL, &state(&[0, 0]), 0.5, 2);
        assert_eq!(graph.nodes, [state(&[0, 0]), state(&[1, 0])]);
        let edges: Vec<(usize, usize)> = graph.edges.iter().map(|e| (e.from, e.to)).collect();
        assert_eq!(edges, [(0, 1), (1, 0)]);
        assert!(graph.truncated);
    }
}
