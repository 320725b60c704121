//! The scripted behaviours π_b of the MiniHack tasks (their key sequences are in
//! `docs/minihack-game.md`, "Key sequences of the behaviours"), written against [`NleObs`]
//! only, so that they drive the lite port and the real game alike.
//!
//! | behaviour b | policy |
//! |---|---|
//! | (item in_world → standing_on) | step towards the item's glyph, diagonal first |
//! | (item standing_on → in_inventory) | PICKUP |
//! | (item standing_on → in_world) | step off onto a free neighbouring cell |
//! | (item in_inventory → used) | wear / quaff / put on (right hand) / zap or apply the horn in the best direction |
//! | (agent in_world → levitating) | use a levitation item from the inventory |
//! | anything else | k uniformly random primitive actions (an incompetent option) |
//!
//! The policies are reactive: they read the open prompt from the message line and answer
//! it, so a behaviour resumes correctly after any interruption. A prompt some other
//! behaviour left open is closed as harmlessly as the game allows.

use mead_abstraction::rng::{ComponentRng, below, component_rng};
use mead_abstraction::{
    AbstractExpert, AbstractState, Attribute, Behaviour, Behaviours, single_item_behaviours,
};

use super::glyphs::{self, AGENT, TaskObject};
use super::map::attr;
use super::obs::NleObs;
use super::task::{Command, Dir, Task};

/// The best direction to zap the wand of cold or apply the frost horn from each cell of the
/// 8 × 8 room, `[ry][rx]`: the argmax of the exact bolt model (`lite::bolt`, which a test
/// enumerates to check this table). Success is then 0.931 (wand) / 0.925 (horn) on average.
pub const BEST_FREEZE_DIR: [[Dir; 8]; 8] = {
    use Dir::{NE, NW, SE, SW};
    [
        [NE, SW, SW, SE, SW, SE, SE, SE],
        [NE, NE, SW, SE, SW, SE, SE, NW],
        [NE, NE, NE, SE, SW, SE, NW, NW],
        [SE, SE, SE, NE, SE, SW, SW, SW],
        [NE, NE, NE, SE, NE, NW, NW, NW],
        [SE, SE, SE, NE, NW, NE, SW, SW],
        [SE, SE, NW, NE, NW, NE, NE, SW],
        [SE, NW, NW, NE, NW, NE, NE, NE],
    ]
};

/// The stream name of the behaviours' random fallback: `component_rng(seed, STREAM)`.
pub const STREAM: &str = "minihack-behaviours";

/// The getobj verb of the command that uses a task object.
fn verb(object: TaskObject) -> &'static str {
    match object {
        TaskObject::Boots => "wear",
        TaskObject::Ring => "put on",
        TaskObject::Potion => "drink",
        TaskObject::Wand => "zap",
        TaskObject::Horn => "use or apply",
    }
}

/// What the behaviour will do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Plan {
    Walk(i16),
    StepOff,
    PickUp,
    Use(i16, TaskObject),
    Incompetent,
}

/// The scripted MiniHack behaviours; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct MiniHackBehaviours {
    task: Task,
    rng: ComponentRng,
}

impl MiniHackBehaviours {
    /// The behaviours for `task`; `seed` seeds the incompetent fallback's random actions.
    pub fn new(task: Task, seed: u64) -> Self {
        Self {
            task,
            rng: component_rng(seed, STREAM),
        }
    }

    /// Restarts the fallback's random stream.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = component_rng(seed, STREAM);
    }

    fn action(&self, key: u8) -> Option<usize> {
        self.task.action_of_key(key)
    }

    fn command_key(&self, commands: &[Command]) -> Option<u8> {
        commands
            .iter()
            .map(|c| c.key())
            .find(|&k| self.action(k).is_some())
    }

    fn random_action(&mut self) -> usize {
        below(&mut self.rng, self.task.actions().len() as u32) as usize
    }

    fn plan(&self, b: &Behaviour, obs: &NleObs) -> Plan {
        let glyph = i16::try_from(b.item.identity.0).unwrap_or(glyphs::NO_GLYPH);
        if glyph == AGENT {
            if b.item.attribute == attr::IN_WORLD && b.to == attr::LEVITATING {
                let lev = obs
                    .inventory()
                    .filter_map(|s| TaskObject::of(s.glyph).map(|u| (s.glyph, u)))
                    .find(|(_, u)| u.levitates());
                if let Some((g, u)) = lev {
                    return Plan::Use(g, u);
                }
            }
            return Plan::Incompetent;
        }
        match (b.item.attribute, b.to) {
            (attr::IN_WORLD, attr::STANDING_ON) => Plan::Walk(glyph),
            (attr::STANDING_ON, attr::IN_INVENTORY) => Plan::PickUp,
            (attr::STANDING_ON, attr::IN_WORLD) => Plan::StepOff,
            (attr::IN_INVENTORY, attr::USED) => match TaskObject::of(glyph) {
                Some(u) => Plan::Use(glyph, u),
                None => Plan::Incompetent,
            },
            _ => Plan::Incompetent,
        }
    }

    /// The key that answers the prompt open in `obs`, if one is open.
    fn answer_prompt(&self, plan: Plan, obs: &NleObs) -> Option<u8> {
        let msg = obs.message();
        let held = |glyph: i16| obs.inventory().find(|s| s.glyph == glyph).map(|s| s.letter);
        if let Some(rest) = msg.strip_prefix("What do you want to ") {
            let verb = rest.split_once('?').map_or("", |(v, _)| v);
            if let Plan::Use(g, u) = plan
                && self::verb(u) == verb
            {
                return held(g);
            }
            // Someone else's prompt: the sling (or the club) closes any use prompt harmlessly.
            return [glyphs::SLING, glyphs::CLUB]
                .into_iter()
                .filter_map(held)
                .find(|&l| self.action(l).is_some());
        }
        if msg.starts_with("Which ring-finger") {
            return Some(if self.action(b'r').is_some() {
                b'r'
            } else {
                b'l'
            });
        }
        if msg.starts_with("Improvise?") {
            return Some(match plan {
                Plan::Use(_, TaskObject::Horn) => b'y',
                _ => b'n',
            });
        }
        if msg.starts_with("Are you really sure you want to break") {
            return Some(b'n');
        }
        if msg.starts_with("In what direction?") {
            return Some(match plan {
                Plan::Use(_, TaskObject::Wand | TaskObject::Horn) => self.best_direction(obs).key(),
                // PICKUP is no direction: a pending throw is called off.
                _ => b',',
            });
        }
        None
    }

    fn best_direction(&self, obs: &NleObs) -> Dir {
        let room = self.task.room();
        let (x, y) = obs.hero();
        let (rx, ry) = (x - room.x0, y - room.y0);
        if room.w == 8 && room.h == 8 && room.contains(x, y) {
            BEST_FREEZE_DIR[ry as usize][rx as usize]
        } else {
            Dir::NE
        }
    }

    fn next_key(&self, plan: Plan, obs: &NleObs) -> Option<u8> {
        let hero = obs.hero();
        match plan {
            Plan::Incompetent => None,
            Plan::PickUp => Some(b','),
            Plan::Walk(glyph) => {
                let target = nearest(obs, glyph, hero)?;
                let d =
                    Dir::from_delta((target.0 - hero.0).signum(), (target.1 - hero.1).signum())?;
                Some(d.key())
            }
            Plan::StepOff => {
                let free = |want_floor: bool| {
                    Dir::ALL.into_iter().find(|d| {
                        let (dx, dy) = d.delta();
                        let g = obs.glyph_at(hero.0 + dx, hero.1 + dy);
                        if want_floor {
                            g == glyphs::FLOOR
                        } else {
                            g != glyphs::STONE
                        }
                    })
                };
                free(true).or_else(|| free(false)).map(Dir::key)
            }
            Plan::Use(glyph, usable) => {
                obs.inventory().find(|s| s.glyph == glyph)?;
                self.command_key(match usable {
                    TaskObject::Boots => &[Command::Wear, Command::PutOn],
                    TaskObject::Ring => &[Command::PutOn, Command::Wear],
                    TaskObject::Potion => &[Command::Quaff],
                    TaskObject::Wand => &[Command::Zap],
                    TaskObject::Horn => &[Command::Apply],
                })
            }
        }
    }
}

/// The map cell nearest to `from` (Chebyshev) that shows `glyph`, scanning row by row.
fn nearest(obs: &NleObs, glyph: i16, from: (i32, i32)) -> Option<(i32, i32)> {
    let mut best: Option<((i32, i32), i32)> = None;
    for (y, row) in obs.glyphs.iter().enumerate() {
        for (x, &g) in row.iter().enumerate() {
            if g != glyph {
                continue;
            }
            let p = (x as i32, y as i32);
            let d = (p.0 - from.0).abs().max((p.1 - from.1).abs());
            if d > 0 && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((p, d));
            }
        }
    }
    best.map(|(p, _)| p)
}

impl Behaviours<NleObs> for MiniHackBehaviours {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        single_item_behaviours(state, attr::NAMES.len())
    }

    fn expert(&self) -> Option<AbstractExpert> {
        match self.task {
            Task::Sandbox | Task::LevitateFreeze => None,
            _ => Some(skill_expert),
        }
    }

    fn act(&mut self, behaviour: &Behaviour, _state: &AbstractState, obs: &NleObs) -> usize {
        let plan = self.plan(behaviour, obs);
        let key = self
            .answer_prompt(plan, obs)
            .or_else(|| self.next_key(plan, obs));
        match key.and_then(|k| self.action(k)) {
            Some(action) => action,
            None => self.random_action(),
        }
    }
}

/// The abstract expert of the five one-object skill tasks: move the task object one stage
/// along in_world → standing_on → in_inventory → used (walk onto it, pick it up, use it), as
/// the scripted low-level experts do. `None` when no task object is left to move.
fn skill_expert(state: &AbstractState) -> Option<Behaviour> {
    let next = |a: Attribute| match a {
        attr::IN_WORLD => Some(attr::STANDING_ON),
        attr::STANDING_ON => Some(attr::IN_INVENTORY),
        attr::IN_INVENTORY => Some(attr::USED),
        _ => None,
    };
    state.items().iter().find_map(|&item| {
        let glyph = i16::try_from(item.identity.0).ok()?;
        TaskObject::of(glyph)?;
        Some(Behaviour::new(item, next(item.attribute)?))
    })
}
