//! The standard probe environments for debugging an actor-critic learner (Andy Jones,
//! "Debugging RL, Without the Agonizing Pain"), plus one for action masks.
//!
//! Each probe isolates one part of the learner, so a learner that fails a probe has a bug in
//! that part:
//!
//! | probe | actions | observation | reward | what must be learned |
//! |---|---|---|---|---|
//! | [`ConstantReward`] | 1 | 0 | +1, 1-step episodes | V = 1: the value loss and optimiser work |
//! | [`ObsDependentReward`] | 1 | ±1 at random | = obs, 1 step | V(±1) = ±1: values depend on the observation |
//! | [`DiscountedReward`] | 1 | 0 then 1 | +1 at the end of 2 steps | V(0) = γ, V(1) = 1: discounting and bootstrapping |
//! | [`ActionReward`] | 2 | 0 | +1 for action 0, −1 else | π(0) → 1: the policy gradient has the right sign |
//! | [`ObsActionReward`] | 2 | ±1 at random | +1 if the action matches the obs, −1 else | π conditions on the observation |
//! | [`MaskedReward`] | 2 | ±1 at random | action 1 pays +1 but is masked out when obs = −1 | masked actions are never taken |
//! | [`TruncatedReward`] | 1 | 0 | +1, 1-step episodes cut by a time limit | V = 1/(1 − γ): truncation bootstraps |
//!
//! Every episode ends `terminated` except in [`TruncatedReward`], where every episode is
//! `truncated`. Random observations are drawn from the episode seed, so the probes are
//! deterministic given their seeds.

use mead_abstraction::EnvError;
use mead_abstraction::rng::component_rng;
use rand_chacha::rand_core::Rng;

use crate::{LearningEnv, Outcome};

/// Where a probe episode is: steps taken, and whether it has started or ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Clock {
    /// No `reset` yet.
    #[default]
    NotReset,
    /// `t` steps into the episode.
    Running(u32),
    /// The episode ended after this many steps.
    Finished(u32),
}

impl Clock {
    /// Checks that a step is allowed, and returns the step index within the episode.
    fn before_step(&self, action: usize, num_actions: usize) -> Result<u32, EnvError> {
        if action >= num_actions {
            return Err(EnvError::ActionOutOfRange {
                action,
                num_actions,
            });
        }
        match *self {
            Clock::NotReset => Err(EnvError::NotReset),
            Clock::Finished(steps) => Err(EnvError::EpisodeFinished { steps }),
            Clock::Running(t) => Ok(t),
        }
    }

    /// Records the step at index `t`; the episode ends after it if `last`.
    fn after_step(&mut self, t: u32, last: bool) {
        *self = if last {
            Clock::Finished(t + 1)
        } else {
            Clock::Running(t + 1)
        };
    }
}

/// ±1 drawn from the episode seed.
fn random_sign(seed: u64) -> f32 {
    if component_rng(seed, "low-level/probe").next_u32() & 1 == 0 {
        -1.0
    } else {
        1.0
    }
}

/// The terminal outcome of a one-step episode paying `reward`.
fn terminal(reward: f32) -> Outcome {
    Outcome {
        reward,
        terminated: true,
        truncated: false,
    }
}

/// Probe 1: one action, observation 0, reward +1, one-step episodes. The value must learn 1.
#[derive(Clone, Debug, Default)]
pub struct ConstantReward {
    clock: Clock,
}

impl LearningEnv for ConstantReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        1
    }
    fn reset(&mut self, _seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        obs[0] = 0.0;
        mask[0] = true;
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 1)?;
        self.clock.after_step(t, true);
        obs[0] = 0.0;
        mask[0] = true;
        Ok(terminal(1.0))
    }
}

/// Probe 2: one action, observation ±1 at random, reward equal to the observation, one-step
/// episodes. The value must learn V(±1) = ±1.
#[derive(Clone, Debug, Default)]
pub struct ObsDependentReward {
    clock: Clock,
    sign: f32,
}

impl LearningEnv for ObsDependentReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        self.sign = random_sign(seed);
        obs[0] = self.sign;
        mask[0] = true;
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 1)?;
        self.clock.after_step(t, true);
        obs[0] = self.sign;
        mask[0] = true;
        Ok(terminal(self.sign))
    }
}

/// Probe 3: one action, two-step episodes observing 0 then 1, reward 0 then +1. The value must
/// learn V(1) = 1 and V(0) = γ: discounting, and bootstrapping within an episode.
#[derive(Clone, Debug, Default)]
pub struct DiscountedReward {
    clock: Clock,
}

impl LearningEnv for DiscountedReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        1
    }
    fn reset(&mut self, _seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        obs[0] = 0.0;
        mask[0] = true;
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 1)?;
        let last = t == 1;
        self.clock.after_step(t, last);
        obs[0] = 1.0;
        mask[0] = true;
        Ok(Outcome {
            reward: if last { 1.0 } else { 0.0 },
            terminated: last,
            truncated: false,
        })
    }
}

/// Probe 4: two actions, observation 0, reward +1 for action 0 and −1 for action 1, one-step
/// episodes. The policy must come to prefer action 0.
#[derive(Clone, Debug, Default)]
pub struct ActionReward {
    clock: Clock,
}

impl LearningEnv for ActionReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, _seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        obs[0] = 0.0;
        mask.fill(true);
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 2)?;
        self.clock.after_step(t, true);
        obs[0] = 0.0;
        mask.fill(true);
        Ok(terminal(if action == 0 { 1.0 } else { -1.0 }))
    }
}

/// Probe 5: two actions, observation ±1 at random, reward +1 if the action matches the
/// observation (action 0 for −1, action 1 for +1) and −1 otherwise, one-step episodes. The
/// policy must condition on the observation.
#[derive(Clone, Debug, Default)]
pub struct ObsActionReward {
    clock: Clock,
    sign: f32,
}

impl ObsActionReward {
    /// The action that pays +1 when observing `obs`.
    pub fn best_action(obs: f32) -> usize {
        usize::from(obs > 0.0)
    }
}

impl LearningEnv for ObsActionReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        self.sign = random_sign(seed);
        obs[0] = self.sign;
        mask.fill(true);
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 2)?;
        self.clock.after_step(t, true);
        obs[0] = self.sign;
        mask.fill(true);
        let matched = action == Self::best_action(self.sign);
        Ok(terminal(if matched { 1.0 } else { -1.0 }))
    }
}

/// Probe 6 (action masks): two actions, observation ±1 at random, one-step episodes. Action 1
/// pays +1 and action 0 pays 0, but when the observation is −1 action 1 is masked out.
///
/// A learner must take action 1 when it may (obs = +1) and never take it when it is masked.
/// The probe does not refuse a masked action: it pays the tempting +1 and counts a
/// [`violation`](Self::violations), so a learner that ignores masks is caught by the count,
/// and rewarded for the bug, which the learned policy then shows.
#[derive(Clone, Debug, Default)]
pub struct MaskedReward {
    clock: Clock,
    sign: f32,
    violations: u64,
}

impl MaskedReward {
    /// The number of masked actions taken over the probe's life.
    pub fn violations(&self) -> u64 {
        self.violations
    }

    fn write(&self, obs: &mut [f32], mask: &mut [bool]) {
        obs[0] = self.sign;
        mask[0] = true;
        mask[1] = self.sign > 0.0;
    }
}

impl LearningEnv for MaskedReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        self.sign = random_sign(seed);
        self.write(obs, mask);
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 2)?;
        self.clock.after_step(t, true);
        if action == 1 && self.sign < 0.0 {
            self.violations += 1;
        }
        self.write(obs, mask);
        Ok(terminal(if action == 1 { 1.0 } else { 0.0 }))
    }
}

/// Probe 7 (time limits): one action, observation 0, reward +1, and every episode is cut
/// after one step by a time limit (`truncated`, not `terminated`). The return goes on past the
/// cut, so the value must learn V = 1 + γV = 1/(1 − γ), not the 1 of a terminal step.
#[derive(Clone, Debug, Default)]
pub struct TruncatedReward {
    clock: Clock,
}

impl LearningEnv for TruncatedReward {
    fn obs_dim(&self) -> usize {
        1
    }
    fn num_actions(&self) -> usize {
        1
    }
    fn reset(&mut self, _seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
        self.clock = Clock::Running(0);
        obs[0] = 0.0;
        mask[0] = true;
        Ok(())
    }
    fn step(
        &mut self,
        action: usize,
        obs: &mut [f32],
        mask: &mut [bool],
    ) -> Result<Outcome, EnvError> {
        let t = self.clock.before_step(action, 1)?;
        self.clock.after_step(t, true);
        obs[0] = 0.0;
        mask[0] = true;
        Ok(Outcome {
            reward: 1.0,
            terminated: false,
            truncated: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(env: &mut impl LearningEnv, seed: u64, actions: &[usize]) -> Vec<(f32, Outcome)> {
        let (mut obs, mut mask) = (vec![0.0; env.obs_dim()], vec![false; env.num_actions()]);
        env.reset(seed, &mut obs, &mut mask).unwrap();
        actions
            .iter()
            .map(|&a| {
                let before = obs[0];
                (before, env.step(a, &mut obs, &mut mask).unwrap())
            })
            .collect()
    }

    #[test]
    fn the_discounted_probe_pays_only_at_the_end_of_two_steps() {
        let steps = run(&mut DiscountedReward::default(), 0, &[0, 0]);
        assert_eq!(steps[0], (0.0, Outcome::default()));
        assert_eq!(steps[1], (1.0, terminal(1.0)));
    }

    #[test]
    fn random_observations_cover_both_signs_and_follow_the_seed() {
        let signs: Vec<f32> = (0..64).map(random_sign).collect();
        assert!(signs.contains(&1.0) && signs.contains(&-1.0));
        assert_eq!(signs, (0..64).map(random_sign).collect::<Vec<_>>());
        let mut env = ObsDependentReward::default();
        let steps = run(&mut env, 5, &[0]);
        assert_eq!(steps[0].1.reward, steps[0].0);
    }

    #[test]
    fn the_mask_probe_masks_the_paying_action_on_minus_one_and_counts_violations() {
        let mut env = MaskedReward::default();
        let (mut obs, mut mask) = ([0.0], [false; 2]);
        let seed = (0..).find(|&s| random_sign(s) < 0.0).unwrap();
        env.reset(seed, &mut obs, &mut mask).unwrap();
        assert_eq!((obs, mask), ([-1.0], [true, false]));
        assert_eq!(env.step(1, &mut obs, &mut mask).unwrap().reward, 1.0);
        assert_eq!(env.violations(), 1);
    }

    #[test]
    fn probes_refuse_bad_calls() {
        let mut env = ActionReward::default();
        let (mut obs, mut mask) = ([0.0], [false; 2]);
        assert!(matches!(
            env.step(0, &mut obs, &mut mask),
            Err(EnvError::NotReset)
        ));
        env.reset(0, &mut obs, &mut mask).unwrap();
        assert!(matches!(
            env.step(2, &mut obs, &mut mask),
            Err(EnvError::ActionOutOfRange { action: 2, .. })
        ));
        env.step(0, &mut obs, &mut mask).unwrap();
        assert!(matches!(
            env.step(0, &mut obs, &mut mask),
            Err(EnvError::EpisodeFinished { steps: 1 })
        ));
    }
}
