//! The bolt of cold: NetHack 3.6.6 `dobuzz` in a lit room surrounded by stone
//! (`docs/minihack-game.md`, "The bolt of cold").
//!
//! Random draws happen in the game's order, through [`Chance`], so that a test can enumerate
//! every branch of this very code and compare exact probabilities with the measured table.

use mead_abstraction::rng::{ComponentRng, below};

use super::tty::Tty;
use crate::minihack::task::Room;

/// "The bolt of cold bounces!"
pub(crate) const BOUNCES: &str = "The bolt of cold bounces!";
/// "The bolt of cold hits you!"
pub(crate) const HITS: &str = "The bolt of cold hits you!";
/// "The bolt of cold whizzes by you!"
pub(crate) const WHIZZES: &str = "The bolt of cold whizzes by you!";

/// A source of NetHack's random draws.
pub(crate) trait Chance {
    /// `rn2(n)`: uniform in `0..n`.
    fn rn2(&mut self, n: u32) -> u32;

    /// `d(n, sides)`: the sum of `n` dice.
    fn d(&mut self, n: u32, sides: u32) -> i32 {
        (0..n).map(|_| self.rn2(sides) as i32 + 1).sum()
    }

    /// `rnd(n)`: uniform in `1..=n`.
    fn rnd(&mut self, n: u32) -> u32 {
        self.rn2(n) + 1
    }

    /// `rn2(n) < k`: true with probability k / n, from one `rn2(n)` draw.
    fn chance(&mut self, k: u32, n: u32) -> bool {
        self.rn2(n) < k
    }
}

impl Chance for ComponentRng {
    fn rn2(&mut self, n: u32) -> u32 {
        below(self, n)
    }
}

/// `zap_hit(u.uac, 0)`: whether the bolt hits the hero (AC 8: p = 0.985).
///
/// The source draws `chance = rn2(20)` and hits when `3 - chance < ac`, or, for chance 0,
/// when `rnd(10) < ac`. For AC ≥ 3 every non-zero chance hits, so the draw is written as
/// "1 in 20" (the same single draw) followed by `rnd(10) < ac`.
fn zap_hit(ac: i32, chance: &mut impl Chance) -> bool {
    debug_assert!(ac >= 3, "the Bernoulli form of zap_hit assumes AC >= 3");
    if chance.chance(1, 20) {
        chance.chance((ac - 1).clamp(0, 10) as u32, 10)
    } else {
        true
    }
}

/// Sends a bolt from the hero at `hero` in direction `(dx, dy)`; `on_hit` applies a hit
/// (damage, item destruction, messages) and returns whether the hero died, which ends the
/// bolt. Returns whether the hero died.
pub(crate) fn buzz<C: Chance>(
    room: Room,
    hero: (i32, i32),
    (mut dx, mut dy): (i32, i32),
    ac: i32,
    chance: &mut C,
    tty: &mut Tty,
    mut on_hit: impl FnMut(&mut C, &mut Tty) -> bool,
) -> bool {
    let (mut sx, mut sy) = hero;
    let mut range = 7 + chance.rn2(7) as i32;
    while range > 0 {
        range -= 1;
        let (lsx, lsy) = (sx, sy);
        sx += dx;
        sy += dy;
        if room.contains(sx, sy) {
            if (sx, sy) == hero && range >= 0 {
                if zap_hit(ac, chance) {
                    range -= 2;
                    tty.put(HITS);
                    if on_hit(chance, tty) {
                        return true;
                    }
                } else {
                    tty.put(WHIZZES);
                }
            }
            continue;
        }
        // make_bounce: the cell is stone; the bolt stays on it and turns.
        range -= 1;
        if range > 0 {
            tty.put(BOUNCES);
        }
        if dx == 0 || dy == 0 || chance.chance(1, 10) {
            dx = -dx;
            dy = -dy;
        } else {
            let b1 = room.contains(sx, lsy);
            let b2 = room.contains(lsx, sy);
            let mut bounce = u8::from(b1);
            if b2 && (bounce == 0 || chance.chance(1, 2)) {
                bounce = 2;
            }
            match bounce {
                0 => {
                    dx = -dx;
                    dy = -dy;
                }
                1 => dy = -dy,
                _ => dx = -dx,
            }
        }
    }
    false
}

/// Damage dice of a bolt: 6 for the wand (`weffects`), 6 + rn2(6) for the frost horn
/// (`do_improvisation`).
pub(crate) fn frost_horn_dice(chance: &mut impl Chance) -> u32 {
    6 + chance.rn2(6)
}

/// The wand's fixed damage dice.
pub(crate) const WAND_DICE: u32 = 6;

#[cfg(test)]
pub(crate) mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::minihack::task::{Dir, LARGE_ROOM};

    /// Replays a computation with a forced prefix of choices and records the first new one.
    struct Replay<'a> {
        forced: &'a [u32],
        at: usize,
        prob: f64,
        branch: Option<Vec<(u32, f64)>>,
    }

    impl Replay<'_> {
        fn choose(&mut self, options: Vec<(u32, f64)>) -> u32 {
            if self.at < self.forced.len() {
                let v = self.forced[self.at];
                self.at += 1;
                self.prob *= options.iter().find(|o| o.0 == v).map_or(0.0, |o| o.1);
                v
            } else {
                if self.branch.is_none() {
                    self.branch = Some(options);
                }
                0
            }
        }
    }

    impl Chance for Replay<'_> {
        fn rn2(&mut self, n: u32) -> u32 {
            let p = 1.0 / f64::from(n);
            self.choose((0..n).map(|v| (v, p)).collect())
        }

        fn chance(&mut self, k: u32, n: u32) -> bool {
            let p = f64::from(k) / f64::from(n);
            self.choose(vec![(1, p), (0, 1.0 - p)]) == 1
        }

        fn d(&mut self, n: u32, sides: u32) -> i32 {
            let mut dist = BTreeMap::from([(0u32, 1.0f64)]);
            for _ in 0..n {
                let mut next = BTreeMap::new();
                for (v, p) in &dist {
                    for k in 1..=sides {
                        *next.entry(v + k).or_insert(0.0) += p / f64::from(sides);
                    }
                }
                dist = next;
            }
            self.choose(dist.into_iter().collect()) as i32
        }
    }

    /// Exact (success, death) probabilities of one use from `hero` in `dir`, enumerating every
    /// random branch of `buzz` (plus the horn's dice draw when `horn`).
    pub(crate) fn exact_outcome(
        room: Room,
        hero: (i32, i32),
        dir: (i32, i32),
        horn: bool,
    ) -> (f64, f64) {
        let mut stack: Vec<Vec<u32>> = vec![vec![]];
        let (mut success, mut death) = (0.0, 0.0);
        while let Some(prefix) = stack.pop() {
            let mut replay = Replay {
                forced: &prefix,
                at: 0,
                prob: 1.0,
                branch: None,
            };
            let nd = if horn {
                frost_horn_dice(&mut replay)
            } else {
                WAND_DICE
            };
            let mut tty = Tty::default();
            let mut hp = 16;
            let died = buzz(room, hero, dir, 8, &mut replay, &mut tty, |c, _| {
                hp -= c.d(nd, 6);
                hp < 1
            });
            if let Some(options) = replay.branch {
                for (v, _) in options {
                    let mut longer = prefix.clone();
                    longer.push(v);
                    stack.push(longer);
                }
                continue;
            }
            if died {
                death += replay.prob;
            } else if tty.last().contains(BOUNCES) {
                success += replay.prob;
            }
        }
        (success, death)
    }

    fn cell(rx: i32, ry: i32) -> (i32, i32) {
        (LARGE_ROOM.x0 + rx, LARGE_ROOM.y0 + ry)
    }

    #[test]
    fn exact_probabilities_sum_to_at_most_one() {
        let (s, d) = exact_outcome(LARGE_ROOM, cell(3, 3), (1, 1), false);
        assert!(s > 0.0 && d > 0.0 && s + d <= 1.0 + 1e-9);
    }

    /// Orthogonal use by free cells ahead d, averaged over the cells: the exact model's values
    /// that 5000 real trials per tool validated (`docs/minihack-game.md`, "The bolt of cold").
    #[test]
    fn orthogonal_success_by_distance_matches_the_validated_model() {
        let expected = [0.110, 0.110, 0.110, 0.364, 0.619, 0.730, 0.714, 0.571];
        for (d, want) in expected.into_iter().enumerate() {
            let d = d as i32;
            let mut total = 0.0;
            for ry in 0..8 {
                // Facing east with d free cells ahead: rx = 7 - d.
                total += exact_outcome(LARGE_ROOM, cell(7 - d, ry), (1, 0), false).0;
            }
            let mean = total / 8.0;
            assert!((mean - want).abs() < 0.0015, "d={d}: {mean:.4} vs {want}");
        }
    }

    /// The exact enumeration equals the validated model of the bolt to rounding
    /// (`docs/minihack-game.md`, "The bolt of cold"): over all 512 (cell, direction) pairs
    /// 0.626543 success / 0.304260 death (the real game: 0.626 / 0.305 in 5000 trials), and the
    /// best direction of every cell is the table the experts use.
    #[test]
    fn uniform_use_over_the_room_matches_the_validated_model_and_the_best_direction_table() {
        let (mut s, mut d) = (0.0, 0.0);
        for ry in 0..8 {
            for rx in 0..8 {
                let table = crate::minihack::behaviours::BEST_FREEZE_DIR[ry as usize][rx as usize];
                let (mut best, mut of_table) = (0.0f64, 0.0);
                for dir in Dir::ALL {
                    let (si, di) = exact_outcome(LARGE_ROOM, cell(rx, ry), dir.delta(), false);
                    s += si;
                    d += di;
                    best = best.max(si);
                    if dir == table {
                        of_table = si;
                    }
                }
                // Some cells have two equally good directions (the room's symmetry).
                assert!(
                    of_table >= best - 1e-9,
                    "cell ({rx}, {ry}): {of_table} < {best}"
                );
            }
        }
        let (s, d) = (s / 512.0, d / 512.0);
        assert!(
            (s - 0.626_543_08).abs() < 1e-6 && (d - 0.304_260_49).abs() < 1e-6,
            "{s} {d}"
        );
    }

    #[test]
    fn single_cells_match_the_validated_model_for_wand_and_horn() {
        let wand = exact_outcome(LARGE_ROOM, cell(3, 3), (1, -1), false);
        assert!((wand.0 - 0.926_132_07).abs() < 1e-6 && (wand.1 - 0.073_867_93).abs() < 1e-6);
        let horn = exact_outcome(LARGE_ROOM, cell(3, 4), (1, 0), true);
        assert!((horn.0 - 0.586_503_81).abs() < 1e-6 && (horn.1 - 0.413_496_19).abs() < 1e-6);
    }
}
