//! Behaviour learning on a toy task: a counter 0..=3 that actions move up or down, seen as one
//! item whose attribute is the value. From v, the behaviours to v ± 1 can succeed; the others
//! cannot (the first change ends the transition).

use std::sync::Arc;

use mead_abstraction::{
    AbMdp, AbstractState, Attribute, Behaviour, Env, EnvError, Goal, Identity, Item, ObjectMap,
    PolicyInput, Step,
};
use mead_low_level::{
    BehaviourLearningEnv, FAILURE_REWARD, LearningEnv, Ppo, PpoConfig, SUCCESS_REWARD, SyncVecEnv,
};

/// Actions: 0 idles, 1 increments, 2 decrements (within 0..=3); episodes last 40 steps.
struct Counter {
    value: u32,
    steps: u32,
}

impl Env for Counter {
    type Obs = u32;
    type Info = ();
    fn num_actions(&self) -> usize {
        3
    }
    fn reset(&mut self, seed: u64) -> Result<(&u32, ()), EnvError> {
        (self.value, self.steps) = ((seed % 4) as u32, 0);
        Ok((&self.value, ()))
    }
    fn step(&mut self, action: usize) -> Result<Step<'_, u32, ()>, EnvError> {
        self.steps += 1;
        match action {
            1 => self.value = (self.value + 1).min(3),
            2 => self.value = self.value.saturating_sub(1),
            _ => {}
        }
        Ok(Step {
            obs: &self.value,
            reward: 0.0,
            terminated: false,
            truncated: self.steps >= 40,
            info: (),
        })
    }
    fn observation(&self) -> &u32 {
        &self.value
    }
}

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
        self.0 = AbstractState::new([Item::new(Identity(0), Attribute(*obs as u8))]);
        &self.0
    }
    fn state(&self) -> &AbstractState {
        &self.0
    }
}

/// The value one-hot, then the behaviour's new attribute one-hot.
struct Input;

impl PolicyInput<u32> for Input {
    fn dim(&self) -> usize {
        8
    }
    fn encode(&self, obs: &u32, b: &Behaviour, out: &mut [f32]) {
        out.fill(0.0);
        out[*obs as usize] = 1.0;
        out[4 + b.to.0 as usize] = 1.0;
    }
}

type Observed = mead_abstraction::Observed<Counter, CounterMap, Input>;

fn observed() -> Observed {
    let env = Counter { value: 0, steps: 0 };
    Observed::new(env, CounterMap(AbstractState::default()), Arc::new(Input))
}

fn learning_env(follow: f64) -> BehaviourLearningEnv<Observed> {
    BehaviourLearningEnv::new(observed(), 4).with_follow_through(follow)
}

#[test]
fn an_attempt_pays_plus_or_minus_one_when_its_transition_ends_and_the_episode_runs_on() {
    let mut env = learning_env(0.0);
    let (mut obs, mut mask) = (vec![0.0; 8], vec![false; 3]);
    env.reset(2, &mut obs, &mut mask).unwrap();
    assert_eq!(mask, [true; 3]);
    let b = *env.behaviour().unwrap();
    assert_eq!(
        b.item.attribute,
        Attribute(2),
        "the episode starts at seed % 4 = 2"
    );
    // Idling k = 4 steps ends the attempt unchanged: a failure, paid on the 4th step only.
    for t in 1..=4 {
        let out = env.step(0, &mut obs, &mut mask).unwrap();
        assert_eq!(out.terminated, t == 4, "step {t}");
        assert_eq!(out.reward, if t == 4 { FAILURE_REWARD } else { 0.0 });
    }
    // The next attempt starts where the last left off, whatever its seed.
    env.reset(7, &mut obs, &mut mask).unwrap();
    let b = *env.behaviour().unwrap();
    assert_eq!(b.item.attribute, Attribute(2));
    let action = match b.to.0 {
        3 => 1,
        1 => 2,
        _ => 0,
    };
    let out = env.step(action, &mut obs, &mut mask).unwrap();
    let possible = b.to.0 == 1 || b.to.0 == 3;
    if possible {
        assert!(out.terminated);
        assert_eq!(out.reward, SUCCESS_REWARD);
    }
    let (attempts, successes) = env.tally().total();
    assert_eq!(
        (attempts, successes),
        (1 + u64::from(possible), u64::from(possible))
    );
}

/// The counter, whose episode terminates when it reaches 3 with reward 1 (the task's event),
/// or at 0 with reward 0 (a death).
struct EndsAtThree(Counter);

impl Env for EndsAtThree {
    type Obs = u32;
    type Info = ();
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn reset(&mut self, seed: u64) -> Result<(&u32, ()), EnvError> {
        self.0.reset(seed)
    }
    fn step(&mut self, action: usize) -> Result<Step<'_, u32, ()>, EnvError> {
        let mut step = self.0.step(action)?;
        step.terminated = *step.obs == 3 || *step.obs == 0;
        step.reward = f64::from(u8::from(*step.obs == 3));
        Ok(step)
    }
    fn observation(&self) -> &u32 {
        self.0.observation()
    }
}

/// The rewards of 600 attempts on [`EndsAtThree`] with an ending penalty of 0.5 for ending the
/// episode at the goal (3) from `after` steps, by what happened.
fn ending_rewards(after: u64) -> std::collections::BTreeMap<&'static str, Vec<f32>> {
    let observed = mead_abstraction::Observed::new(
        EndsAtThree(Counter { value: 0, steps: 0 }),
        CounterMap(AbstractState::default()),
        Arc::new(Input),
    );
    // The goal: the counter at 3 (where the environment also pays its reward, unread).
    let goal = Goal::item(Item::new(Identity(0), Attribute(3)));
    let mut env = BehaviourLearningEnv::new(observed, 4).with_ending_penalty(0.5, after, goal);
    let (mut obs, mut mask) = (vec![0.0; 8], vec![false; 3]);
    let mut paid = std::collections::BTreeMap::<&str, Vec<f32>>::new();
    for seed in 0..600 {
        env.reset(seed, &mut obs, &mut mask).unwrap();
        let b = *env.behaviour().unwrap();
        let (from, to) = (b.item.attribute.0, b.to.0);
        // Step up (which ends the episode with the reward at 3), down (which ends it without at
        // 0), or idle, by the seed.
        let action = (seed % 3) as usize;
        let next = match action {
            1 => (from + 1).min(3),
            2 => from.saturating_sub(1),
            _ => from,
        };
        let out = (0..4)
            .map(|_| env.step(action, &mut obs, &mut mask).unwrap())
            .find(|o| o.terminated)
            .expect("an attempt ends within k = 4 steps");
        let case = match (next == to, next, next != from) {
            (true, _, _) => "success",
            (false, 3, _) => "failure that ended the episode with the reward",
            (false, 0, _) => "failure that ended the episode without it",
            (false, _, true) => "failure that changed the counter",
            (false, _, false) => "unchanged failure",
        };
        paid.entry(case).or_default().push(out.reward);
    }
    paid
}

#[test]
fn a_failure_that_ends_the_episode_pays_the_ending_penalty() {
    let paid = ending_rewards(0);
    let expected = [
        ("failure that changed the counter", FAILURE_REWARD),
        (
            "failure that ended the episode with the reward",
            FAILURE_REWARD - 0.5,
        ),
        ("failure that ended the episode without it", FAILURE_REWARD),
        ("success", SUCCESS_REWARD),
        ("unchanged failure", FAILURE_REWARD),
    ];
    for (case, reward) in expected {
        let rewards = paid.get(case).map_or(&[][..], Vec::as_slice);
        assert!(!rewards.is_empty(), "{case}: never met");
        assert!(rewards.iter().all(|&r| r == reward), "{case}: {rewards:?}");
    }
}

#[test]
fn the_ending_penalty_waits_for_its_step() {
    // Every attempt takes at most 4 steps, so 600 attempts stay below 10 000 steps.
    let paid = ending_rewards(10_000);
    let ended = &paid["failure that ended the episode with the reward"];
    assert!(ended.iter().all(|&r| r == FAILURE_REWARD), "{ended:?}");
}

#[test]
fn follow_through_proposes_the_changed_items_behaviours() {
    // One item only, so every proposal is "its": check instead that follow-through never
    // proposes a behaviour the state does not offer and that runs are deterministic.
    let run = || {
        let mut env = learning_env(1.0);
        let (mut obs, mut mask) = (vec![0.0; 8], vec![false; 3]);
        let mut seen = Vec::new();
        for seed in 0..20 {
            env.reset(seed, &mut obs, &mut mask).unwrap();
            let b = *env.behaviour().unwrap();
            seen.push(b);
            let up = b.to.0 > b.item.attribute.0;
            while !env
                .step(if up { 1 } else { 2 }, &mut obs, &mut mask)
                .unwrap()
                .terminated
            {}
        }
        seen
    };
    let a = run();
    assert_eq!(a, run());
    assert!(a.iter().all(|b| b.to != b.item.attribute));
}

/// The share of possible behaviours (one step up or down) among the last 500 of 1000
/// proposals, each attempted by an oracle that steps towards the behaviour's value (so the
/// possible ones always succeed; `possible_rate` 0.5).
fn possible_share(uniform_share: f64) -> f64 {
    let mut env = learning_env(0.0).with_success_weighting(uniform_share, 0.5);
    let (mut obs, mut mask) = (vec![0.0; 8], vec![false; 3]);
    let mut possible = 0;
    for seed in 0..1000 {
        env.reset(seed, &mut obs, &mut mask).unwrap();
        let b = *env.behaviour().unwrap();
        let (from, to) = (b.item.attribute.0, b.to.0);
        if seed >= 500 && from.abs_diff(to) == 1 {
            possible += 1;
        }
        let action = if to > from { 1 } else { 2 };
        while !env.step(action, &mut obs, &mut mask).unwrap().terminated {}
    }
    f64::from(possible) / 500.0
}

#[test]
fn success_weighting_moves_proposals_to_the_behaviours_that_can_succeed() {
    let uniform = possible_share(1.0);
    let weighted = possible_share(0.0);
    assert!((0.35..0.7).contains(&uniform), "uniform: {uniform}");
    assert!(weighted > 0.8, "weighted: {weighted} (uniform {uniform})");
}

#[test]
fn ppo_learns_the_behaviours_and_they_succeed_through_the_ab_mdp() {
    let mut vec_env = SyncVecEnv::from_fn(8, 3, |_| learning_env(0.5));
    let config = PpoConfig {
        n_steps: 32,
        learning_rate: 3e-3,
        gamma: 1.0,
        normalize_advantages: false,
        ent_coef: 0.0,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(config, 8, 3, 11).unwrap();
    ppo.train(&mut vec_env, 40_000, |_| {}).unwrap();
    let policy = Arc::new(ppo);
    let behaviours =
        mead_abstraction::LearnedBehaviours::new::<u32>(policy, Arc::new(Input), 3, 4, true, 0)
            .unwrap();
    let env = Counter { value: 0, steps: 0 };
    let mut abmdp = AbMdp::new(env, CounterMap(AbstractState::default()), behaviours, 4).unwrap();
    let (mut tries, mut wins) = (0, 0);
    for seed in 0..50 {
        abmdp.reset(seed).unwrap();
        while !abmdp.is_done() {
            let x = abmdp.state().clone();
            let v = x.items()[0].attribute.0;
            // Only the possible behaviours: one step up or down.
            for to in [v.wrapping_sub(1), v + 1].into_iter().filter(|&t| t <= 3) {
                if abmdp.is_done() || abmdp.state() != &x {
                    break;
                }
                let b = Behaviour::new(x.items()[0], Attribute(to));
                let step = abmdp.step(&b).unwrap();
                tries += 1;
                wins += u32::from(step.success);
            }
        }
    }
    let rate = f64::from(wins) / f64::from(tries);
    assert!(tries > 200, "{tries} attempts");
    assert!(
        rate > 0.95,
        "the learned behaviours succeed {rate:.3} of {tries} attempts"
    );
}
