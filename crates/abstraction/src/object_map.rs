//! The object-centric map M and the behaviour policies π_b.

use crate::{AbstractState, Behaviour, Identity};

/// The deterministic object-centric map M: S → X (paper §2.1).
///
/// A map may keep per-episode memory (an item's last position or inventory letter): it sees
/// every observation of an episode in order, starting with [`ObjectMap::reset`].
pub trait ObjectMap<O> {
    /// The attribute vocabulary: `attributes()[a]` names [`Attribute(a)`](crate::Attribute).
    fn attributes(&self) -> &[&'static str];

    /// A short text description of an identity ("ebony wand"), used for identity embeddings.
    fn describe(&self, identity: Identity) -> String;

    /// Starts an episode from its first observation and returns X₀.
    fn reset(&mut self, obs: &O) -> &AbstractState;

    /// Maps the observation that followed primitive `action`; `done` marks the episode's last
    /// observation. Returns the new abstract state.
    fn update(&mut self, action: usize, obs: &O, done: bool) -> &AbstractState;

    /// The current abstract state.
    fn state(&self) -> &AbstractState;
}

/// The behaviour set 𝓑 with its low-level policies π_b (paper §2.1).
pub trait Behaviours<O> {
    /// The candidate behaviours of `state`, in a deterministic order.
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour>;

    /// Called once when the wrapper starts executing `behaviour` from `state`.
    fn begin(&mut self, behaviour: &Behaviour, state: &AbstractState, obs: &O) {
        let _ = (behaviour, state, obs);
    }

    /// π_b(s): the next primitive action while executing `behaviour`. `state` is the abstract
    /// state the behaviour started from (it has not changed yet, or the transition would be over).
    fn act(&mut self, behaviour: &Behaviour, state: &AbstractState, obs: &O) -> usize;

    /// The success test of a transition (X, b, X′) under this behaviour set: by default the
    /// paper's ([`Behaviour::succeeded`]); a set of multi-item behaviours may ask for
    /// [`Behaviour::happened_exactly`] instead.
    fn succeeded(
        &self,
        behaviour: &Behaviour,
        before: &AbstractState,
        after: &AbstractState,
    ) -> bool {
        behaviour.succeeded(before, after)
    }

    /// The family's scripted expert over abstract states, where it has one (`None` by
    /// default): what a data-collecting agent asks instead of exploring.
    fn expert(&self) -> Option<AbstractExpert> {
        None
    }
}

/// A scripted expert over abstract states: the behaviour it would execute from `state`, or
/// `None` when it has nothing to do there.
pub type AbstractExpert = fn(&AbstractState) -> Option<Behaviour>;

/// A boxed behaviour set is one, so a tool can pick scripted or learned behaviours at run time
/// (`Box<dyn Behaviours<O>>`); every method, the defaults included, goes to the boxed set.
impl<O, B: Behaviours<O> + ?Sized> Behaviours<O> for Box<B> {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        (**self).candidates(state)
    }

    fn begin(&mut self, behaviour: &Behaviour, state: &AbstractState, obs: &O) {
        (**self).begin(behaviour, state, obs);
    }

    fn act(&mut self, behaviour: &Behaviour, state: &AbstractState, obs: &O) -> usize {
        (**self).act(behaviour, state, obs)
    }

    fn succeeded(
        &self,
        behaviour: &Behaviour,
        before: &AbstractState,
        after: &AbstractState,
    ) -> bool {
        (**self).succeeded(behaviour, before, after)
    }

    fn expert(&self) -> Option<AbstractExpert> {
        (**self).expert()
    }
}
