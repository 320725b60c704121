//! Planning for exploration (paper §3.2, App. "Exploration"): count-based MCTS in the model's
//! imagination.

use mead_abstraction::rng::{ComponentRng, below, component_rng, unit};
use mead_abstraction::{AbstractState, Behaviour, SuccessModel};

use mead_abstraction::config::{check_count, check_number, check_positive, check_probability};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::imagination::{Imagination, Move};
use crate::{Candidates, VisitCounts, max_intrinsic_reward};

/// Settings of [`Mcts`]; `Default` is the paper's "MCTS Exploration" block (App. "Training
/// Details and Hyperparameters") plus ε of Eq. 4 and a UCT constant the paper does not give.
/// Read from TOML or JSON, missing keys take the defaults and unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MctsConfig {
    /// "Num simulations": descents from the root per decision. Paper: 16.
    pub simulations: usize,
    /// "Max search depth": behaviours per descent; there is no rollout below. Paper: 4.
    pub depth: usize,
    /// "Probability for valid edge": a behaviour is a child in the imagined tree when
    /// f(X, b) > `valid_edge`. Paper: 0.5.
    pub valid_edge: f64,
    /// "Random goal selection probability": the chance that a decision is a uniformly random
    /// candidate instead of a search, so every behaviour keeps being tried. Paper: 0.2.
    pub random_behaviour: f64,
    /// ε of the intrinsic reward √(T / (N + εT)). Paper: 0.001.
    pub epsilon: f64,
    /// c of the UCT score Q / r_max + c·√(ln n_parent / n_child), where Q is divided by the
    /// reward bound r_max = 1/√ε so it lies in [0, 1]. Not in the paper; the default 1 is the
    /// value every experiment of this project ran with (UCB1's constant for rewards in [0, 1]
    /// would be √2).
    pub exploration: f64,
}

impl Default for MctsConfig {
    fn default() -> Self {
        Self {
            simulations: 16,
            depth: 4,
            valid_edge: 0.5,
            random_behaviour: 0.2,
            epsilon: 1e-3,
            exploration: 1.0,
        }
    }
}

impl MctsConfig {
    /// The most simulations per decision a config may ask for.
    pub const MAX_SIMULATIONS: usize = 10_000;
    /// The deepest search a config may ask for.
    pub const MAX_DEPTH: usize = 64;

    /// `Ok` when every field is in range: 1 to [`MAX_SIMULATIONS`](Self::MAX_SIMULATIONS)
    /// simulations, a depth of 1 to [`MAX_DEPTH`](Self::MAX_DEPTH), probabilities in [0, 1],
    /// ε in (0, 1], a UCT constant in [0, 100].
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count(
            "simulations",
            self.simulations as u64,
            1,
            Self::MAX_SIMULATIONS as u64,
        )?;
        check_count("depth", self.depth as u64, 1, Self::MAX_DEPTH as u64)?;
        check_probability("valid_edge", self.valid_edge)?;
        check_probability("random_behaviour", self.random_behaviour)?;
        check_positive("epsilon", self.epsilon, 1.0)?;
        check_number("exploration", self.exploration, 0.0, 100.0)
    }
}

/// Why a decision chose its behaviour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reason {
    /// The `random_behaviour` coin came up: a uniformly random candidate.
    Random,
    /// No candidate of the root had f > `valid_edge`: a uniformly random candidate.
    NoValidEdge,
    /// The root child with the best backed-up value.
    Search,
}

/// What the search knows about one valid behaviour of the root.
#[derive(Clone, Debug, PartialEq)]
pub struct RootChild {
    /// b.
    pub behaviour: Behaviour,
    /// f(X, b).
    pub prob: f64,
    /// r_intr(X, b), the immediate reward.
    pub reward: f64,
    /// Simulations that went through this child.
    pub visits: u64,
    /// The largest reward met on any simulated path through this child (its immediate reward
    /// when no simulation reached it).
    pub value: f64,
}

/// One exploration decision, with the root statistics behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// The behaviour to execute.
    pub behaviour: Behaviour,
    /// Why it was chosen.
    pub reason: Reason,
    /// The valid root children, in candidate order; empty unless `reason` is [`Reason::Search`].
    pub root: Vec<RootChild>,
}

/// Count-based Monte-Carlo tree search over a success model (paper App. "Exploration").
///
/// One decision, read top to bottom in [`Mcts::choose_with_stats`]:
/// 1. with probability `random_behaviour`, a uniformly random candidate (among *all*
///    candidates, valid or not);
/// 2. otherwise the search, in the model's imagination: the children of X are the Δ(X, b) with
///    f(X, b) > `valid_edge` (success is assumed); taking b at X earns
///    r_intr(X, b) = √(T / (N(X, b) + εT)) from the real counts, which the search never changes;
/// 3. each of `simulations` descents walks `depth` behaviours from the root (fewer at a dead
///    end), taking at each node its first untried child in candidate order, else the child with
///    the best UCT score; there is no rollout;
/// 4. each descent backs up, to every node on its path, the *maximum* reward met from that node
///    on (not the sum: loops earn nothing, and a single frontier pair is worth the trip); a node
///    keeps the largest value backed up through it;
/// 5. the choice is the root child with the largest value, the first in candidate order on a
///    tie; a root without valid children gives a uniformly random candidate.
///
/// Within one decision each state's candidates are scored by one batched
/// [`SuccessModel::success_probs`] call, cached for the rest of the search.
#[derive(Clone, Debug)]
pub struct Mcts {
    config: MctsConfig,
    rng: ComponentRng,
}

impl Mcts {
    /// A search with `config`, drawing from the stream `component_rng(seed, "mcts")`.
    ///
    /// # Panics
    /// When `config` fails [`MctsConfig::validate`]; validate user configs first.
    pub fn new(config: MctsConfig, seed: u64) -> Self {
        if let Err(err) = config.validate() {
            panic!("invalid MctsConfig: {err}");
        }
        Self {
            config,
            rng: component_rng(seed, "mcts"),
        }
    }

    /// The settings.
    pub fn config(&self) -> &MctsConfig {
        &self.config
    }

    /// The search's random stream (for a checkpoint).
    pub fn rng(&self) -> &ComponentRng {
        &self.rng
    }

    /// Replaces the search's random stream (restoring a checkpoint).
    pub fn set_rng(&mut self, rng: ComponentRng) {
        self.rng = rng;
    }

    /// The behaviour to explore with from `state`; `None` only when there are no candidates.
    pub fn choose(
        &mut self,
        model: &impl SuccessModel,
        candidates: &impl Candidates,
        counts: &impl VisitCounts,
        state: &AbstractState,
    ) -> Option<Behaviour> {
        self.choose_with_stats(model, candidates, counts, state)
            .map(|decision| decision.behaviour)
    }

    /// As [`Mcts::choose`], with the reason and the root children's statistics.
    pub fn choose_with_stats(
        &mut self,
        model: &impl SuccessModel,
        candidates: &impl Candidates,
        counts: &impl VisitCounts,
        state: &AbstractState,
    ) -> Option<Decision> {
        let all = candidates.candidates(state);
        if all.is_empty() {
            return None;
        }
        if unit(&mut self.rng) < self.config.random_behaviour {
            return Some(self.uniform(&all, Reason::Random));
        }
        let imagination = Imagination::new(
            model,
            candidates,
            counts,
            self.config.valid_edge,
            self.config.epsilon,
        );
        let mut tree = Tree::new(imagination, state, &all, &self.config);
        if tree.root_moves().is_empty() {
            return Some(self.uniform(&all, Reason::NoValidEdge));
        }
        for _ in 0..self.config.simulations {
            tree.simulate();
        }
        let root = tree.root_children();
        let mut best = 0;
        for (k, child) in root.iter().enumerate() {
            if child.value > root[best].value {
                best = k;
            }
        }
        Some(Decision {
            behaviour: root[best].behaviour,
            reason: Reason::Search,
            root,
        })
    }

    /// A uniformly random candidate.
    fn uniform(&mut self, all: &[Behaviour], reason: Reason) -> Decision {
        let n = u32::try_from(all.len()).expect("fewer than 2^32 candidates");
        Decision {
            behaviour: all[below(&mut self.rng, n) as usize],
            reason,
            root: Vec::new(),
        }
    }
}

/// One node of the search tree: an imagined state reached by one path from the root.
struct Node {
    state: AbstractState,
    /// The imagination id of the state's moves, once the node has been descended from.
    moves: Option<usize>,
    /// The child node of each move, once created.
    children: Vec<Option<usize>>,
    /// Simulations through this node.
    visits: u64,
    /// The largest max-reward backed up through this node.
    value: f64,
}

impl Node {
    fn new(state: AbstractState) -> Self {
        Self {
            state,
            moves: None,
            children: Vec::new(),
            visits: 0,
            value: 0.0,
        }
    }
}

/// The search tree of one decision; node 0 is the root.
struct Tree<'a, M, C, N> {
    imagination: Imagination<'a, M, C, N>,
    nodes: Vec<Node>,
    depth: usize,
    exploration: f64,
    /// 1/√ε, the bound that scales values to [0, 1] in the UCT score.
    r_max: f64,
}

impl<'a, M, C, N> Tree<'a, M, C, N>
where
    M: SuccessModel,
    C: Candidates,
    N: VisitCounts,
{
    fn new(
        mut imagination: Imagination<'a, M, C, N>,
        root: &AbstractState,
        candidates: &[Behaviour],
        config: &MctsConfig,
    ) -> Self {
        let moves = imagination.expand_with(root, candidates);
        let mut node = Node::new(root.clone());
        node.moves = Some(moves);
        node.children = vec![None; imagination.moves(moves).len()];
        Self {
            imagination,
            nodes: vec![node],
            depth: config.depth,
            exploration: config.exploration,
            r_max: max_intrinsic_reward(config.epsilon),
        }
    }

    fn root_moves(&self) -> &[Move] {
        self.imagination
            .moves(self.nodes[0].moves.expect("the root is expanded"))
    }

    /// One descent of `depth` behaviours from the root, then the max back-up.
    fn simulate(&mut self) {
        let mut path = vec![0];
        let mut rewards = Vec::with_capacity(self.depth);
        let mut at = 0;
        for _ in 0..self.depth {
            let moves = self.moves_of(at);
            if self.nodes[at].children.is_empty() {
                break;
            }
            let k = self.select(at);
            let mv = &self.imagination.moves(moves)[k];
            rewards.push(mv.reward);
            let child = match self.nodes[at].children[k] {
                Some(child) => child,
                None => {
                    let child = self.nodes.len();
                    self.nodes.push(Node::new(mv.next.clone()));
                    self.nodes[at].children[k] = Some(child);
                    child
                }
            };
            path.push(child);
            at = child;
        }
        self.nodes[0].visits += 1;
        let mut max_reward = f64::NEG_INFINITY;
        for (i, reward) in rewards.iter().enumerate().rev() {
            max_reward = max_reward.max(*reward);
            let node = &mut self.nodes[path[i + 1]];
            node.visits += 1;
            node.value = node.value.max(max_reward);
        }
    }

    /// The moves of node `at`, expanding its state on first descent.
    fn moves_of(&mut self, at: usize) -> usize {
        if let Some(id) = self.nodes[at].moves {
            return id;
        }
        let id = self.imagination.expand(&self.nodes[at].state);
        self.nodes[at].moves = Some(id);
        self.nodes[at].children = vec![None; self.imagination.moves(id).len()];
        id
    }

    /// The first untried child of `at`, else the best UCT score (the first on a tie).
    fn select(&self, at: usize) -> usize {
        let node = &self.nodes[at];
        if let Some(k) = node.children.iter().position(Option::is_none) {
            return k;
        }
        // A child is created by the descent that visits it, so every child has visits ≥ 1.
        let ln_n = (node.visits as f64).ln();
        let mut best = (0, f64::NEG_INFINITY);
        for (k, child) in node.children.iter().enumerate() {
            let child = &self.nodes[child.expect("every child is tried")];
            let score =
                child.value / self.r_max + self.exploration * (ln_n / child.visits as f64).sqrt();
            if score > best.1 {
                best = (k, score);
            }
        }
        best.0
    }

    /// The statistics of the root's valid children, in candidate order.
    fn root_children(&self) -> Vec<RootChild> {
        let root = &self.nodes[0];
        self.root_moves()
            .iter()
            .zip(&root.children)
            .map(|(mv, child)| {
                let (visits, value) = match child {
                    Some(c) => (self.nodes[*c].visits, self.nodes[*c].value),
                    None => (0, mv.reward),
                };
                RootChild {
                    behaviour: mv.behaviour,
                    prob: mv.prob,
                    reward: mv.reward,
                    visits,
                    value,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::toy::{
        ATTRIBUTES, CASES, Cases, CountingModel, MapModel, TableModel, behaviour, behaviour_code,
        num_behaviours, num_states, state,
    };
    use crate::{SingleItemBehaviours, intrinsic_reward};
    use mead_abstraction::TransitionStats;

    const ALL: SingleItemBehaviours = SingleItemBehaviours {
        num_attributes: ATTRIBUTES,
    };

    /// Visit counts from a table; unlisted pairs were never visited.
    struct MapCounts {
        visits: BTreeMap<(AbstractState, Behaviour), u64>,
        total: u64,
    }

    impl VisitCounts for MapCounts {
        fn visits(&self, state: &AbstractState, b: &Behaviour) -> u64 {
            self.visits.get(&(state.clone(), *b)).copied().unwrap_or(0)
        }
        fn total(&self) -> u64 {
            self.total
        }
    }

    /// Four items. From {0,0,0,0}, two lines of valid (f = 0.9) edges, one item per step:
    /// the *chain* raises item i to 1 and its first three edges are worn out (N = 5000,
    /// r ≈ 1.4) but its fourth is new (N = 0, r ≈ 31.6; sum ≈ 35.9); the *branch* raises item i
    /// to 2, every edge fairly fresh (N = 90, r = 10; sum 40). T = 10 000.
    fn frontier_world() -> (MapModel, MapCounts) {
        let mut model = MapModel::default();
        let mut visits = BTreeMap::new();
        for (to, worn) in [(1u8, [5000, 5000, 5000, 0]), (2u8, [90; 4])] {
            let mut attrs = [0u8; 4];
            for i in 0..4 {
                let x = state(&attrs);
                let b = behaviour(i as u32, 0, to);
                model = model.with(&x, b, 0.9);
                visits.insert((x, b), worn[i]);
                attrs[i] = to;
            }
        }
        (
            model,
            MapCounts {
                visits,
                total: 10_000,
            },
        )
    }

    fn searching(depth: usize) -> MctsConfig {
        MctsConfig {
            random_behaviour: 0.0,
            depth,
            ..MctsConfig::default()
        }
    }

    const CHAIN: Behaviour = behaviour_const(0, 1);
    const BRANCH: Behaviour = behaviour_const(0, 2);

    const fn behaviour_const(id: u32, to: u8) -> Behaviour {
        use mead_abstraction::{Attribute, Identity, Item};
        Behaviour::new(Item::new(Identity(id), Attribute(0)), Attribute(to))
    }

    #[test]
    fn defaults_are_the_paper_values() {
        let c = MctsConfig::default();
        assert_eq!((c.simulations, c.depth), (16, 4));
        assert_eq!(
            (c.valid_edge, c.random_behaviour, c.epsilon),
            (0.5, 0.2, 1e-3)
        );
        assert!(c.validate().is_ok());
        let bad = MctsConfig {
            epsilon: 0.0,
            ..MctsConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "epsilon");
    }

    #[test]
    fn mcts_prefers_an_unvisited_frontier_at_the_end_of_a_chain_of_valid_edges() {
        let (model, counts) = frontier_world();
        let mut mcts = Mcts::new(searching(4), 0);
        let start = state(&[0; 4]);
        let decision = mcts
            .choose_with_stats(&model, &ALL, &counts, &start)
            .unwrap();
        assert_eq!(decision.reason, Reason::Search);
        assert_eq!(decision.behaviour, CHAIN);
        let chain = decision.root.iter().find(|c| c.behaviour == CHAIN).unwrap();
        let branch = decision
            .root
            .iter()
            .find(|c| c.behaviour == BRANCH)
            .unwrap();
        // One step ahead the branch looks better, and its rewards sum higher: only the max
        // back-up over four steps finds the frontier.
        assert!(branch.reward > chain.reward);
        assert!(4.0 * branch.reward > 3.0 * chain.reward + chain.value);
        assert!((chain.value - max_intrinsic_reward(1e-3)).abs() < 1e-9);
        assert!((branch.value - 10.0).abs() < 1e-9);
        assert_eq!(decision.root.len(), 2);
    }

    #[test]
    fn a_frontier_beyond_the_search_depth_is_not_seen() {
        let (model, counts) = frontier_world();
        let mut mcts = Mcts::new(searching(3), 0);
        let decision = mcts
            .choose_with_stats(&model, &ALL, &counts, &state(&[0; 4]))
            .unwrap();
        assert_eq!(decision.behaviour, BRANCH);
        let chain = decision.root.iter().find(|c| c.behaviour == CHAIN).unwrap();
        assert!((chain.value - intrinsic_reward(5000, 10_000, 1e-3)).abs() < 1e-9);
    }

    #[test]
    fn about_one_decision_in_five_is_a_random_candidate_among_all_of_them() {
        let (model, counts) = frontier_world();
        let mut mcts = Mcts::new(MctsConfig::default(), 11);
        let start = state(&[0; 4]);
        let all = ALL.candidates(&start);
        let mut per_candidate = vec![0u32; all.len()];
        let n = 10_000;
        let mut random = 0;
        for _ in 0..n {
            let d = mcts
                .choose_with_stats(&model, &ALL, &counts, &start)
                .unwrap();
            match d.reason {
                Reason::Random => {
                    random += 1;
                    per_candidate[all.iter().position(|b| *b == d.behaviour).unwrap()] += 1;
                }
                _ => assert_eq!(d.behaviour, CHAIN),
            }
        }
        // sd of the fraction is 0.004; 5 sd.
        let fraction = f64::from(random) / f64::from(n);
        assert!((fraction - 0.2).abs() < 0.02, "{fraction}");
        // 8 candidates, ~250 each (sd ≈ 15), invalid ones included.
        assert_eq!(all.len(), 8);
        assert!(per_candidate.iter().all(|&c| c > 150), "{per_candidate:?}");
    }

    #[test]
    fn without_a_valid_edge_the_choice_is_a_uniformly_random_candidate() {
        let mut mcts = Mcts::new(searching(4), 3);
        let start = state(&[0, 0]);
        let all = ALL.candidates(&start);
        let mut per_candidate = vec![0u32; all.len()];
        for _ in 0..4000 {
            let d = mcts
                .choose_with_stats(&MapModel::default(), &ALL, &TransitionStats::new(), &start)
                .unwrap();
            assert_eq!(d.reason, Reason::NoValidEdge);
            per_candidate[all.iter().position(|b| *b == d.behaviour).unwrap()] += 1;
        }
        // 4 candidates, 1000 each (sd ≈ 27).
        assert!(
            per_candidate.iter().all(|&c| (c as i32 - 1000).abs() < 150),
            "{per_candidate:?}"
        );
    }

    #[test]
    fn no_candidates_means_no_choice() {
        let mut mcts = Mcts::new(MctsConfig::default(), 0);
        let none = |_: &AbstractState| Vec::new();
        let stats = TransitionStats::new();
        assert_eq!(
            mcts.choose(&MapModel::default(), &none, &stats, &state(&[0])),
            None
        );
    }

    #[test]
    fn each_imagined_state_is_scored_in_one_batched_call() {
        let (model, counts) = frontier_world();
        let model = CountingModel::new(model);
        let mut mcts = Mcts::new(searching(4), 0);
        mcts.choose(&model, &ALL, &counts, &state(&[0; 4])).unwrap();
        let per_state = model.per_state.borrow();
        assert!(per_state.values().all(|&n| n == 1), "{per_state:?}");
        // The root and three states on each line; the leaves at depth 4 are never expanded.
        assert_eq!(model.calls.get(), 7);
    }

    #[test]
    fn the_same_seed_gives_the_same_choices() {
        let model = TableModel {
            table: (0..num_states(2) * num_behaviours(2))
                .map(|i| (i * 37 % 101) as f64 / 100.0)
                .collect(),
            n_items: 2,
        };
        let stats = TransitionStats::new();
        let run = |seed| {
            let mut mcts = Mcts::new(MctsConfig::default(), seed);
            (0..50)
                .map(|i| {
                    mcts.choose(&model, &ALL, &stats, &state(&[i % 3, 0]))
                        .unwrap()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn mcts_never_proposes_a_behaviour_outside_the_candidates() {
        let mut cases = Cases::new("mcts_never_proposes_a_behaviour_outside_the_candidates");
        for case in 0..CASES {
            let table = (0..num_states(2) * num_behaviours(2))
                .map(|_| cases.unit())
                .collect();
            let mask: Vec<bool> = (0..num_behaviours(2)).map(|_| cases.coin()).collect();
            let start = state(&cases.attrs(2));
            let mut stats = TransitionStats::new();
            for _ in 0..cases.below(40) {
                let attrs = cases.attrs(2);
                let id = cases.below(2);
                let to = cases.below(ATTRIBUTES) as u8;
                let b = behaviour(id as u32, attrs[id], to);
                stats.record(&state(&attrs), &b, cases.coin());
            }
            let config = MctsConfig {
                simulations: 1 + cases.below(23),
                depth: 1 + cases.below(6),
                valid_edge: cases.unit(),
                random_behaviour: cases.unit(),
                ..MctsConfig::default()
            };
            let model = TableModel { table, n_items: 2 };
            let candidates = |x: &AbstractState| -> Vec<Behaviour> {
                ALL.candidates(x)
                    .into_iter()
                    .filter(|b| mask[behaviour_code(b)])
                    .collect()
            };
            let mut mcts = Mcts::new(config, cases.seed());
            let allowed = candidates(&start);
            for _ in 0..5 {
                match mcts.choose(&model, &candidates, &stats, &start) {
                    Some(b) => assert!(allowed.contains(&b), "case {case}: {b} not in {allowed:?}"),
                    None => assert!(
                        allowed.is_empty(),
                        "case {case}: no choice from {allowed:?}"
                    ),
                }
            }
        }
    }
}
