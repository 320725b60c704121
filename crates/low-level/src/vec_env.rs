//! The vectorised environment PPO learns from, and the single-copy environment it is built from.

use mead_abstraction::EnvError;

/// The per-copy result of [`LearningEnv::step`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// The reward of the step.
    pub reward: f32,
    /// The episode ended inside the MDP: there is nothing to bootstrap from.
    pub terminated: bool,
    /// The episode was cut short from outside the MDP (a time limit): its return continues
    /// past the last observation, and learners bootstrap from that observation's value.
    pub truncated: bool,
}

impl Outcome {
    /// Whether the episode is over (`terminated || truncated`).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// One environment copy as a learner sees it: a fixed-size `f32` observation vector and a
/// mask of the legal actions out of `0..num_actions()`.
///
/// Implementations are deterministic given the seed of [`reset`](Self::reset). Every
/// observation comes with a mask that allows at least one action; choosing a masked action
/// is a caller error that an environment may refuse with an [`EnvError`].
pub trait LearningEnv {
    /// The length of every observation vector.
    fn obs_dim(&self) -> usize;

    /// The number of discrete actions; actions are `0..num_actions()`.
    fn num_actions(&self) -> usize;

    /// Starts an episode from `seed`: writes its first observation into `obs`
    /// (`obs_dim()` long) and its legal actions into `mask` (`num_actions()` long).
    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError>;

    /// Takes `action`, writes the next observation and its mask, and returns the reward and
    /// whether the episode ended.
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError>;
}

/// N environment copies stepped together.
///
/// # Autoreset
///
/// [`VecEnv::step`] steps every copy once. When a copy's episode ends (terminated or
/// truncated), the copy is reset at once, inside the same call, and its slot of
/// [`VecStep`] holds:
///
/// - `rewards[i]`, `terminated[i]`, `truncated[i]`: those of the step that ended the episode;
/// - `final_obs[i]`: the episode's **last** observation (the one the ending step produced);
/// - `obs[i]` and `masks[i]`: the **first observation of the next episode** and its action mask.
///
/// So `obs` is always the observation the next action is chosen from, and no step is ever
/// wasted on a reset. A learner must not bootstrap across the boundary from `obs[i]`: after
/// `terminated` the return ends there, and after `truncated` it is bootstrapped from the value
/// of `final_obs[i]`. In slots whose episode did not end, `final_obs[i]` is unspecified.
///
/// Buffers are row-major: copy `i`'s observation is `obs[i * obs_dim..(i + 1) * obs_dim]`
/// and its mask `masks[i * num_actions..(i + 1) * num_actions]`.
pub trait VecEnv {
    /// The number of copies N.
    fn num_envs(&self) -> usize;

    /// The length of every observation vector.
    fn obs_dim(&self) -> usize;

    /// The number of discrete actions.
    fn num_actions(&self) -> usize;

    /// Starts a new episode in every copy: fills `out.obs` and `out.masks`, zeroes the
    /// rewards and clears the flags. Episode seeds come from the environment's own seed
    /// streams, so successive resets start different episodes.
    fn reset(&mut self, out: &mut VecStep) -> Result<(), EnvError>;

    /// Takes `actions[i]` in copy `i` and fills `out` by the autoreset convention.
    fn step(&mut self, actions: &[usize], out: &mut VecStep) -> Result<(), EnvError>;
}

/// The buffers [`VecEnv::reset`] and [`VecEnv::step`] fill, one slot per copy.
#[derive(Clone, Debug, PartialEq)]
pub struct VecStep {
    /// `[N × obs_dim]`: the observation to act on next (a new episode's first where one ended).
    pub obs: Vec<f32>,
    /// `[N × num_actions]`: true where the action is legal in `obs`.
    pub masks: Vec<bool>,
    /// `[N]`: the reward of the last step.
    pub rewards: Vec<f32>,
    /// `[N]`: the last step ended the episode inside the MDP.
    pub terminated: Vec<bool>,
    /// `[N]`: the last step cut the episode short.
    pub truncated: Vec<bool>,
    /// `[N × obs_dim]`: the last observation of an episode that just ended; unspecified in
    /// other slots.
    pub final_obs: Vec<f32>,
}

impl VecStep {
    /// Zeroed buffers for `num_envs` copies.
    pub fn new(num_envs: usize, obs_dim: usize, num_actions: usize) -> Self {
        Self {
            obs: vec![0.0; num_envs * obs_dim],
            masks: vec![false; num_envs * num_actions],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
            final_obs: vec![0.0; num_envs * obs_dim],
        }
    }

    /// Buffers shaped for `env`.
    pub fn for_env(env: &(impl VecEnv + ?Sized)) -> Self {
        Self::new(env.num_envs(), env.obs_dim(), env.num_actions())
    }

    /// Whether copy `i`'s episode ended at the last step.
    pub fn done(&self, i: usize) -> bool {
        self.terminated[i] || self.truncated[i]
    }
}
