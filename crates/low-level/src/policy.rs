//! Acting with a learner: the masked policy's probabilities, values and actions for batches
//! of observations.

use mead_abstraction::BehaviourPolicy;
use mead_abstraction::rng::ComponentRng;

use crate::rollout::{policy_and_values, sample_action};
use crate::{Ppo, PpoError};

/// What [`Ppo::evaluate`] returns for a batch of observations.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyOutput {
    /// `[B × num_actions]`: π(a | s) over the masked distribution (exactly 0 where masked).
    pub probs: Vec<f32>,
    /// `[B]`: V(s).
    pub values: Vec<f32>,
}

impl Ppo {
    /// π(· | s) over the masked distribution and V(s) for a batch of `B` observations
    /// (`obs` is `[B × obs_dim]`, `masks` `[B × num_actions]`, true where legal).
    pub fn evaluate(&self, obs: &[f32], masks: &[bool]) -> Result<PolicyOutput, PpoError> {
        if self.check_batch(obs, masks)? == 0 {
            return Ok(PolicyOutput {
                probs: Vec::new(),
                values: Vec::new(),
            });
        }
        let (log_probs, values) = policy_and_values(
            self.inference(),
            obs,
            masks,
            self.obs_dim(),
            self.num_actions(),
        );
        // Masked entries are exp(≈ −1e9) = 0 by the network itself; no host-side fix-up, so
        // a network that ignored the mask would show it here.
        let probs = log_probs.iter().map(|&l| l.exp()).collect();
        Ok(PolicyOutput { probs, values })
    }

    /// One action per observation, drawn from the masked policy with `rng` (never a masked
    /// action).
    pub fn sample_actions(
        &self,
        obs: &[f32],
        masks: &[bool],
        rng: &mut ComponentRng,
    ) -> Result<Vec<usize>, PpoError> {
        if self.check_batch(obs, masks)? == 0 {
            return Ok(Vec::new());
        }
        let a = self.num_actions();
        let (log_probs, _) = policy_and_values(self.inference(), obs, masks, self.obs_dim(), a);
        log_probs
            .chunks_exact(a)
            .zip(masks.chunks_exact(a))
            .enumerate()
            .map(|(row, (lp, mask))| {
                sample_action(lp, mask, rng).ok_or(PpoError::NoLegalAction { env: row })
            })
            .collect()
    }

    /// The most probable legal action of each observation (ties go to the lowest index).
    pub fn greedy_actions(&self, obs: &[f32], masks: &[bool]) -> Result<Vec<usize>, PpoError> {
        let a = self.num_actions();
        let out = self.evaluate(obs, masks)?;
        out.probs
            .chunks_exact(a)
            .zip(masks.chunks_exact(a))
            .enumerate()
            .map(|(row, (probs, mask))| {
                (0..a)
                    .filter(|&i| mask[i])
                    .fold(None, |best: Option<usize>, i| match best {
                        Some(b) if probs[b] >= probs[i] => Some(b),
                        _ => Some(i),
                    })
                    .ok_or(PpoError::NoLegalAction { env: row })
            })
            .collect()
    }

    /// The number of rows of a batch, checking both buffers' lengths and the masks.
    fn check_batch(&self, obs: &[f32], masks: &[bool]) -> Result<usize, PpoError> {
        let rows = obs.len() / self.obs_dim();
        if !obs.len().is_multiple_of(self.obs_dim()) {
            return Err(PpoError::BatchShape(format!(
                "{} observation values are not whole rows of obs_dim = {}",
                obs.len(),
                self.obs_dim()
            )));
        }
        if masks.len() != rows * self.num_actions() {
            return Err(PpoError::BatchShape(format!(
                "{rows} observations need {} mask values ({} actions each), got {}",
                rows * self.num_actions(),
                self.num_actions(),
                masks.len()
            )));
        }
        if let Some(row) = masks
            .chunks_exact(self.num_actions())
            .position(|m| !m.contains(&true))
        {
            return Err(PpoError::NoLegalAction { env: row });
        }
        Ok(rows)
    }
}

/// A trained learner is a behaviour policy π(s, b) over every action (paper §4.4): the
/// observation is the encoding of (s, b), and no action is masked.
impl BehaviourPolicy for Ppo {
    fn input_dim(&self) -> usize {
        self.obs_dim()
    }

    fn num_actions(&self) -> usize {
        Ppo::num_actions(self)
    }

    fn act(&self, input: &[f32], greedy: bool, rng: &mut ComponentRng) -> usize {
        let mask = vec![true; Ppo::num_actions(self)];
        let actions = if greedy {
            self.greedy_actions(input, &mask)
        } else {
            self.sample_actions(input, &mask, rng)
        };
        actions.expect("an input of input_dim() values with every action legal")[0]
    }
}
