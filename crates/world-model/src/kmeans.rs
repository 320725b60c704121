//! The k-means model of neural constraint satisfaction (NCS, Chang et al. 2023), as the paper
//! compares against it (App. "Other Model Learning Approaches"): k-means over the items'
//! attribute vectors ξ alone, and a graph between the cluster cores whose edges are the
//! behaviours seen to succeed.
//!
//! NCS assumes that an item's next attribute depends only on its attribute and the behaviour,
//! ξ′ = f(ξ, b), not on its identity or on the other items. So the model pools every
//! transition by its cores: an edge core(ξ) → core(ξ′) exists once some behaviour from an item
//! in core(ξ) to an attribute in core(ξ′) succeeded, whatever the item and the state; it is
//! labelled with the target attribute that succeeded most often on it (ties: the first seen);
//! and f(X, b) is one edge probability (a setting; the graph has no weights) when b's core pair
//! has an edge and b asks for its label, else 0 (no edge).

use std::collections::BTreeMap;

use mead_abstraction::rng::{component_rng, unit};
use mead_abstraction::{AbstractState, Attribute, Behaviour, SuccessModel, TransitionStats};

/// The core pair of one change: (core of ξ, core of ξ′).
type CorePair = (usize, usize);
/// An edge's key: the core pair of a behaviour's change, and of its second change if any.
type EdgeKey = (CorePair, Option<CorePair>);
/// A behaviour's target attributes: ξ′, and the second change's ξ′ if any.
type Label = (Attribute, Option<Attribute>);

/// One core pair's record: successes per label, in first-seen order (an edge once one of
/// them is above 0).
#[derive(Clone, Debug, Default, PartialEq)]
struct Edge {
    labels: Vec<(Label, u64)>,
}

impl Edge {
    /// The label that succeeded most often (ties: the first seen); `None` before a success.
    fn label(&self) -> Option<Label> {
        let mut best: Option<(Label, u64)> = None;
        for &(label, n) in &self.labels {
            if n > 0 && best.is_none_or(|(_, m)| n > m) {
                best = Some((label, n));
            }
        }
        best.map(|(label, _)| label)
    }
}

/// The NCS k-means success model: cores of attribute vectors and the edges between them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KMeansModel {
    /// The core of each attribute seen in the data (an attribute never seen has none, so no
    /// edge).
    core: BTreeMap<Attribute, usize>,
    /// The cores' centroids (in the one-hot space of the attributes).
    centroids: Vec<Vec<f64>>,
    edges: BTreeMap<EdgeKey, Edge>,
    /// f(X, b) of a behaviour along an edge.
    edge_prob: f64,
}

/// The one-hot vector of attribute `a` among `n`.
fn one_hot(a: Attribute, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    v[a.0 as usize] = 1.0;
    v
}

fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Weighted k-means (Lloyd's algorithm from a k-means++ start) of `points` with `weights`
/// into at most `k` clusters; returns each point's cluster and the centroids. Deterministic
/// given `seed`: the start draws from `component_rng(seed, "kmeans")`, ties go to the lower
/// index.
pub fn kmeans(
    points: &[Vec<f64>],
    weights: &[f64],
    k: usize,
    iterations: usize,
    seed: u64,
) -> (Vec<usize>, Vec<Vec<f64>>) {
    let nearest = |p: &[f64], centroids: &[Vec<f64>]| {
        let mut best = (0, f64::INFINITY);
        for (i, c) in centroids.iter().enumerate() {
            let d = distance2(p, c);
            if d < best.1 {
                best = (i, d);
            }
        }
        best
    };
    let k = k.min(points.len());
    if k == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut rng = component_rng(seed, "kmeans");
    // k-means++: the first centre by weight, each next one by weight × squared distance.
    let mut centroids: Vec<Vec<f64>> = Vec::with_capacity(k);
    while centroids.len() < k {
        let scores: Vec<f64> = points
            .iter()
            .zip(weights)
            .map(|(p, w)| {
                if centroids.is_empty() {
                    *w
                } else {
                    w * nearest(p, &centroids).1
                }
            })
            .collect();
        let total: f64 = scores.iter().sum();
        if total <= 0.0 {
            break;
        }
        let mut left = unit(&mut rng) * total;
        let mut pick = scores.iter().rposition(|&s| s > 0.0).unwrap_or(0);
        for (i, s) in scores.iter().enumerate() {
            if left < *s {
                pick = i;
                break;
            }
            left -= s;
        }
        centroids.push(points[pick].clone());
    }
    let mut assign: Vec<usize> = points.iter().map(|p| nearest(p, &centroids).0).collect();
    let dim = points[0].len();
    for _ in 0..iterations {
        let mut sums = vec![vec![0.0; dim]; centroids.len()];
        let mut mass = vec![0.0; centroids.len()];
        for ((p, w), &c) in points.iter().zip(weights).zip(&assign) {
            for (s, x) in sums[c].iter_mut().zip(p) {
                *s += w * x;
            }
            mass[c] += w;
        }
        for ((c, s), m) in centroids.iter_mut().zip(sums).zip(&mass) {
            if *m > 0.0 {
                *c = s.into_iter().map(|x| x / m).collect();
            }
        }
        let next: Vec<usize> = points.iter().map(|p| nearest(p, &centroids).0).collect();
        if next == assign {
            break;
        }
        assign = next;
    }
    (assign, centroids)
}

impl KMeansModel {
    /// The model of `stats` with attributes among `num_attributes`: `clusters` cores (0: one
    /// per attribute seen), Lloyd's algorithm for at most `iterations` rounds from a start
    /// drawn from `seed`; a behaviour along an edge scores `edge_prob`.
    pub fn fit(
        stats: &TransitionStats,
        num_attributes: usize,
        clusters: usize,
        iterations: usize,
        edge_prob: f64,
        seed: u64,
    ) -> Self {
        // Every item of every state once per visit of its (X, b) pair, and the behaviours'
        // targets: the attribute vectors the data holds, weighted by how often.
        let mut seen: BTreeMap<Attribute, f64> = BTreeMap::new();
        for entry in stats.entries() {
            let visits = entry.counts.total as f64;
            for item in entry.state.items() {
                *seen.entry(item.attribute).or_default() += visits;
            }
            *seen.entry(entry.behaviour.to).or_default() += visits;
            if let Some(also) = entry.behaviour.also {
                *seen.entry(also.to).or_default() += visits;
            }
        }
        let attributes: Vec<Attribute> = seen.keys().copied().collect();
        let points: Vec<Vec<f64>> = attributes
            .iter()
            .map(|&a| one_hot(a, num_attributes))
            .collect();
        let weights: Vec<f64> = seen.values().copied().collect();
        let k = if clusters == 0 {
            attributes.len()
        } else {
            clusters
        };
        let (assign, centroids) = kmeans(&points, &weights, k, iterations, seed);
        let core: BTreeMap<Attribute, usize> = attributes.into_iter().zip(assign).collect();
        let mut model = Self {
            core,
            centroids,
            edges: BTreeMap::new(),
            edge_prob,
        };
        for entry in stats.entries() {
            let Some(key) = model.key(&entry.behaviour) else {
                continue;
            };
            let edge = model.edges.entry(key).or_default();
            let label = (entry.behaviour.to, entry.behaviour.also.map(|c| c.to));
            match edge.labels.iter_mut().find(|(l, _)| *l == label) {
                Some((_, n)) => *n += entry.counts.successes,
                None => edge.labels.push((label, entry.counts.successes)),
            }
        }
        model
    }

    /// The edge key of `b`: its changes' core pairs (`None` if an attribute has no core).
    fn key(&self, b: &Behaviour) -> Option<EdgeKey> {
        let pair =
            |from: Attribute, to: Attribute| Some((*self.core.get(&from)?, *self.core.get(&to)?));
        let first = pair(b.item.attribute, b.to)?;
        let second = match b.also {
            Some(c) => Some(pair(c.item.attribute, c.to)?),
            None => None,
        };
        Some((first, second))
    }

    /// The number of cores.
    pub fn num_cores(&self) -> usize {
        self.centroids.len()
    }

    /// The core of attribute `a`, if the data held it.
    pub fn core_of(&self, a: Attribute) -> Option<usize> {
        self.core.get(&a).copied()
    }

    /// The edges: (core of ξ, core of ξ′) of the (first) change, with its label's ξ′.
    pub fn edges(&self) -> Vec<(CorePair, Attribute)> {
        self.edges
            .iter()
            .filter_map(|(&(pair, _), e)| Some((pair, e.label()?.0)))
            .collect()
    }

    /// f(X, b): the edge probability if b's core pair has an edge and b asks for its label,
    /// else 0.
    pub fn prob(&self, b: &Behaviour) -> f64 {
        let label = self
            .key(b)
            .and_then(|k| self.edges.get(&k))
            .and_then(Edge::label);
        if label == Some((b.to, b.also.map(|c| c.to))) {
            self.edge_prob
        } else {
            0.0
        }
    }
}

impl SuccessModel for KMeansModel {
    fn success_probs(&self, _: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        out.extend(behaviours.iter().map(|b| self.prob(b)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Identity, Item};

    fn item(id: u32, attr: u8) -> Item {
        Item::new(Identity(id), Attribute(attr))
    }

    #[test]
    fn a_transition_seen_on_one_item_is_an_edge_for_every_item_in_any_state() {
        // Attributes: 0 on the floor, 1 in the inventory, 2 used.
        let x = AbstractState::new([item(1, 0), item(2, 0)]);
        let mut stats = TransitionStats::new();
        let pick_wand = Behaviour::new(item(2, 0), Attribute(1));
        stats.record(&x, &pick_wand, true);
        stats.record(&x, &pick_wand, false);
        stats.record(&x, &Behaviour::new(item(2, 0), Attribute(2)), false);
        let m = KMeansModel::fit(&stats, 3, 0, 20, 0.9, 7);
        assert_eq!(m.num_cores(), 3);
        // Any item, any state: the NCS assumption ξ′ = f(ξ, b).
        let elsewhere = AbstractState::new([item(9, 0)]);
        let pick_other = Behaviour::new(item(9, 0), Attribute(1));
        assert_eq!(m.success_prob(&elsewhere, &pick_other), 0.9);
        // Never succeeded: no edge.
        assert_eq!(
            m.success_prob(&x, &Behaviour::new(item(1, 0), Attribute(2))),
            0.0
        );
        // From an attribute the data never held: no core, no edge.
        assert_eq!(m.prob(&Behaviour::new(item(1, 5), Attribute(1))), 0.0);
        let core = |a| m.core_of(Attribute(a)).unwrap();
        assert_eq!(m.edges(), [((core(0), core(1)), Attribute(1))]);
    }

    #[test]
    fn fewer_cores_merge_attributes_and_the_edge_keeps_its_most_successful_label() {
        let x = AbstractState::new([item(1, 0), item(2, 0)]);
        let mut stats = TransitionStats::new();
        let to1 = Behaviour::new(item(2, 0), Attribute(1));
        let to2 = Behaviour::new(item(1, 0), Attribute(2));
        stats.record(&x, &to1, true);
        for _ in 0..3 {
            stats.record(&x, &to2, true);
        }
        let m = KMeansModel::fit(&stats, 3, 2, 50, 1.0, 3);
        assert_eq!(m.num_cores(), 2);
        let (c1, c2) = (
            m.core_of(Attribute(1)).unwrap(),
            m.core_of(Attribute(2)).unwrap(),
        );
        if c1 == c2 {
            // One edge 0 → {1, 2}, labelled with 2 (three successes against one).
            assert_eq!(m.prob(&to2), 1.0);
            assert_eq!(m.prob(&to1), 0.0);
        } else {
            assert_eq!(m.prob(&to1), 1.0);
            assert_eq!(m.prob(&to2), 1.0);
        }
    }

    #[test]
    fn kmeans_separates_two_clouds_and_is_deterministic() {
        let points: Vec<Vec<f64>> = [0.0, 0.1, 0.2, 5.0, 5.1, 5.2]
            .iter()
            .map(|&x| vec![x, 0.0])
            .collect();
        let weights = vec![1.0; 6];
        let (assign, centroids) = kmeans(&points, &weights, 2, 50, 11);
        assert_eq!(assign[0], assign[2]);
        assert_eq!(assign[3], assign[5]);
        assert_ne!(assign[0], assign[3]);
        let mut xs: Vec<f64> = centroids.iter().map(|c| c[0]).collect();
        xs.sort_by(f64::total_cmp);
        assert!(
            (xs[0] - 0.1).abs() < 1e-9 && (xs[1] - 5.1).abs() < 1e-9,
            "{xs:?}"
        );
        assert_eq!(kmeans(&points, &weights, 2, 50, 11), (assign, centroids));
    }
}
