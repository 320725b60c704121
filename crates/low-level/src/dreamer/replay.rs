//! Dreamer's replay: every environment copy's steps in order, sampled as uniformly drawn
//! sequences of `batch_length` consecutive steps of one copy (sequences may cross episode
//! boundaries; the world model resets its state at each episode's first step).

use mead_abstraction::rng::{ComponentRng, below};

/// No action led to this step (an episode's first).
const NO_ACTION: u32 = u32::MAX;

/// One copy's steps, oldest first.
#[derive(Clone, Debug, Default)]
struct Stream {
    obs: Vec<f32>,
    masks: Vec<bool>,
    /// The action taken in the step before, `NO_ACTION` at an episode's first step.
    prev_actions: Vec<u32>,
    rewards: Vec<f32>,
    /// 0 where the step ended the episode inside the MDP (terminated), else 1.
    conts: Vec<f32>,
    firsts: Vec<bool>,
}

impl Stream {
    fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Drops the `n` oldest steps.
    fn drop_front(&mut self, n: usize, obs_dim: usize, num_actions: usize) {
        self.obs.drain(..n * obs_dim);
        self.masks.drain(..n * num_actions);
        self.prev_actions.drain(..n);
        self.rewards.drain(..n);
        self.conts.drain(..n);
        self.firsts.drain(..n);
    }
}

/// One step as it goes into the replay.
pub(crate) struct ReplayStep<'a> {
    pub obs: &'a [f32],
    pub mask: &'a [bool],
    pub prev_action: Option<usize>,
    pub reward: f32,
    pub terminated: bool,
    pub first: bool,
}

/// A sampled batch, `[B, T]` row-major (row b·T + t).
#[derive(Clone, Debug)]
pub(crate) struct Batch {
    pub rows: usize,
    pub obs: Vec<f32>,
    /// 1.0 where legal.
    pub masks: Vec<f32>,
    /// One-hot of the previous action, zeros at a first step.
    pub prev_actions: Vec<f32>,
    pub rewards: Vec<f32>,
    pub conts: Vec<f32>,
    /// An episode's first step, or the first of a sampled sequence.
    pub firsts: Vec<bool>,
}

/// The replay of every copy.
#[derive(Clone, Debug)]
pub(crate) struct Replay {
    streams: Vec<Stream>,
    obs_dim: usize,
    num_actions: usize,
    /// Steps per copy kept.
    capacity: usize,
}

impl Replay {
    pub fn new(copies: usize, obs_dim: usize, num_actions: usize, capacity: usize) -> Self {
        Self {
            streams: vec![Stream::default(); copies],
            obs_dim,
            num_actions,
            capacity: (capacity / copies.max(1)).max(1),
        }
    }

    /// Steps held in all.
    pub fn len(&self) -> usize {
        self.streams.iter().map(Stream::len).sum()
    }

    /// Appends copy `copy`'s next step.
    pub fn push(&mut self, copy: usize, step: ReplayStep<'_>) {
        let s = &mut self.streams[copy];
        s.obs.extend_from_slice(step.obs);
        s.masks.extend_from_slice(step.mask);
        s.prev_actions
            .push(step.prev_action.map_or(NO_ACTION, |a| a as u32));
        s.rewards.push(step.reward);
        s.conts.push(if step.terminated { 0.0 } else { 1.0 });
        s.firsts.push(step.first);
        // Drop in chunks, so the copying is amortised.
        let slack = (self.capacity / 8).max(1);
        if s.len() > self.capacity + slack {
            let excess = s.len() - self.capacity;
            s.drop_front(excess, self.obs_dim, self.num_actions);
        }
    }

    /// Appends copy `copy`'s first step of an episode: observation `obs` with `mask`, no
    /// previous action, no reward.
    pub fn push_first(&mut self, copy: usize, obs: &[f32], mask: &[bool]) {
        self.push(
            copy,
            ReplayStep {
                obs,
                mask,
                prev_action: None,
                reward: 0.0,
                terminated: false,
                first: true,
            },
        );
    }

    /// Whether a sequence of `length` steps can be drawn.
    pub fn ready(&self, length: usize) -> bool {
        self.streams.iter().any(|s| s.len() >= length)
    }

    /// `batch` sequences of `length` steps, each start uniform over all the sequences held.
    pub fn sample(&self, batch: usize, length: usize, rng: &mut ComponentRng) -> Batch {
        let starts: Vec<usize> = self
            .streams
            .iter()
            .map(|s| (s.len() + 1).saturating_sub(length))
            .collect();
        let total: usize = starts.iter().sum();
        assert!(total > 0, "sample needs a sequence (check `ready` first)");
        let (d, a) = (self.obs_dim, self.num_actions);
        let rows = batch * length;
        let mut out = Batch {
            rows,
            obs: Vec::with_capacity(rows * d),
            masks: Vec::with_capacity(rows * a),
            prev_actions: vec![0.0; rows * a],
            rewards: Vec::with_capacity(rows),
            conts: Vec::with_capacity(rows),
            firsts: Vec::with_capacity(rows),
        };
        for b in 0..batch {
            let mut pick = draw(rng, total);
            let copy = starts
                .iter()
                .position(|&n| {
                    if pick < n {
                        true
                    } else {
                        pick -= n;
                        false
                    }
                })
                .expect("pick < total");
            let s = &self.streams[copy];
            for (t, i) in (pick..pick + length).enumerate() {
                let row = b * length + t;
                out.obs.extend_from_slice(&s.obs[i * d..(i + 1) * d]);
                out.masks.extend(
                    s.masks[i * a..(i + 1) * a]
                        .iter()
                        .map(|&m| f32::from(u8::from(m))),
                );
                let first = t == 0 || s.firsts[i];
                if !first && s.prev_actions[i] != NO_ACTION {
                    out.prev_actions[row * a + s.prev_actions[i] as usize] = 1.0;
                }
                out.rewards.push(s.rewards[i]);
                out.conts.push(s.conts[i]);
                out.firsts.push(first);
            }
        }
        out
    }
}

/// Uniform in `0..n` (n may exceed u32).
fn draw(rng: &mut ComponentRng, n: usize) -> usize {
    if let Ok(small) = u32::try_from(n) {
        below(rng, small) as usize
    } else {
        (mead_abstraction::rng::unit(rng) * n as f64) as usize % n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    fn step(obs: &[f32], first: bool, prev: Option<usize>) -> ReplayStep<'_> {
        ReplayStep {
            obs,
            mask: &[true, false],
            prev_action: prev,
            reward: obs[0],
            terminated: false,
            first,
        }
    }

    #[test]
    fn sequences_are_consecutive_steps_of_one_copy_and_old_steps_go() {
        let mut r = Replay::new(2, 1, 2, 40);
        for i in 0..30 {
            r.push(0, step(&[i as f32], i == 0, (i > 0).then_some(1)));
            r.push(1, step(&[100.0 + i as f32], i == 0, (i > 0).then_some(0)));
        }
        // 20 kept per copy, plus the slack before a drop.
        assert!(r.len() <= 2 * 22, "{}", r.len());
        let batch = r.sample(16, 5, &mut component_rng(0, "t"));
        for seq in batch.obs.chunks_exact(5) {
            for w in seq.windows(2) {
                assert_eq!(w[1], w[0] + 1.0, "{seq:?}");
            }
        }
        // A sequence's first step carries no previous action.
        for (row, first) in batch.firsts.iter().enumerate() {
            let onehot = &batch.prev_actions[row * 2..row * 2 + 2];
            assert_eq!(*first, onehot == [0.0, 0.0], "row {row}");
        }
        assert!(batch.firsts.iter().step_by(5).all(|&f| f));
    }
}
