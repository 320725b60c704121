//! The max-k Ab-MDP: a low-level environment seen through an object map and behaviours.

use thiserror::Error;

use crate::{AbstractState, Behaviour, Behaviours, Env, EnvError, ObjectMap};

/// The paper's default k: an abstract transition ends after k unchanged primitive steps.
pub const DEFAULT_K: u32 = 8;

/// The outcome of one abstract transition (X, b) → X′.
#[derive(Clone, Debug, PartialEq)]
pub struct AbstractStep {
    /// The abstract state X′ the transition ended in.
    pub next: AbstractState,
    /// Whether the behaviour succeeded ([`Behaviours::succeeded`]: by default, X′ holds the
    /// behaviour's target item).
    pub success: bool,
    /// Primitive steps (frames) the transition used; every primitive step counts.
    pub frames: u32,
    /// The sum of the environment's rewards over those frames.
    pub reward: f64,
    /// The low-level episode terminated during the transition.
    pub terminated: bool,
    /// The low-level episode was truncated during the transition.
    pub truncated: bool,
}

impl AbstractStep {
    /// Whether the low-level episode is over.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Why the Ab-MDP refused a call.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AbMdpError {
    /// The low-level environment failed.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// k must be at least 1.
    #[error("k = 0 is not allowed: an abstract transition needs at least one primitive step")]
    ZeroK,
    /// `step` was called before `reset`.
    #[error("the Ab-MDP has not been reset; call reset before step")]
    NotReset,
    /// `step` was called after the low-level episode ended.
    #[error("the episode is over; call reset before stepping again")]
    EpisodeFinished,
    /// The behaviour names an item the current state does not hold.
    #[error("behaviour {behaviour} names an item that is not in the current state {state}")]
    NotApplicable {
        /// The refused behaviour.
        behaviour: Behaviour,
        /// The current state.
        state: AbstractState,
    },
}

/// The max-k Ab-MDP (paper App. "Abstracted MDP", Definitions 1 and 2).
///
/// [`AbMdp::step`] runs π_b until an abstract transition: the abstract state changed, or it
/// stayed the same for `k` primitive steps, or the low-level episode ended.
#[derive(Debug)]
pub struct AbMdp<E, M, B> {
    env: E,
    map: M,
    behaviours: B,
    k: u32,
    status: Status,
    frames: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    Fresh,
    Running,
    Finished,
}

impl<E, M, B> AbMdp<E, M, B>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
{
    /// Wraps `env` with the object map and behaviours; `k` is the unchanged-steps limit.
    pub fn new(env: E, map: M, behaviours: B, k: u32) -> Result<Self, AbMdpError> {
        if k == 0 {
            return Err(AbMdpError::ZeroK);
        }
        Ok(Self {
            env,
            map,
            behaviours,
            k,
            status: Status::Fresh,
            frames: 0,
        })
    }

    /// Starts a low-level episode from `seed` and returns X₀. Resetting counts no frame.
    pub fn reset(&mut self, seed: u64) -> Result<&AbstractState, AbMdpError> {
        let (obs, _) = self.env.reset(seed)?;
        self.status = Status::Running;
        Ok(self.map.reset(obs))
    }

    /// The current abstract state.
    pub fn state(&self) -> &AbstractState {
        self.map.state()
    }

    /// The candidate behaviours of the current state.
    pub fn candidates(&self) -> Vec<Behaviour> {
        self.behaviours.candidates(self.map.state())
    }

    /// Executes `behaviour` until an abstract transition and reports it.
    pub fn step(&mut self, behaviour: &Behaviour) -> Result<AbstractStep, AbMdpError> {
        match self.status {
            Status::Fresh => return Err(AbMdpError::NotReset),
            Status::Finished => return Err(AbMdpError::EpisodeFinished),
            Status::Running => {}
        }
        let before = self.map.state().clone();
        if !behaviour.applies_to(&before) {
            return Err(AbMdpError::NotApplicable {
                behaviour: *behaviour,
                state: before,
            });
        }
        self.behaviours
            .begin(behaviour, &before, self.env.observation());
        let mut frames = 0;
        let mut unchanged = 0;
        let mut reward = 0.0;
        loop {
            let action = self
                .behaviours
                .act(behaviour, &before, self.env.observation());
            let step = self.env.step(action)?;
            frames += 1;
            reward += step.reward;
            let (terminated, truncated) = (step.terminated, step.truncated);
            let done = terminated || truncated;
            let changed = *self.map.update(action, step.obs, done) != before;
            if !changed {
                unchanged += 1;
            }
            if done || changed || unchanged >= self.k {
                self.frames += u64::from(frames);
                if done {
                    self.status = Status::Finished;
                }
                let next = self.map.state().clone();
                return Ok(AbstractStep {
                    success: self.behaviours.succeeded(behaviour, &before, &next),
                    next,
                    frames,
                    reward,
                    terminated,
                    truncated,
                });
            }
        }
    }

    /// Whether the current low-level episode is over.
    pub fn is_done(&self) -> bool {
        self.status == Status::Finished
    }

    /// Primitive steps taken by all `step` calls so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The unchanged-steps limit k.
    pub fn k(&self) -> u32 {
        self.k
    }

    /// The wrapped environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The object map.
    pub fn map(&self) -> &M {
        &self.map
    }

    /// The behaviours.
    pub fn behaviours(&self) -> &B {
        &self.behaviours
    }

    /// The behaviours, mutably (e.g. to reseed them).
    pub fn behaviours_mut(&mut self) -> &mut B {
        &mut self.behaviours
    }

    /// Takes the parts back.
    pub fn into_parts(self) -> (E, M, B) {
        (self.env, self.map, self.behaviours)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attribute, Identity, Item, Step, single_item_behaviours};

    /// A counter that action 1 increments; the episode ends at `limit`.
    struct Counter {
        value: u32,
        limit: u32,
        steps: u32,
    }

    impl Env for Counter {
        type Obs = u32;
        type Info = ();
        fn num_actions(&self) -> usize {
            2
        }
        fn reset(&mut self, _seed: u64) -> Result<(&u32, ()), EnvError> {
            self.value = 0;
            self.steps = 0;
            Ok((&self.value, ()))
        }
        fn step(&mut self, action: usize) -> Result<Step<'_, u32, ()>, EnvError> {
            self.steps += 1;
            self.value += u32::try_from(action).unwrap();
            Ok(Step {
                obs: &self.value,
                reward: 1.0,
                terminated: self.value >= self.limit,
                truncated: false,
                info: (),
            })
        }
        fn observation(&self) -> &u32 {
            &self.value
        }
    }

    /// One item whose attribute is the counter value.
    struct CounterMap(AbstractState);

    impl ObjectMap<u32> for CounterMap {
        fn attributes(&self) -> &[&'static str] {
            &["zero", "one", "two", "three"]
        }
        fn describe(&self, _: Identity) -> String {
            "counter".into()
        }
        fn reset(&mut self, obs: &u32) -> &AbstractState {
            self.update(0, obs, false)
        }
        fn update(&mut self, _: usize, obs: &u32, _: bool) -> &AbstractState {
            let attr = Attribute(u8::try_from(*obs).unwrap());
            self.0 = AbstractState::new([Item::new(Identity(0), attr)]);
            &self.0
        }
        fn state(&self) -> &AbstractState {
            &self.0
        }
    }

    /// "Increment" when the target is one above the current value, else idle.
    struct Policy;

    impl Behaviours<u32> for Policy {
        fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
            single_item_behaviours(state, 4)
        }
        fn act(&mut self, b: &Behaviour, _: &AbstractState, obs: &u32) -> usize {
            usize::from(u32::from(b.to.0) == obs + 1)
        }
    }

    fn abmdp(k: u32) -> AbMdp<Counter, CounterMap, Policy> {
        let env = Counter {
            value: 0,
            limit: 3,
            steps: 0,
        };
        AbMdp::new(env, CounterMap(AbstractState::default()), Policy, k).unwrap()
    }

    fn counter_item(v: u8) -> Item {
        Item::new(Identity(0), Attribute(v))
    }

    #[test]
    fn a_competent_behaviour_changes_the_state_in_one_frame() {
        let mut m = abmdp(8);
        m.reset(0).unwrap();
        let out = m
            .step(&Behaviour::new(counter_item(0), Attribute(1)))
            .unwrap();
        assert!(out.success);
        assert_eq!(out.frames, 1);
        assert_eq!(out.next, AbstractState::new([counter_item(1)]));
    }

    #[test]
    fn an_incompetent_behaviour_times_out_after_k_frames() {
        let mut m = abmdp(5);
        m.reset(0).unwrap();
        let out = m
            .step(&Behaviour::new(counter_item(0), Attribute(3)))
            .unwrap();
        assert!(!out.success);
        assert_eq!(out.frames, 5);
        assert_eq!(out.reward, 5.0);
        assert_eq!(m.frames(), 5);
    }

    #[test]
    fn the_episode_end_ends_the_transition_and_further_steps_are_refused() {
        let mut m = abmdp(8);
        m.reset(0).unwrap();
        for v in 0..3 {
            let out = m
                .step(&Behaviour::new(counter_item(v), Attribute(v + 1)))
                .unwrap();
            assert_eq!(out.terminated, v == 2);
        }
        let err = m
            .step(&Behaviour::new(counter_item(3), Attribute(0)))
            .unwrap_err();
        assert!(matches!(err, AbMdpError::EpisodeFinished));
    }

    #[test]
    fn bad_calls_get_typed_errors() {
        let mut m = abmdp(8);
        let b = Behaviour::new(counter_item(0), Attribute(1));
        assert!(matches!(m.step(&b), Err(AbMdpError::NotReset)));
        m.reset(0).unwrap();
        let absent = Behaviour::new(counter_item(2), Attribute(3));
        let err = m.step(&absent).unwrap_err();
        assert!(err.to_string().contains("not in the current state"));
        assert!(matches!(
            AbMdp::new(
                Counter {
                    value: 0,
                    limit: 1,
                    steps: 0
                },
                CounterMap(AbstractState::default()),
                Policy,
                0
            ),
            Err(AbMdpError::ZeroK)
        ));
    }
}
