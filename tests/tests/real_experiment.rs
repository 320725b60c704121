//! An experiment on the real game survives its bridge processes being killed mid-run: the
//! lost episodes are discarded and counted in `metrics.jsonl`, a new process takes over, and
//! every round is written.
//!
//! Needs the real MiniHack (`cargo xtask setup-minihack`); without it the test prints why and
//! passes, unless `MEAD_REQUIRE_REAL=1` (CI sets it).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mead_envs::minihack::Task;
use mead_envs::minihack::nle::{NleConfig, NleEnv};
use mead_experiments::{
    DONE_FILE, Existing, ExperimentConfig, METRICS_FILE, MetricsLine, RunOptions, run_seed,
};

/// The processes whose parent is this one (the bridges; the test starts nothing else).
fn children() -> Vec<u32> {
    let me = std::process::id().to_string();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for entry in dir.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: comm may hold spaces, so split after its ')'.
        let after = stat.rsplit_once(')').map(|(_, rest)| rest).unwrap_or("");
        if after.split_whitespace().nth(1) == Some(me.as_str()) {
            out.push(pid);
        }
    }
    out.sort_unstable();
    out
}

#[test]
fn an_experiment_on_the_real_game_survives_killed_bridges() {
    if let Err(e) = NleEnv::new(Task::LevitatePotion, NleConfig::default()) {
        if std::env::var_os("MEAD_REQUIRE_REAL").is_some() {
            panic!("MEAD_REQUIRE_REAL is set, but the real MiniHack cannot start: {e}");
        }
        eprintln!("skipping: the real MiniHack is not available here ({e})");
        return;
    }
    let config = ExperimentConfig::from_str_with(
        "name = \"real-crash\"\ntask = \"minihack-real/levitate-potion\"\nseeds = [0]\n\
         [agent]\nmodel = \"count\"\ntotal_frames = 15000\nframes_per_round = 2500\n\
         eval_episodes = 20\n",
        "real-crash.toml",
        &[],
    )
    .unwrap();
    let out = std::env::temp_dir().join(format!("mead-real-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);

    // Kill -9 a bridge that has run for a while (mostly mid-episode; one killed while it
    // restarts loses an episode the same way), up to three times.
    let running = Arc::new(AtomicBool::new(true));
    let killer = {
        let running = running.clone();
        std::thread::spawn(move || {
            let mut seen: Vec<(u32, Instant)> = Vec::new();
            let mut killed = Vec::new();
            let mut last_kill = Instant::now();
            while running.load(Ordering::Relaxed) && killed.len() < 3 {
                std::thread::sleep(Duration::from_millis(50));
                for pid in children() {
                    if !seen.iter().any(|(p, _)| *p == pid) {
                        seen.push((pid, Instant::now()));
                    }
                }
                let ripe = seen.iter().find(|(pid, since)| {
                    !killed.contains(pid)
                        && since.elapsed() > Duration::from_secs(2)
                        && children().contains(pid)
                });
                if let Some(&(pid, _)) = ripe
                    && last_kill.elapsed() > Duration::from_secs(1)
                {
                    let _ = std::process::Command::new("kill")
                        .args(["-9", &pid.to_string()])
                        .status();
                    killed.push(pid);
                    last_kill = Instant::now();
                }
            }
            killed.len()
        })
    };
    let result = run_seed(
        &config,
        0,
        &RunOptions {
            existing: Existing::Refuse,
            progress: false,
            ..RunOptions::new(&out)
        },
    );
    running.store(false, Ordering::Relaxed);
    let kills = killer.join().unwrap();
    result.unwrap();
    assert!(kills >= 1, "the run ended before a bridge could be killed");

    let dir = out.join("real-crash").join("0");
    let metrics = std::fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
    let lines: Vec<MetricsLine> = metrics
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6, "every round written:\n{metrics}");
    assert!(lines.last().unwrap().frames >= 15000);
    let lost = lines.last().unwrap().interrupted_episodes;
    assert!(
        lost >= 1 && lost <= kills as u64,
        "{kills} kills, {lost} episodes counted lost"
    );
    assert!(Path::new(&dir.join(DONE_FILE)).exists());
    let _ = std::fs::remove_dir_all(&out);
}
