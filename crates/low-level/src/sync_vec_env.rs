//! [`SyncVecEnv`]: N copies of a [`LearningEnv`] stepped in turn on the calling thread.

use mead_abstraction::EnvError;
use mead_abstraction::rng::{ComponentRng, component_rng};
use rand_chacha::rand_core::Rng;

use crate::{LearningEnv, VecEnv, VecStep};

/// N copies of a [`LearningEnv`] stepped one after another, with the crate's autoreset
/// convention (see [`VecEnv`]).
///
/// Copy `i` draws the seed of each of its episodes from its own ChaCha stream
/// (`component_rng(seed, "low-level/env/{i}")`), so its episodes do not depend on when the
/// other copies reset, and the same run seed replays the same episodes.
#[derive(Debug)]
pub struct SyncVecEnv<E> {
    envs: Vec<E>,
    episode_seeds: Vec<ComponentRng>,
    obs_dim: usize,
    num_actions: usize,
}

impl<E: LearningEnv> SyncVecEnv<E> {
    /// Vectorises `envs` (at least one, all of one shape) under run seed `seed`.
    ///
    /// # Panics
    ///
    /// If `envs` is empty or the copies disagree on `obs_dim` or `num_actions` (a programmer
    /// error).
    pub fn new(envs: Vec<E>, seed: u64) -> Self {
        assert!(!envs.is_empty(), "a vectorised environment needs a copy");
        let (obs_dim, num_actions) = (envs[0].obs_dim(), envs[0].num_actions());
        assert!(
            envs.iter()
                .all(|e| e.obs_dim() == obs_dim && e.num_actions() == num_actions),
            "every copy must have the same observation size and action count"
        );
        let episode_seeds = (0..envs.len())
            .map(|i| component_rng(seed, &format!("low-level/env/{i}")))
            .collect();
        Self {
            envs,
            episode_seeds,
            obs_dim,
            num_actions,
        }
    }

    /// `num_envs` copies made by `make`, under run seed `seed`.
    pub fn from_fn(num_envs: usize, seed: u64, make: impl FnMut(usize) -> E) -> Self {
        Self::new((0..num_envs).map(make).collect(), seed)
    }

    /// The copies.
    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    fn reset_copy(&mut self, i: usize, out: &mut VecStep) -> Result<(), EnvError> {
        let seed = self.episode_seeds[i].next_u64();
        let (d, a) = (self.obs_dim, self.num_actions);
        self.envs[i].reset(
            seed,
            &mut out.obs[i * d..(i + 1) * d],
            &mut out.masks[i * a..(i + 1) * a],
        )
    }
}

impl<E: LearningEnv> VecEnv for SyncVecEnv<E> {
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn num_actions(&self) -> usize {
        self.num_actions
    }

    fn reset(&mut self, out: &mut VecStep) -> Result<(), EnvError> {
        for i in 0..self.envs.len() {
            self.reset_copy(i, out)?;
        }
        out.rewards.fill(0.0);
        out.terminated.fill(false);
        out.truncated.fill(false);
        Ok(())
    }

    fn step(&mut self, actions: &[usize], out: &mut VecStep) -> Result<(), EnvError> {
        assert_eq!(actions.len(), self.envs.len(), "one action per copy");
        let (d, a) = (self.obs_dim, self.num_actions);
        for (i, &action) in actions.iter().enumerate() {
            let outcome = self.envs[i].step(
                action,
                &mut out.obs[i * d..(i + 1) * d],
                &mut out.masks[i * a..(i + 1) * a],
            )?;
            out.rewards[i] = outcome.reward;
            out.terminated[i] = outcome.terminated;
            out.truncated[i] = outcome.truncated;
            if outcome.done() {
                out.final_obs[i * d..(i + 1) * d].copy_from_slice(&out.obs[i * d..(i + 1) * d]);
                self.reset_copy(i, out)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Outcome;

    /// Counts steps; the observation is [episode seed's low bit, step]; episodes last 3 steps
    /// and end truncated.
    struct Counter {
        seed: u64,
        t: u32,
    }

    impl LearningEnv for Counter {
        fn obs_dim(&self) -> usize {
            2
        }
        fn num_actions(&self) -> usize {
            2
        }
        fn reset(&mut self, seed: u64, obs: &mut [f32], mask: &mut [bool]) -> Result<(), EnvError> {
            (self.seed, self.t) = (seed, 0);
            obs.copy_from_slice(&[(seed & 1) as f32, 0.0]);
            mask.copy_from_slice(&[true, false]);
            Ok(())
        }
        fn step(
            &mut self,
            action: usize,
            obs: &mut [f32],
            mask: &mut [bool],
        ) -> Result<Outcome, EnvError> {
            self.t += 1;
            obs.copy_from_slice(&[(self.seed & 1) as f32, self.t as f32]);
            mask.copy_from_slice(&[true, true]);
            Ok(Outcome {
                reward: action as f32 + 10.0 * self.t as f32,
                terminated: false,
                truncated: self.t == 3,
            })
        }
    }

    #[test]
    fn an_ended_episode_reports_its_last_step_and_hands_over_the_next_first_observation() {
        let mut env = SyncVecEnv::from_fn(2, 5, |_| Counter { seed: 0, t: 0 });
        let mut out = VecStep::for_env(&env);
        env.reset(&mut out).unwrap();
        assert_eq!(out.masks, [true, false, true, false]);
        for t in 1..=2 {
            env.step(&[1, 0], &mut out).unwrap();
            assert_eq!((out.obs[1], out.obs[3]), (t as f32, t as f32));
            assert_eq!(out.truncated, [false, false]);
        }
        env.step(&[1, 0], &mut out).unwrap();
        assert_eq!(out.rewards, [31.0, 30.0]);
        assert_eq!(out.truncated, [true, true]);
        assert_eq!((out.final_obs[1], out.final_obs[3]), (3.0, 3.0));
        // The slots already hold the next episodes' first observations.
        assert_eq!((out.obs[1], out.obs[3]), (0.0, 0.0));
        assert_eq!(out.masks, [true, false, true, false]);
    }

    #[test]
    fn copies_draw_their_episode_seeds_from_their_own_streams() {
        let seeds = |run: u64| {
            let env = SyncVecEnv::from_fn(3, run, |_| Counter { seed: 0, t: 0 });
            let mut env = env;
            let mut out = VecStep::for_env(&env);
            env.reset(&mut out).unwrap();
            env.envs().iter().map(|e| e.seed).collect::<Vec<_>>()
        };
        assert_eq!(seeds(1), seeds(1));
        assert_ne!(seeds(1), seeds(2));
        let s = seeds(1);
        assert!(s[0] != s[1] && s[1] != s[2]);
    }
}
