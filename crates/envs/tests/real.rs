//! The real MiniHack through the bridge: every task runs, faults are typed errors within
//! bounded time, and the lite port matches the real game (expert rates and lock-step frames).
//!
//! These tests need a Python with `nle` and `minihack` (`cargo xtask setup-minihack`). Where
//! there is none they print why and pass, unless `MEAD_REQUIRE_REAL=1` (CI sets it), which
//! makes a missing real game a failure.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{Env, EnvError};
use mead_envs::minihack::expert::DirRule;
use mead_envs::minihack::glyphs::TaskObject;
use mead_envs::minihack::lite::{RANDOM_OUTCOMES, Scenario};
use mead_envs::minihack::nle::{BridgeError, NleConfig, NleEnv};
use mead_envs::minihack::{LiteEnv, NleObs, Task, rollout};

/// The real game of `task`, or `None` (with the reason printed) when it cannot run here.
fn real(task: Task) -> Option<NleEnv> {
    real_with(task, NleConfig::default())
}

/// [`real`] with `config`: with `MEAD_REQUIRE_REAL` set, a game that cannot start fails the
/// test instead of skipping it.
fn real_with(task: Task, config: NleConfig) -> Option<NleEnv> {
    match NleEnv::new(task, config) {
        Ok(env) => Some(env),
        Err(e) if std::env::var_os("MEAD_REQUIRE_REAL").is_none() => {
            eprintln!("skipping: the real MiniHack is not available here ({e})");
            None
        }
        Err(e) => panic!("MEAD_REQUIRE_REAL is set, but the real MiniHack cannot start: {e}"),
    }
}

fn fake_bridge(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mead-fake-bridge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.py"));
    std::fs::write(&path, body).unwrap();
    path
}

/// A fake bridge that answers HELLO with `reply` (a JSON object), then nothing.
fn hello_replying(name: &str, reply: &str) -> PathBuf {
    fake_bridge(
        name,
        &format!(
            "import struct, sys\nsys.stdin.readline()\np = b'{reply}'\nsys.stdout.buffer.write(struct.pack('<IBI', 0x4D48424B, 1, len(p)) + p)\nsys.stdout.buffer.flush()\nsys.stdin.readline()\n"
        ),
    )
}

fn python() -> Option<PathBuf> {
    // The real game decides whether the fault tests can use a working Python.
    real(Task::FreezeWand).map(|_| mead_envs::minihack::nle::find_python(None).0)
}

#[test]
fn every_task_starts_and_steps_on_the_real_game() {
    for task in Task::ALL {
        let Some(mut env) = real(task) else { return };
        let mut rng = component_rng(1, "real-steps");
        let (obs, _) = env.reset(7).unwrap();
        assert_eq!(obs.time(), 1, "{task:?}");
        assert!(
            task.room().contains(obs.hero().0, obs.hero().1),
            "{task:?}: {obs:?}"
        );
        for _ in 0..30 {
            let step = env
                .step(below(&mut rng, env.num_actions() as u32) as usize)
                .unwrap();
            if step.done() {
                break;
            }
        }
        let err = env.step(env.num_actions()).unwrap_err();
        assert!(matches!(err, EnvError::ActionOutOfRange { .. }), "{err}");
    }
}

#[test]
fn the_same_seed_gives_the_same_real_episode() {
    let Some(mut env) = real(Task::FreezeRandom) else {
        return;
    };
    let run = |env: &mut NleEnv| {
        let mut frames: Vec<NleObs> = vec![env.reset(42).unwrap().0.clone()];
        let mut rng = component_rng(2, "real-steps");
        for _ in 0..40 {
            let step = env.step(below(&mut rng, 12) as usize).unwrap();
            frames.push(step.obs.clone());
            if step.done() {
                break;
            }
        }
        frames
    };
    assert!(run(&mut env) == run(&mut env));
}

#[test]
fn faults_are_typed_errors_within_bounded_time() {
    // No such Python: the spawn fails at once, naming it.
    let missing = NleConfig {
        python: Some("/nonexistent/python3".into()),
        ..NleConfig::default()
    };
    let err = NleEnv::new(Task::FreezeWand, missing).unwrap_err();
    assert!(matches!(err, BridgeError::Spawn { .. }), "{err}");
    assert!(err.to_string().contains("/nonexistent/python3"), "{err}");

    let Some(python) = python() else { return };
    let config = |script: PathBuf| NleConfig {
        python: Some(python.clone()),
        script: Some(script),
        start_timeout: Duration::from_secs(2),
        step_timeout: Duration::from_secs(2),
    };
    // Another protocol version.
    let script = hello_replying(
        "protocol",
        r#"{"protocol": 99, "nle": "1.3.0", "minihack": "1.0.2"}"#,
    );
    let err = NleEnv::new(Task::FreezeWand, config(script)).unwrap_err();
    assert!(matches!(err, BridgeError::Protocol { .. }), "{err}");
    assert!(err.to_string().contains("99"), "{err}");
    // A Python without nle.
    let script = hello_replying(
        "missing",
        r#"{"protocol": 1, "nle": null, "minihack": null}"#,
    );
    let err = NleEnv::new(Task::FreezeWand, config(script)).unwrap_err();
    assert!(matches!(err, BridgeError::Missing { .. }), "{err}");
    // A bridge that never answers: killed after the timeout.
    let script = fake_bridge("hang", "import time\ntime.sleep(3600)\n");
    let t = Instant::now();
    let err = NleEnv::new(Task::FreezeWand, config(script)).unwrap_err();
    assert!(matches!(err, BridgeError::Timeout { .. }), "{err}");
    assert!(t.elapsed() < Duration::from_secs(10));
    // A bridge that dies: the error carries its last words.
    let script = fake_bridge(
        "crash",
        "import sys\nsys.stderr.write('boom: no game here\\n')\nsys.exit(3)\n",
    );
    let err = NleEnv::new(Task::FreezeWand, config(script))
        .unwrap_err()
        .to_string();
    assert!(err.contains("died") && err.contains("boom"), "{err}");
}

fn kill(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {signal} {pid}");
}

#[test]
fn a_process_killed_mid_episode_interrupts_it_and_the_next_reset_recovers() {
    let Some(mut env) = real(Task::FreezeWand) else {
        return;
    };
    env.reset(3).unwrap();
    env.step(0).unwrap();
    kill(env.pid().unwrap(), "-9");
    let t = Instant::now();
    let err = env.step(1).unwrap_err();
    assert!(matches!(err, EnvError::Interrupted { .. }), "{err}");
    assert!(t.elapsed() < Duration::from_secs(10));
    assert!(matches!(env.step(1), Err(EnvError::EpisodeFinished { .. })));
    let (obs, _) = env.reset(3).unwrap();
    assert_eq!(obs.time(), 1);
    assert_eq!(env.restarts(), 1);
    env.step(0).unwrap();
}

#[test]
fn a_hung_process_times_out_mid_episode() {
    let config = NleConfig {
        step_timeout: Duration::from_secs(2),
        ..NleConfig::default()
    };
    let Some(mut env) = real_with(Task::LevitatePotion, config) else {
        return;
    };
    env.reset(5).unwrap();
    let pid = env.pid().unwrap();
    kill(pid, "-STOP");
    let t = Instant::now();
    let err = env.step(0).unwrap_err();
    let _ = Command::new("kill")
        .args(["-CONT", &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status();
    assert!(matches!(err, EnvError::Interrupted { .. }), "{err}");
    assert!(err.to_string().contains("did not answer"), "{err}");
    assert!(t.elapsed() < Duration::from_secs(8));
    assert!(env.reset(5).is_ok());
}

/// Expert success and steps on the real game and on lite agree within three standard errors
/// (the same scripted expert, which reads only the observation).
#[test]
fn the_expert_does_as_well_on_lite_as_on_the_real_game() {
    for task in Task::ALL {
        let Some(mut env) = real(task) else { return };
        let real_n = 150;
        let r = rollout::expert(&mut env, task, DirRule::Best, 500_000, real_n, 1).unwrap();
        let mut lite = LiteEnv::new(task);
        let l = rollout::expert(&mut lite, task, DirRule::Best, 500_000, 3000, 1).unwrap();
        let (rn, ln) = (r.n() as f64, l.n() as f64);
        let p = ((r.success() * rn + l.success() * ln) / (rn + ln)).clamp(0.5 / rn, 1.0 - 0.5 / rn);
        let success_tol = 3.0 * (p * (1.0 - p) * (1.0 / rn + 1.0 / ln)).sqrt();
        let tol = success_tol;
        assert!(
            (r.success() - l.success()).abs() <= tol,
            "{task:?}: success real {:.3} lite {:.3} tol {tol:.3}",
            r.success(),
            l.success()
        );
        let ((rm, _), (lm, lsd)) = (r.steps_to_success(), l.steps_to_success());
        let tol = 3.0 * lsd * (1.0 / (rn * r.success()) + 1.0 / (ln * l.success())).sqrt() + 0.01;
        assert!(
            (rm - lm).abs() <= tol,
            "{task:?}: steps real {rm:.2} lite {lm:.2} tol {tol:.2}"
        );
        eprintln!(
            "{task:?}: success real {:.3} lite {:.3} tol {success_tol:.3}; steps real {rm:.2} lite {lm:.2} tol {tol:.2}",
            r.success(),
            l.success()
        );
    }
}

/// The start of a real episode as a lite scenario; `None` when an object lies under the hero.
fn scenario(obs: &NleObs) -> Option<Scenario> {
    if obs.message().starts_with("There is a staircase up here.") {
        return None;
    }
    let mut objects = Vec::new();
    for (y, row) in obs.glyphs.iter().enumerate() {
        for (x, &g) in row.iter().enumerate() {
            if TaskObject::of(g).is_some() {
                objects.push(((x as i32, y as i32), g));
            }
        }
    }
    let inv: Vec<_> = obs.inventory().collect();
    let count = |letter: u8| -> u32 {
        let s = inv
            .iter()
            .find(|s| s.letter == letter)
            .expect("starting kit");
        s.text.split_whitespace().next().unwrap().parse().unwrap()
    };
    let blessed = |letter: u8| {
        inv.iter()
            .any(|s| s.letter == letter && s.text.contains("blessed"))
    };
    Some(Scenario {
        hero: obs.hero(),
        str125: obs.blstats[3],
        flint: count(b'c'),
        rocks: count(b'd'),
        blessed: [blessed(b'a'), blessed(b'b'), blessed(b'e')],
        objects,
        charges: 8,
    })
}

fn frame(obs: &NleObs, task: Task) -> String {
    let room = task.room();
    let cells: Vec<i16> = (0..room.cells())
        .map(|i| {
            let (x, y) = room.pos(i);
            obs.glyph_at(x, y)
        })
        .collect();
    let inv: Vec<String> = obs
        .inventory()
        .map(|s| format!("{}:{}:{}", s.letter as char, s.glyph, s.text))
        .collect();
    format!(
        "msg {:?} msgs {:?} pos {:?} t {} hp {} cond {} inv {:?} room {:?}",
        obs.message(),
        obs.messages,
        obs.hero(),
        obs.time(),
        obs.blstats[10],
        obs.blstats[25],
        inv,
        cells
    )
}

/// Lite, started from the real first frame, gives the same frames for the same actions up to
/// the first random outcome.
#[test]
fn lite_replays_real_episodes_frame_for_frame() {
    for task in Task::ALL {
        let Some(mut env) = real(task) else { return };
        let mut lite = LiteEnv::new(task);
        let mut rng = component_rng(9, "lockstep");
        let mut compared = 0;
        for seed in 0..6u64 {
            let (obs, _) = env.reset(600 + seed).unwrap();
            let Some(sc) = scenario(obs) else { continue };
            lite.reset_to(&sc, seed).unwrap();
            for i in 0..250 {
                let a = below(&mut rng, env.num_actions() as u32) as usize;
                let r = env.step(a).unwrap();
                let (rr, rdone, robs) = (r.reward, r.done(), frame(r.obs, task));
                let real_text = format!("{:?}{}", r.obs.messages, r.obs.message());
                let l = lite.step(a).unwrap();
                let (lr, ldone) = (l.reward, l.done());
                let lite_text = format!("{:?}{}", l.obs.messages, l.obs.message());
                if RANDOM_OUTCOMES
                    .iter()
                    .any(|e| real_text.contains(e) || lite_text.contains(e))
                {
                    break;
                }
                assert_eq!(
                    robs,
                    frame(l.obs, task),
                    "{task:?} seed {seed} step {i} action {a}"
                );
                assert!(
                    (rr - lr).abs() < 1e-9 && rdone == ldone,
                    "{task:?} seed {seed} step {i}: reward {rr} vs {lr}"
                );
                compared += 1;
                if rdone {
                    break;
                }
            }
        }
        assert!(compared > 100, "{task:?}: only {compared} steps compared");
        eprintln!("{task:?}: {compared} steps identical");
    }
}
