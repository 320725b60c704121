//! [`AbstractEnv`]: the object-safe face of an Ab-MDP, which agents and experiments see
//! whatever environment family, object map and behaviours are behind it.

use crate::{AbMdp, AbMdpError, AbstractState, AbstractStep, Behaviour, Behaviours, Env, Identity};
use crate::{AbstractExpert, ObjectMap};

/// An Ab-MDP seen from above: abstract states in, behaviours out.
///
/// Every [`AbMdp<E, M, B>`] is one, so a task registry can hand out
/// `Box<dyn AbstractEnv>` and its callers never ask which environment it wraps. The dynamic
/// call happens once per abstract step (plus once per imagined state a planner expands),
/// next to which the behaviour's primitive steps and a model fit are everything.
pub trait AbstractEnv {
    /// Starts a low-level episode from `seed` and returns X₀ (counts no frame).
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError>;

    /// Executes `behaviour` until an abstract transition and reports it.
    fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError>;

    /// The current abstract state.
    fn state(&self) -> &AbstractState;

    /// The candidate behaviours of any abstract state, in a deterministic order (planners ask
    /// about imagined states too).
    fn candidates_of(&self, state: &AbstractState) -> Vec<Behaviour>;

    /// The candidate behaviours of the current state.
    fn candidates(&self) -> Vec<Behaviour> {
        self.candidates_of(self.state())
    }

    /// A short text description of an identity ("ebony wand").
    fn describe(&self, identity: Identity) -> String;

    /// The attribute vocabulary: `attributes()[a]` names `Attribute(a)`.
    fn attributes(&self) -> &[&'static str];

    /// Primitive steps taken by every `step` so far.
    fn frames(&self) -> u64;

    /// Whether the current low-level episode is over.
    fn is_done(&self) -> bool;

    /// The behaviour set's scripted abstract expert, where it has one.
    fn expert(&self) -> Option<AbstractExpert> {
        None
    }
}

impl<E, M, B> AbstractEnv for AbMdp<E, M, B>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
{
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError> {
        AbMdp::reset(self, seed)
    }

    fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError> {
        AbMdp::step(self, behaviour)
    }

    fn state(&self) -> &AbstractState {
        AbMdp::state(self)
    }

    fn candidates_of(&self, state: &AbstractState) -> Vec<Behaviour> {
        self.behaviours().candidates(state)
    }

    fn describe(&self, identity: Identity) -> String {
        self.map().describe(identity)
    }

    fn attributes(&self) -> &[&'static str] {
        self.map().attributes()
    }

    fn frames(&self) -> u64 {
        AbMdp::frames(self)
    }

    fn is_done(&self) -> bool {
        AbMdp::is_done(self)
    }

    fn expert(&self) -> Option<AbstractExpert> {
        self.behaviours().expert()
    }
}

/// A boxed abstract environment is one (`Box<dyn AbstractEnv>`, what a registry hands out).
impl<T: AbstractEnv + ?Sized> AbstractEnv for Box<T> {
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError> {
        (**self).reset(seed)
    }

    fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError> {
        (**self).step(behaviour)
    }

    fn state(&self) -> &AbstractState {
        (**self).state()
    }

    fn candidates_of(&self, state: &AbstractState) -> Vec<Behaviour> {
        (**self).candidates_of(state)
    }

    fn candidates(&self) -> Vec<Behaviour> {
        (**self).candidates()
    }

    fn describe(&self, identity: Identity) -> String {
        (**self).describe(identity)
    }

    fn attributes(&self) -> &[&'static str] {
        (**self).attributes()
    }

    fn frames(&self) -> u64 {
        (**self).frames()
    }

    fn is_done(&self) -> bool {
        (**self).is_done()
    }

    fn expert(&self) -> Option<AbstractExpert> {
        (**self).expert()
    }
}
