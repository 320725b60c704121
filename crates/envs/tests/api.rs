//! The `Env` contract of the lite port: determinism, typed errors for bad calls, the terminal
//! snapshot.

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{Env, EnvError};
use mead_envs::minihack::{EndStatus, LiteEnv, NleObs, Task};

fn trajectory(task: Task, seed: u64, episodes: u64) -> Vec<(NleObs, f64, bool)> {
    let mut env = LiteEnv::new(task);
    let mut rng = component_rng(seed, "actions");
    let n = env.num_actions() as u32;
    let mut out = Vec::new();
    for ep in 0..episodes {
        let (obs, _) = env.reset(seed + ep).unwrap();
        out.push((obs.clone(), 0.0, false));
        loop {
            let step = env.step(below(&mut rng, n) as usize).unwrap();
            out.push((step.obs.clone(), step.reward, step.terminated));
            if step.done() {
                break;
            }
        }
    }
    out
}

#[test]
fn the_same_task_and_seed_give_identical_trajectories() {
    for task in Task::ALL {
        let a = trajectory(task, 42, 5);
        let b = trajectory(task, 42, 5);
        assert!(a.len() > 100, "{task:?}");
        assert!(a == b, "{task:?}: two runs with the same seed differ");
        let c = trajectory(task, 43, 5);
        assert!(a != c, "{task:?}: another seed gives the same trajectory");
    }
}

#[test]
fn an_action_out_of_range_is_a_typed_error_naming_the_range() {
    let mut env = LiteEnv::new(Task::FreezeWand);
    env.reset(1).unwrap();
    let err = env.step(11).unwrap_err();
    assert!(matches!(
        err,
        EnvError::ActionOutOfRange {
            action: 11,
            num_actions: 11
        }
    ));
    assert!(err.to_string().contains("0..11"), "{err}");
    // The episode is untouched and goes on.
    assert!(env.step(0).is_ok());
}

#[test]
fn stepping_before_reset_or_after_the_end_is_a_typed_error() {
    let mut env = LiteEnv::new(Task::LevitateBoots);
    assert!(matches!(env.step(0), Err(EnvError::NotReset)));
    env.reset(3).unwrap();
    let mut steps = 0;
    loop {
        steps += 1;
        // PICKUP on an empty square takes no time: the episode runs into the 250-step limit.
        if env.step(8).unwrap().done() {
            break;
        }
    }
    assert_eq!(steps, 250);
    let err = env.step(0).unwrap_err();
    assert!(
        matches!(err, EnvError::EpisodeFinished { steps: 250 }),
        "{err}"
    );
    assert!(err.to_string().contains("reset"), "{err}");
    assert!(env.reset(4).is_ok());
}

#[test]
fn the_time_limit_terminates_like_the_real_game() {
    let mut env = LiteEnv::new(Task::FreezeWand);
    env.reset(5).unwrap();
    let mut last = None;
    for _ in 0..250 {
        let step = env.step(8).unwrap();
        last = Some((
            step.reward,
            step.terminated,
            step.truncated,
            step.info.end_status,
            step.obs.snapshot,
        ));
    }
    // terminated, not truncated; end_status −1; a no-time step still pays −0.01.
    assert_eq!(last, Some((-0.01, true, false, EndStatus::Aborted, true)));
}

#[test]
fn a_successful_use_ends_with_the_real_final_state() {
    use mead_envs::minihack::expert::{DirRule, Expert};
    let task = Task::LevitatePotion;
    let mut env = LiteEnv::new(task);
    let mut expert = Expert::new(task, DirRule::Best, 0);
    for seed in 0..20 {
        let (obs, _) = env.reset(seed).unwrap();
        assert!(expert.reset(obs));
        loop {
            let step = env.step(expert.act(env.observation())).unwrap();
            if step.done() {
                assert_eq!(step.reward, 1.0);
                let obs = step.obs;
                assert!(obs.snapshot);
                assert_eq!(obs.message(), "You start to float in the air!");
                assert!(obs.levitating());
                assert_ne!(obs.hero(), (0, 0), "the snapshot, not NLE's garbage frame");
                break;
            }
        }
    }
}
