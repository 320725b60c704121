//! Toy worlds for the tests: identities 0..k, each held once, with 3 attributes.

use std::cell::Cell;
use std::collections::BTreeMap;

use mead_abstraction::rng::{ComponentRng, below, component_rng, unit};
use mead_abstraction::{AbstractState, Attribute, Behaviour, Identity, Item, SuccessModel};

/// How many random cases each property test checks.
pub(crate) const CASES: usize = 256;

/// Random test cases from a fixed ChaCha stream named after the test, so every run checks the
/// same cases and a failure names the case that broke.
pub(crate) struct Cases(ComponentRng);

impl Cases {
    /// The stream of cases of the test `name`.
    pub fn new(name: &str) -> Self {
        Self(component_rng(0, name))
    }

    /// A uniform integer in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        below(&mut self.0, n as u32) as usize
    }

    /// A uniform float in [0, 1).
    pub fn unit(&mut self) -> f64 {
        unit(&mut self.0)
    }

    /// A fair coin.
    pub fn coin(&mut self) -> bool {
        self.below(2) == 1
    }

    /// A uniform `u64`.
    pub fn seed(&mut self) -> u64 {
        rand_chacha::rand_core::Rng::next_u64(&mut self.0)
    }

    /// `n` uniform toy attributes.
    pub fn attrs(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.below(ATTRIBUTES) as u8).collect()
    }
}

/// The size of the toy attribute vocabulary.
pub(crate) const ATTRIBUTES: usize = 3;

/// The item (identity `id`, attribute `attr`).
pub(crate) fn item(id: u32, attr: u8) -> Item {
    Item::new(Identity(id), Attribute(attr))
}

/// The state where identity `i` has attribute `attrs[i]`.
pub(crate) fn state(attrs: &[u8]) -> AbstractState {
    attrs
        .iter()
        .enumerate()
        .map(|(i, &a)| item(i as u32, a))
        .collect()
}

/// "Give identity `id` (now `from`) the attribute `to`."
pub(crate) fn behaviour(id: u32, from: u8, to: u8) -> Behaviour {
    Behaviour::new(item(id, from), Attribute(to))
}

/// The number of toy states with `n_items` items: 3^n.
pub(crate) fn num_states(n_items: usize) -> usize {
    ATTRIBUTES.pow(n_items as u32)
}

/// The number of toy behaviour codes with `n_items` items: one per (identity, new attribute).
pub(crate) fn num_behaviours(n_items: usize) -> usize {
    n_items * ATTRIBUTES
}

/// Σ attr(i)·3^i for a toy state (every identity 0..k held once).
pub(crate) fn state_code(x: &AbstractState) -> usize {
    x.items()
        .iter()
        .map(|it| usize::from(it.attribute.0) * ATTRIBUTES.pow(it.identity.0))
        .sum()
}

/// identity·3 + new attribute.
pub(crate) fn behaviour_code(b: &Behaviour) -> usize {
    b.item.identity.0 as usize * ATTRIBUTES + usize::from(b.to.0)
}

/// A success model read from a random table over (state code, behaviour code).
#[derive(Clone, Debug)]
pub(crate) struct TableModel {
    /// `num_states(n) × num_behaviours(n)` probabilities, row-major by state.
    pub table: Vec<f64>,
    /// The number of items of every state.
    pub n_items: usize,
}

impl TableModel {
    /// f(x, b) from the table.
    pub fn prob(&self, x: &AbstractState, b: &Behaviour) -> f64 {
        self.table[state_code(x) * num_behaviours(self.n_items) + behaviour_code(b)]
    }
}

impl SuccessModel for TableModel {
    fn success_probs(&self, x: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        out.extend(bs.iter().map(|b| self.prob(x, b)));
    }
}

/// A success model that lists its non-zero edges; every other (X, b) has probability 0.
#[derive(Clone, Debug, Default)]
pub(crate) struct MapModel(pub BTreeMap<(AbstractState, Behaviour), f64>);

impl MapModel {
    /// Adds the edge (x, b) with probability `p`.
    pub fn with(mut self, x: &AbstractState, b: Behaviour, p: f64) -> Self {
        self.0.insert((x.clone(), b), p);
        self
    }
}

impl SuccessModel for MapModel {
    fn success_probs(&self, x: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            bs.iter()
                .map(|b| self.0.get(&(x.clone(), *b)).copied().unwrap_or(0.0)),
        );
    }
}

/// A model wrapper that counts `success_probs` calls per state.
#[derive(Debug)]
pub(crate) struct CountingModel<M> {
    pub inner: M,
    pub calls: Cell<usize>,
    pub per_state: std::cell::RefCell<BTreeMap<AbstractState, usize>>,
}

impl<M> CountingModel<M> {
    /// Wraps `inner` with zero counts.
    pub fn new(inner: M) -> Self {
        Self {
            inner,
            calls: Cell::new(0),
            per_state: Default::default(),
        }
    }
}

impl<M: SuccessModel> SuccessModel for CountingModel<M> {
    fn success_probs(&self, x: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
        self.calls.set(self.calls.get() + 1);
        *self.per_state.borrow_mut().entry(x.clone()).or_default() += 1;
        self.inner.success_probs(x, bs, out);
    }
}
