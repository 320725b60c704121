//! The scripted experts measured on the real game (`docs/minihack-game.md`, "Experts"): walk
//! onto the object, pick it up, use it, and use it again until the episode ends. They read
//! only [`NleObs`], so they run on the lite port and on the real game, and give the ceiling a
//! planner can reach.

use std::collections::VecDeque;

use mead_abstraction::rng::{ComponentRng, below, component_rng};

use super::behaviours::BEST_FREEZE_DIR;
use super::glyphs::{self, AGENT, TaskObject};
use super::obs::NleObs;
use super::task::{Dir, Task};

/// How the expert chooses the direction of a freeze (the three rules measured on the real
/// game).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirRule {
    /// The best direction of the hero's cell ([`BEST_FREEZE_DIR`]).
    Best,
    /// A uniformly random diagonal.
    RandomDiagonal,
    /// A uniformly random direction.
    Uniform,
}

/// The command key that uses the task object a glyph shows.
fn kind(glyph: i16) -> Option<u8> {
    Some(match TaskObject::of(glyph)? {
        TaskObject::Boots => b'W',
        TaskObject::Ring => b'P',
        TaskObject::Potion => b'q',
        TaskObject::Wand => b'z',
        TaskObject::Horn => b'a',
    })
}

fn is_freeze(glyph: i16) -> bool {
    TaskObject::of(glyph).is_some_and(TaskObject::freezes)
}

/// A scripted expert for one task: the key sequences of the experts measured on the real game.
#[derive(Clone, Debug)]
pub struct Expert {
    task: Task,
    rule: DirRule,
    rng: ComponentRng,
    /// Keys still to send.
    queue: VecDeque<u8>,
    /// The objects to fetch, in order: position and glyph (NO_GLYPH: under the hero).
    fetch: Vec<((i32, i32), i16)>,
    /// What to use once everything is fetched: (glyph, repeat until the episode ends).
    uses: VecDeque<(i16, bool)>,
}

impl Expert {
    /// An expert for `task`; `seed` drives the random direction rules.
    pub fn new(task: Task, rule: DirRule, seed: u64) -> Self {
        Self {
            task,
            rule,
            rng: component_rng(seed, "minihack-expert"),
            queue: VecDeque::new(),
            fetch: Vec::new(),
            uses: VecDeque::new(),
        }
    }

    /// Plans the episode from its first observation. Returns false when the expert has no
    /// plan: no object visible in the Sandbox, or only one of the two in LevitateFreeze.
    pub fn reset(&mut self, obs: &NleObs) -> bool {
        let hero = obs.hero();
        let mut objects: Vec<((i32, i32), i16)> = Vec::new();
        for (y, row) in obs.glyphs.iter().enumerate() {
            for (x, &g) in row.iter().enumerate() {
                if g != AGENT && kind(g).is_some() {
                    objects.push(((x as i32, y as i32), g));
                }
            }
        }
        let cheb = |p: (i32, i32)| (p.0 - hero.0).abs().max((p.1 - hero.1).abs());
        self.queue.clear();
        self.fetch.clear();
        self.uses.clear();
        match self.task {
            Task::LevitateFreeze => {
                // The freeze object first (letter f), then the levitation object (letter g);
                // levitate once, then freeze until the episode ends.
                objects.sort_by_key(|&(_, g)| !is_freeze(g));
                self.fetch = objects.clone();
                for &(_, g) in objects.iter().rev() {
                    self.uses.push_back((g, is_freeze(g)));
                }
            }
            Task::Sandbox => {
                if let Some(&nearest) = objects.iter().min_by_key(|(p, _)| cheb(*p)) {
                    self.fetch.push(nearest);
                    self.uses.push_back((nearest.1, true));
                }
            }
            _ => {
                // One object; when none is visible it lies under the hero.
                let target = objects.first().copied().unwrap_or((hero, glyphs::NO_GLYPH));
                self.fetch.push(target);
                self.uses.push_back((target.1, true));
            }
        }
        let mut at = hero;
        for &(target, _) in &self.fetch {
            while at != target {
                let (dx, dy) = ((target.0 - at.0).signum(), (target.1 - at.1).signum());
                let dir = Dir::from_delta(dx, dy).expect("not at the target");
                self.queue.push_back(dir.key());
                at = (at.0 + dx, at.1 + dy);
            }
            self.queue.push_back(b',');
        }
        match self.task {
            Task::Sandbox => !self.fetch.is_empty(),
            Task::LevitateFreeze => self.fetch.len() == 2,
            _ => true,
        }
    }

    /// The action index to take next.
    pub fn act(&mut self, obs: &NleObs) -> usize {
        if self.queue.is_empty() {
            self.plan_use(obs);
        }
        let key = self.queue.pop_front().unwrap_or(b',');
        self.task
            .action_of_key(key)
            .or_else(|| self.task.action_of_key(b','))
            .expect("every task has PICKUP")
    }

    fn plan_use(&mut self, obs: &NleObs) {
        let Some(&(glyph, repeat)) = self.uses.front() else {
            return;
        };
        if !repeat {
            self.uses.pop_front();
        }
        let held = obs
            .inventory()
            .find(|s| s.glyph == glyph || (glyph == glyphs::NO_GLYPH && kind(s.glyph).is_some()));
        let Some(slot) = held else {
            return;
        };
        let (letter, glyph) = (slot.letter, slot.glyph);
        let hero = obs.hero();
        let mut dir = || match self.rule {
            DirRule::Best => {
                let room = self.task.room();
                BEST_FREEZE_DIR[(hero.1 - room.y0) as usize][(hero.0 - room.x0) as usize]
            }
            DirRule::RandomDiagonal => {
                [Dir::NE, Dir::SE, Dir::SW, Dir::NW][below(&mut self.rng, 4) as usize]
            }
            DirRule::Uniform => Dir::ALL[below(&mut self.rng, 8) as usize],
        };
        let keys: Vec<u8> = match kind(glyph) {
            Some(b'W') => vec![b'W', letter],
            Some(b'P') => vec![b'P', letter, b'r'],
            Some(b'q') => vec![b'q', letter],
            Some(b'z') => vec![b'z', letter, dir().key()],
            Some(b'a') => vec![b'a', letter, b'y', dir().key()],
            _ => vec![],
        };
        self.queue.extend(keys);
    }
}
