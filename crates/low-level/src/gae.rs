//! Generalized advantage estimation (Schulman et al., 2016), with time limits done right.
//!
//! δ_t = r_t + γ·V(s_{t+1}) − V(s_t) and Â_t = δ_t + γλ·Â_{t+1} within an episode. At an episode
//! boundary the recursion is cut (Â_{t+1} does not leak in from the next episode), and the
//! bootstrap V(s_{t+1}) is
//! - 0 after `terminated`: the return ends there;
//! - V(final observation) after `truncated`: the episode was cut from outside, so its return
//!   goes on (Pardo et al., 2018, "Time limits in reinforcement learning").
//!
//! After the rollout's last step, V(s_T) is the value of the observation the next rollout starts
//! from.

/// One rollout's inputs to GAE, every per-step slice `[n_steps × num_envs]`, step-major.
pub(crate) struct GaeInputs<'a> {
    /// The number of copies N.
    pub num_envs: usize,
    /// r_t.
    pub rewards: &'a [f32],
    /// V(s_t), as the rollout's network computed them.
    pub values: &'a [f32],
    /// The step ended the episode inside the MDP.
    pub terminated: &'a [bool],
    /// The step cut the episode short.
    pub truncated: &'a [bool],
    /// V(final observation) where `truncated`; ignored elsewhere.
    pub final_values: &'a [f32],
    /// `[N]`: V(s_T) of the observations after the rollout.
    pub last_values: &'a [f32],
}

/// The advantages Â_t and the value targets R_t = Â_t + V(s_t), each `[n_steps × N]`.
pub(crate) fn gae(inputs: &GaeInputs<'_>, gamma: f64, lambda: f64) -> (Vec<f32>, Vec<f32>) {
    let n = inputs.num_envs;
    let len = inputs.rewards.len();
    let mut advantages = vec![0.0f32; len];
    // Â_{t+1} per copy, carried backwards.
    let mut next_advantage = vec![0.0f64; n];
    for at in (0..len).rev() {
        let (t, i) = (at / n, at % n);
        let ended = inputs.terminated[at] || inputs.truncated[at];
        let next_value = if inputs.terminated[at] {
            0.0
        } else if inputs.truncated[at] {
            f64::from(inputs.final_values[at])
        } else if at + n < len {
            f64::from(inputs.values[(t + 1) * n + i])
        } else {
            f64::from(inputs.last_values[i])
        };
        let carried = if ended { 0.0 } else { next_advantage[i] };
        let delta =
            f64::from(inputs.rewards[at]) + gamma * next_value - f64::from(inputs.values[at]);
        next_advantage[i] = delta + gamma * lambda * carried;
        advantages[at] = next_advantage[i] as f32;
    }
    let returns = advantages
        .iter()
        .zip(inputs.values)
        .map(|(&a, &v)| a + v)
        .collect();
    (advantages, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((f64::from(*x) - y).abs() < 1e-5, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn one_episode_without_an_end_bootstraps_from_the_last_value() {
        // One copy, 3 steps, λ = 1: Â_t is the discounted return to go minus V.
        let (g, l) = (0.5, 1.0);
        let inputs = GaeInputs {
            num_envs: 1,
            rewards: &[1.0, 2.0, 3.0],
            values: &[0.5, 0.25, 1.0],
            terminated: &[false; 3],
            truncated: &[false; 3],
            final_values: &[0.0; 3],
            last_values: &[4.0],
        };
        let (adv, ret) = gae(&inputs, g, l);
        let r2 = 3.0 + g * 4.0;
        let r1 = 2.0 + g * r2;
        let r0 = 1.0 + g * r1;
        close(&ret, &[r0, r1, r2]);
        close(&adv, &[r0 - 0.5, r1 - 0.25, r2 - 1.0]);
    }

    #[test]
    fn lambda_zero_is_the_one_step_td_error() {
        let inputs = GaeInputs {
            num_envs: 1,
            rewards: &[1.0, 2.0],
            values: &[0.5, 0.25],
            terminated: &[false; 2],
            truncated: &[false; 2],
            final_values: &[0.0; 2],
            last_values: &[4.0],
        };
        let (adv, _) = gae(&inputs, 0.9, 0.0);
        close(&adv, &[1.0 + 0.9 * 0.25 - 0.5, 2.0 + 0.9 * 4.0 - 0.25]);
    }

    #[test]
    fn termination_stops_the_bootstrap_and_truncation_bootstraps_from_the_final_value() {
        // Two copies, two steps. Copy 0 terminates at t = 0; copy 1 is truncated at t = 0 with
        // V(final) = 10. Values of the new episodes' first observations (t = 1) are 7 and 8.
        let (g, l) = (0.9, 0.8);
        let inputs = GaeInputs {
            num_envs: 2,
            rewards: &[1.0, 1.0, 0.0, 0.0],
            values: &[0.5, 0.5, 7.0, 8.0],
            terminated: &[true, false, false, false],
            truncated: &[false, true, false, false],
            final_values: &[99.0, 10.0, 99.0, 99.0],
            last_values: &[2.0, 3.0],
        };
        let (adv, ret) = gae(&inputs, g, l);
        let a10 = 0.0 + g * 2.0 - 7.0;
        let a11 = 0.0 + g * 3.0 - 8.0;
        let a00 = 1.0 - 0.5; // no bootstrap, no carry from the next episode
        let a01 = 1.0 + g * 10.0 - 0.5; // bootstrap from the final observation, no carry
        close(&adv, &[a00, a01, a10, a11]);
        close(&ret, &[a00 + 0.5, a01 + 0.5, a10 + 7.0, a11 + 8.0]);
    }
}
