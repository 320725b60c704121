//! A learned object-centric map M_θ(S_{t−1}, A_t, S_t) → X̂_t (paper §4.4, "Learning
//! object-centric map"), over any environment family: [`MapInput`] is what the map reads of
//! one observation (a family implements it), [`MapPredictor`] the trained network (a learning
//! library implements it), [`LearnedMap`] the [`ObjectMap`] that runs it, and [`Labelled`]
//! the environment, seen through its hand-crafted map, that labels the training data.

use std::sync::Arc;

use thiserror::Error;

use crate::rng::{ComponentRng, below};
use crate::{AbstractState, Behaviour, Behaviours, Env, EnvError, Identity, ObjectMap};

/// The category of an empty token of an [`EncodedObs`].
pub const ABSENT_TOKEN: u32 = u32::MAX;

/// The shape of a [`MapInput`]'s encoding of one observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MapInputShape {
    /// Rows of the categorical grid.
    pub rows: usize,
    /// Columns of the categorical grid.
    pub cols: usize,
    /// Categorical tokens besides the grid (e.g. the inventory's slots).
    pub tokens: usize,
    /// Real-valued features.
    pub features: usize,
}

impl MapInputShape {
    /// An encoding of this shape, every entry zero.
    pub fn empty(&self) -> EncodedObs {
        EncodedObs {
            grid: vec![0; self.rows * self.cols],
            tokens: vec![0; self.tokens],
            features: vec![0.0; self.features],
        }
    }
}

/// One observation as a learned map reads it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EncodedObs {
    /// The grid's categories (e.g. glyph ids), row-major, `rows · cols` long.
    pub grid: Vec<u32>,
    /// The tokens' categories; [`ABSENT_TOKEN`] marks an empty token.
    pub tokens: Vec<u32>,
    /// The features.
    pub features: Vec<f32>,
}

/// What a learned object map reads of one low-level observation: a grid of categorical
/// cells, a list of categorical tokens and a few real features. An environment family
/// implements it once for its observation type (MiniHack: the glyphs of the task's room, the
/// inventory's glyphs, the condition and message flags).
pub trait MapInput<O> {
    /// The shape of every encoding.
    fn shape(&self) -> MapInputShape;

    /// Writes the encoding of `obs` into `out` (of [`shape`](Self::shape)), overwriting it;
    /// `done` marks an episode's last observation.
    fn encode(&self, obs: &O, done: bool, out: &mut EncodedObs);
}

/// A trained map network M_θ(S_{t−1}, A_t, S_t) → X̂_t over encoded observations.
pub trait MapPredictor {
    /// The shape of the encodings it reads.
    fn shape(&self) -> MapInputShape;

    /// The number of primitive actions it was trained on.
    fn num_actions(&self) -> usize;

    /// X̂ after `action` led from `before` to `after`; `None` is an episode's first
    /// observation (then `before` is `after`).
    fn predict(
        &self,
        before: &EncodedObs,
        action: Option<usize>,
        after: &EncodedObs,
    ) -> AbstractState;
}

/// A map network that does not fit the task it is asked to run in.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum MapShapeError {
    /// The input shapes differ.
    #[error("the learned map reads inputs of shape {expected:?} but this task's are {found:?}")]
    Input {
        /// The network's.
        expected: MapInputShape,
        /// The task's.
        found: MapInputShape,
    },
    /// The action counts differ.
    #[error("the learned map was trained on {expected} actions but this task has {found}")]
    Actions {
        /// The network's.
        expected: usize,
        /// The task's.
        found: usize,
    },
}

/// Describes an identity in words ([`ObjectMap::describe`]).
pub type Describe = Arc<dyn Fn(Identity) -> String + Send + Sync>;

/// The [`ObjectMap`] of a trained [`MapPredictor`]: each abstract state is the network's
/// reading of the previous observation, the action and the new observation, and nothing else
/// (no memory of earlier frames, no hand-crafted rule). The attribute names and the identity
/// descriptions are given (they name categories; they are not labels).
pub struct LearnedMap<P> {
    predictor: Arc<dyn MapPredictor>,
    input: Arc<P>,
    attributes: Vec<&'static str>,
    describe: Describe,
    before: EncodedObs,
    after: EncodedObs,
    state: AbstractState,
}

impl<P> LearnedMap<P> {
    /// The map of `predictor` reading `input`'s encodings, over `num_actions` primitive
    /// actions; `attributes` and `describe` name the categories. The predictor's shapes must
    /// match the input's and `num_actions`.
    pub fn new<O>(
        predictor: Arc<dyn MapPredictor>,
        input: Arc<P>,
        num_actions: usize,
        attributes: Vec<&'static str>,
        describe: Describe,
    ) -> Result<Self, MapShapeError>
    where
        P: MapInput<O>,
    {
        let shape = input.shape();
        if predictor.shape() != shape {
            return Err(MapShapeError::Input {
                expected: predictor.shape(),
                found: shape,
            });
        }
        if predictor.num_actions() != num_actions {
            return Err(MapShapeError::Actions {
                expected: predictor.num_actions(),
                found: num_actions,
            });
        }
        Ok(Self {
            predictor,
            input,
            attributes,
            describe,
            before: shape.empty(),
            after: shape.empty(),
            state: AbstractState::default(),
        })
    }
}

impl<O, P: MapInput<O>> ObjectMap<O> for LearnedMap<P> {
    fn attributes(&self) -> &[&'static str] {
        &self.attributes
    }

    fn describe(&self, identity: Identity) -> String {
        (self.describe)(identity)
    }

    fn reset(&mut self, obs: &O) -> &AbstractState {
        self.input.encode(obs, false, &mut self.after);
        self.state = self.predictor.predict(&self.after, None, &self.after);
        &self.state
    }

    fn update(&mut self, action: usize, obs: &O, done: bool) -> &AbstractState {
        std::mem::swap(&mut self.before, &mut self.after);
        self.input.encode(obs, done, &mut self.after);
        self.state = self
            .predictor
            .predict(&self.before, Some(action), &self.after);
        &self.state
    }

    fn state(&self) -> &AbstractState {
        &self.state
    }
}

/// A low-level environment seen through its hand-crafted map, with a map input: what a
/// learned map's training data is drawn from (the encodings are the inputs, the hand-crafted
/// map's states the labels). Object-safe, so a task registry can hand one out for any
/// family.
pub trait MapLearningEnv {
    /// The number of primitive actions.
    fn num_actions(&self) -> usize;

    /// The shape of the encodings.
    fn shape(&self) -> MapInputShape;

    /// The attribute vocabulary of the hand-crafted map.
    fn attributes(&self) -> &[&'static str];

    /// Starts a low-level episode from `seed`.
    fn reset(&mut self, seed: u64) -> Result<(), EnvError>;

    /// The data-collecting policy's next primitive action, drawn with `rng`.
    fn act(&mut self, rng: &mut ComponentRng) -> usize;

    /// Takes one primitive action; returns whether the episode ended.
    fn step(&mut self, action: usize) -> Result<bool, EnvError>;

    /// The encoding of the current observation.
    fn encoded(&self) -> &EncodedObs;

    /// The hand-crafted map's state of the current observation: the label.
    fn label(&self) -> &AbstractState;
}

/// How a [`Labelled`] environment's data is collected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataPolicy {
    /// Uniformly random behaviours of the hand-crafted set, each run by its low-level policy
    /// until the abstract state changes or `k` steps pass (the default).
    #[default]
    RandomBehaviours,
    /// Uniformly random primitive actions.
    RandomActions,
}

/// An environment, its hand-crafted map, its behaviours and a map input: the
/// [`MapLearningEnv`] of any family.
pub struct Labelled<E, M, B, P> {
    env: E,
    map: M,
    behaviours: B,
    input: Arc<P>,
    policy: DataPolicy,
    k: u32,
    encoded: EncodedObs,
    /// The behaviour running, the state it started from, and its steps so far.
    running: Option<(Behaviour, AbstractState, u32)>,
}

impl<E, M, B, P> Labelled<E, M, B, P>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
    P: MapInput<E::Obs>,
{
    /// `env` labelled by `map`, encoded by `input`, driven by `policy` (behaviours run by
    /// `behaviours` for at most `k` unchanged steps).
    pub fn new(env: E, map: M, behaviours: B, input: Arc<P>, policy: DataPolicy, k: u32) -> Self {
        let encoded = input.shape().empty();
        Self {
            env,
            map,
            behaviours,
            input,
            policy,
            k: k.max(1),
            encoded,
            running: None,
        }
    }
}

impl<E, M, B, P> MapLearningEnv for Labelled<E, M, B, P>
where
    E: Env,
    M: ObjectMap<E::Obs>,
    B: Behaviours<E::Obs>,
    P: MapInput<E::Obs>,
{
    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }

    fn shape(&self) -> MapInputShape {
        self.input.shape()
    }

    fn attributes(&self) -> &[&'static str] {
        self.map.attributes()
    }

    fn reset(&mut self, seed: u64) -> Result<(), EnvError> {
        let (first, _) = self.env.reset(seed)?;
        self.map.reset(first);
        self.input.encode(first, false, &mut self.encoded);
        self.running = None;
        Ok(())
    }

    fn act(&mut self, rng: &mut ComponentRng) -> usize {
        let actions = self.env.num_actions() as u32;
        if self.policy == DataPolicy::RandomActions {
            return below(rng, actions) as usize;
        }
        let state = self.map.state();
        let over = match &self.running {
            Some((_, from, steps)) => from != state || *steps >= self.k,
            None => true,
        };
        if over {
            let candidates = self.behaviours.candidates(state);
            if candidates.is_empty() {
                self.running = None;
                return below(rng, actions) as usize;
            }
            let b = candidates[below(rng, candidates.len() as u32) as usize];
            self.behaviours.begin(&b, state, self.env.observation());
            self.running = Some((b, state.clone(), 0));
        }
        let (b, from, steps) = self.running.as_mut().expect("a behaviour runs");
        *steps += 1;
        self.behaviours.act(b, from, self.env.observation())
    }

    fn step(&mut self, action: usize) -> Result<bool, EnvError> {
        let step = self.env.step(action)?;
        let done = step.terminated || step.truncated;
        self.map.update(action, step.obs, done);
        self.input.encode(step.obs, done, &mut self.encoded);
        Ok(done)
    }

    fn encoded(&self) -> &EncodedObs {
        &self.encoded
    }

    fn label(&self) -> &AbstractState {
        self.map.state()
    }
}

/// A boxed map is one, so a task builder can pick the hand-crafted or a learned map at run
/// time (`Box<dyn ObjectMap<O>>`).
impl<O, M: ObjectMap<O> + ?Sized> ObjectMap<O> for Box<M> {
    fn attributes(&self) -> &[&'static str] {
        (**self).attributes()
    }

    fn describe(&self, identity: Identity) -> String {
        (**self).describe(identity)
    }

    fn reset(&mut self, obs: &O) -> &AbstractState {
        (**self).reset(obs)
    }

    fn update(&mut self, action: usize, obs: &O, done: bool) -> &AbstractState {
        (**self).update(action, obs, done)
    }

    fn state(&self) -> &AbstractState {
        (**self).state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attribute, Item};

    /// Reads a one-cell grid; the state is the cell's category as one item whose attribute
    /// is the action taken (0 at reset).
    struct Echo;

    impl MapPredictor for Echo {
        fn shape(&self) -> MapInputShape {
            MapInputShape {
                rows: 1,
                cols: 1,
                tokens: 0,
                features: 1,
            }
        }
        fn num_actions(&self) -> usize {
            3
        }
        fn predict(
            &self,
            before: &EncodedObs,
            action: Option<usize>,
            after: &EncodedObs,
        ) -> AbstractState {
            let attr = action.map_or(0, |a| a as u8 + 1) + before.grid[0] as u8 * 10;
            AbstractState::new([Item::new(Identity(after.grid[0]), Attribute(attr))])
        }
    }

    struct Cell;

    impl MapInput<u32> for Cell {
        fn shape(&self) -> MapInputShape {
            Echo.shape()
        }
        fn encode(&self, obs: &u32, done: bool, out: &mut EncodedObs) {
            out.grid[0] = *obs;
            out.features[0] = f32::from(u8::from(done));
        }
    }

    fn map() -> LearnedMap<Cell> {
        LearnedMap::new::<u32>(
            Arc::new(Echo),
            Arc::new(Cell),
            3,
            vec!["a"],
            Arc::new(|i: Identity| format!("thing {}", i.0)),
        )
        .unwrap()
    }

    #[test]
    fn a_learned_map_reads_the_previous_observation_the_action_and_the_new_one() {
        let mut m = map();
        let x0 = m.reset(&4).clone();
        assert_eq!(x0.items(), &[Item::new(Identity(4), Attribute(40))]);
        let x1 = m.update(2, &7, false).clone();
        assert_eq!(x1.items(), &[Item::new(Identity(7), Attribute(43))]);
        assert_eq!(m.state(), &x1);
        assert_eq!(m.describe(Identity(5)), "thing 5");
        assert_eq!(ObjectMap::<u32>::attributes(&m), &["a"]);
    }

    #[test]
    fn a_learned_map_that_does_not_fit_the_task_is_refused() {
        let err = LearnedMap::new::<u32>(
            Arc::new(Echo),
            Arc::new(Cell),
            4,
            vec![],
            Arc::new(|_| String::new()),
        )
        .err()
        .unwrap();
        assert_eq!(
            err.to_string(),
            "the learned map was trained on 3 actions but this task has 4"
        );
    }
}
