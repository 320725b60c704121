//! Reset distributions of the lite port against the real game (`docs/minihack-game.md`,
//! "Common setup", "Tasks" and "Glyphs and appearances"): uniform appearances, uniform start
//! and object cells, the Sandbox's object counts, and the glyph of an object being the same on
//! the map and in the inventory.

use mead_abstraction::Env;
use mead_envs::minihack::glyphs::{self, AGENT};
use mead_envs::minihack::{LiteEnv, NleObs, Task};

/// Pearson's chi-square of `counts` against the uniform distribution, and its degrees of freedom.
fn chi_square(counts: &[u32]) -> (f64, f64) {
    let n: u32 = counts.iter().sum();
    let e = f64::from(n) / counts.len() as f64;
    let x2 = counts.iter().map(|&c| (f64::from(c) - e).powi(2) / e).sum();
    (x2, counts.len() as f64 - 1.0)
}

/// Uniform within about 4.5 standard deviations of the chi-square (never flaky: seeds are fixed).
fn assert_uniform(name: &str, counts: &[u32]) {
    let (x2, df) = chi_square(counts);
    assert!(
        x2 < df + 4.5 * (2.0 * df).sqrt(),
        "{name}: chi2 {x2:.1} with {df} df: {counts:?}"
    );
    assert!(
        counts.iter().all(|&c| c > 0),
        "{name}: a value never occurs: {counts:?}"
    );
}

fn objects(obs: &NleObs) -> Vec<((i32, i32), i16)> {
    let mut out = Vec::new();
    for (y, row) in obs.glyphs.iter().enumerate() {
        for (x, &g) in row.iter().enumerate() {
            if g != AGENT && !glyphs::is_scenery(g) && g != glyphs::STAIRS_UP {
                out.push(((x as i32, y as i32), g));
            }
        }
    }
    out
}

#[test]
fn appearances_are_uniform_and_the_same_on_the_map_and_in_the_inventory() {
    for (task, class) in [
        (Task::LevitateBoots, glyphs::BOOTS),
        (Task::LevitateRing, glyphs::RINGS),
        (Task::LevitatePotion, glyphs::POTIONS),
        (Task::FreezeWand, glyphs::WANDS),
    ] {
        let mut env = LiteEnv::new(task);
        let mut counts = vec![0u32; class.len()];
        for seed in 0..6000 {
            let obs = env.reset(seed).unwrap().0.clone();
            let Some(&(pos, glyph)) = objects(&obs).first() else {
                continue; // under the hero
            };
            counts[class.index(glyph).expect("the task object's class")] += 1;
            // Walk onto it and pick it up: the inventory glyph is the map glyph.
            let mut at = obs.hero();
            while at != pos {
                let d = mead_envs::minihack::Dir::from_delta(
                    (pos.0 - at.0).signum(),
                    (pos.1 - at.1).signum(),
                )
                .unwrap();
                env.step(task.action_of_key(d.key()).unwrap()).unwrap();
                at = env.observation().hero();
            }
            env.step(task.action_of_key(b',').unwrap()).unwrap();
            let held = env
                .observation()
                .inventory()
                .find(|s| s.letter == b'f')
                .unwrap();
            assert_eq!(held.glyph, glyph, "{task:?} seed {seed}");
        }
        assert_uniform(&format!("{task:?} appearances"), &counts);
    }
    let mut env = LiteEnv::new(Task::FreezeHorn);
    let obs = env.reset(1).unwrap().0;
    assert_eq!(
        objects(obs).first().map_or(glyphs::FROST_HORN, |o| o.1),
        glyphs::FROST_HORN
    );
}

#[test]
fn start_and_object_cells_are_uniform_over_the_room() {
    for task in [Task::LevitateBoots, Task::FreezeWand] {
        let room = task.room();
        let mut env = LiteEnv::new(task);
        let mut start = vec![0u32; room.cells()];
        let mut object = vec![0u32; room.cells()];
        for seed in 0..20_000 {
            let obs = env.reset(seed).unwrap().0;
            let (x, y) = obs.hero();
            start[room.index(x, y)] += 1;
            match objects(obs).first() {
                Some(&((ox, oy), _)) => object[room.index(ox, oy)] += 1,
                None => object[room.index(x, y)] += 1,
            }
        }
        assert_uniform(&format!("{task:?} start"), &start);
        assert_uniform(&format!("{task:?} object"), &object);
    }
}

#[test]
fn sandbox_object_counts_match_the_measured_distribution() {
    // Measured over 1000 real resets: per type P(0, 1, 2) = (0.50, 0.25, 0.25), mean total 3.75,
    // no object at all 3.6 %. Copies of one type share their glyph.
    let mut env = LiteEnv::new(Task::Sandbox);
    let n = 20_000u32;
    let (mut total, mut empty) = (0u32, 0u32);
    for seed in 0..u64::from(n) {
        let obs = env.reset(seed).unwrap().0;
        let objs = objects(obs);
        // An object under the hero is invisible: count it from the reset message.
        let hidden = u32::from(obs.message().starts_with("There is a staircase up here."));
        let count = objs.len() as u32 + hidden;
        total += count;
        empty += u32::from(count == 0);
        for class in [glyphs::BOOTS, glyphs::RINGS, glyphs::POTIONS, glyphs::WANDS] {
            let mut seen: Vec<i16> = objs
                .iter()
                .map(|o| o.1)
                .filter(|&g| class.index(g).is_some())
                .collect();
            seen.sort_unstable();
            seen.dedup();
            assert!(seen.len() <= 1, "copies of one type differ: {seen:?}");
        }
    }
    let mean = f64::from(total) / f64::from(n);
    let empty = f64::from(empty) / f64::from(n);
    // Binomial expectations: mean 5 x 0.75 = 3.75; P(none) = 0.5^5 = 0.03125 (measured 0.036).
    assert!((mean - 3.75).abs() < 0.04, "mean objects {mean}");
    assert!((empty - 0.031_25).abs() < 0.006, "no object {empty}");
}
