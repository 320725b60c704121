//! [`ObservedEnv`]: a low-level environment seen through its object map, with its family's
//! policy input — what a goal-conditioned behaviour policy π(s, b) learns in.

use std::sync::Arc;

use crate::{AbstractState, Behaviour, Env, EnvError, Identity, ObjectMap, PolicyInput};

/// What one primitive step of an [`ObservedEnv`] reports (the new abstract state is
/// [`ObservedEnv::state`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObservedStep {
    /// The environment's reward for the step.
    pub reward: f64,
    /// The low-level episode ended inside the MDP.
    pub terminated: bool,
    /// The low-level episode was cut short from outside the MDP.
    pub truncated: bool,
}

impl ObservedStep {
    /// Whether the low-level episode is over.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A low-level environment whose observations are mapped to abstract states after every
/// primitive step and can be encoded, with a behaviour, for a learned policy.
///
/// Object-safe, so a task registry can hand one out for any environment family
/// (`Box<dyn ObservedEnv>`) and behaviour learning never asks which.
pub trait ObservedEnv {
    /// The number of primitive actions.
    fn num_actions(&self) -> usize;

    /// The attribute vocabulary of the object map.
    fn attributes(&self) -> &[&'static str];

    /// The length of [`encode`](Self::encode)'s output.
    fn input_dim(&self) -> usize;

    /// Starts a low-level episode from `seed` and returns X₀.
    fn reset(&mut self, seed: u64) -> Result<&AbstractState, EnvError>;

    /// Takes one primitive action and maps the observation that followed it.
    fn step(&mut self, action: usize) -> Result<ObservedStep, EnvError>;

    /// The current abstract state.
    fn state(&self) -> &AbstractState;

    /// Writes the policy input of (the current observation, `behaviour`) into `out`.
    fn encode(&self, behaviour: &Behaviour, out: &mut [f32]);

    /// The group an identity's attempts are pooled in ([`PolicyInput::identity_group`]).
    fn identity_group(&self, identity: Identity) -> u32;
}

/// An environment, its object map and a policy input: the [`ObservedEnv`] of any family.
pub struct Observed<E, M, P> {
    env: E,
    map: M,
    input: Arc<P>,
}

impl<E, M, P> Observed<E, M, P>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    P: PolicyInput<E::Obs>,
{
    /// `env` seen through `map`, encoded by `input`.
    pub fn new(env: E, map: M, input: Arc<P>) -> Self {
        Self { env, map, input }
    }

    /// The wrapped environment.
    pub fn env(&self) -> &E {
        &self.env
    }
}

impl<E, M, P> ObservedEnv for Observed<E, M, P>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    P: PolicyInput<E::Obs>,
{
    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }

    fn attributes(&self) -> &[&'static str] {
        self.map.attributes()
    }

    fn input_dim(&self) -> usize {
        self.input.dim()
    }

    fn reset(&mut self, seed: u64) -> Result<&AbstractState, EnvError> {
        let (first, _) = self.env.reset(seed)?;
        Ok(self.map.reset(first))
    }

    fn step(&mut self, action: usize) -> Result<ObservedStep, EnvError> {
        let step = self.env.step(action)?;
        let out = ObservedStep {
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
        };
        self.map.update(action, step.obs, out.done());
        Ok(out)
    }

    fn state(&self) -> &AbstractState {
        self.map.state()
    }

    fn encode(&self, behaviour: &Behaviour, out: &mut [f32]) {
        self.input.encode(self.env.observation(), behaviour, out);
    }

    fn identity_group(&self, identity: Identity) -> u32 {
        self.input.identity_group(identity)
    }
}

/// A boxed observed environment is one.
impl<T: ObservedEnv + ?Sized> ObservedEnv for Box<T> {
    fn num_actions(&self) -> usize {
        (**self).num_actions()
    }

    fn attributes(&self) -> &[&'static str] {
        (**self).attributes()
    }

    fn input_dim(&self) -> usize {
        (**self).input_dim()
    }

    fn reset(&mut self, seed: u64) -> Result<&AbstractState, EnvError> {
        (**self).reset(seed)
    }

    fn step(&mut self, action: usize) -> Result<ObservedStep, EnvError> {
        (**self).step(action)
    }

    fn state(&self) -> &AbstractState {
        (**self).state()
    }

    fn encode(&self, behaviour: &Behaviour, out: &mut [f32]) {
        (**self).encode(behaviour, out);
    }

    fn identity_group(&self, identity: Identity) -> u32 {
        (**self).identity_group(identity)
    }
}
