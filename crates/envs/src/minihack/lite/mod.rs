//! `minihack::lite`: a pure-Rust port of the MiniHack skill tasks, faithful to the measured game.
//!
//! [`LiteEnv`] plays one of the eight [`Task`]s with the task's restricted action set and
//! returns the same [`NleObs`] the real game gives through the bridge: the glyph grid with
//! the real glyph ids, `blstats`, the message line and the step's message list, the inventory
//! arrays, the end status, and on the terminal step the real final state (`snapshot`).
//!
//! What is ported (measured on NetHack 3.6.6 and written up in `docs/minihack-game.md`):
//! per-episode shuffled appearances; the getobj, ring-finger, Improvise? and break-wand
//! prompts with their exact texts, which no action can cancel; inventory letters answered by
//! action keys; throwing flint (and, from an empty quiver, the sling, club or task object),
//! with stacks merging and piles that cannot be picked up; levitation (no pickup, recoil when
//! throwing); the bolt of cold of `dobuzz` (the hero can die); wand and horn charges; the
//! RUSH prefix; the milky potion's ghost and the smoky potion's djinni; HP regeneration; the
//! −0.01 penalty for steps that take no game time; and the 250-step limit (which, as in the
//! real game, sets `terminated`, with `end_status` −1).
//!
//! Known simplifications, all in events a uniform random policy meets in well under 1% of
//! episodes: a djinni's wish grants nothing (the real game gives a random object); peaceful
//! and tame djinn stand still; monsters move straight at the hero; potions shattered by cold
//! are named generically.

mod bolt;
mod commands;
mod game;
mod level;
mod objects;
mod occupants;
mod prompts;
mod throwing;
mod tty;

use mead_abstraction::rng::component_rng;
use mead_abstraction::{Env, EnvError, Step};

use self::game::Game;
pub use self::level::Scenario;
use super::glyphs;
use super::obs::{BL_MASK_LEV, EndStatus, INV_SLOTS, NleInfo, NleObs, bl, write_nul_str};
use super::task::Task;

/// Messages of outcomes drawn from the random stream (a bolt, a potion's occupant, the boots'
/// enchantment, charges): a lock-step replay of a real-game episode can only be compared up
/// to the first step that shows one.
pub const RANDOM_OUTCOMES: [&str; 9] = [
    "dressing maneuver",
    "bolt of cold",
    "ghost",
    "djinni",
    "Ouch!",
    "wrest",
    "Nothing happens",
    "glows and fades",
    "You produce",
];

/// The name of the environment's random stream: `component_rng(seed, STREAM)`.
pub const STREAM: &str = "minihack-lite";

/// A lite MiniHack task; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct LiteEnv {
    task: Task,
    game: Option<Game>,
    obs: Box<NleObs>,
    /// Cells outside the room where a monster was drawn (ghosts walk through rock).
    drawn_outside: Vec<(i32, i32)>,
}

impl LiteEnv {
    /// The environment for `task`; call [`Env::reset`] before stepping.
    pub fn new(task: Task) -> Self {
        Self {
            task,
            game: None,
            obs: Box::default(),
            drawn_outside: Vec::new(),
        }
    }

    /// Starts an episode from an explicit [`Scenario`] (to replay a real-game episode step by
    /// step); `seed` seeds the randomness that follows. Returns `None` when the scenario
    /// names an object glyph that is not a task object.
    pub fn reset_to(&mut self, scenario: &Scenario, seed: u64) -> Option<&NleObs> {
        let mut rng = component_rng(seed, STREAM);
        let spawn = level::from_scenario(scenario, &mut rng)?;
        self.game = Some(Game::new(self.task, spawn, rng));
        self.render(true);
        self.obs.messages.clear();
        Some(&self.obs)
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// Steps taken in the current episode.
    pub fn steps(&self) -> u32 {
        self.game.as_ref().map_or(0, |g| g.steps)
    }

    fn render(&mut self, full: bool) {
        let game = self.game.as_ref().expect("rendered after reset");
        let obs = &mut *self.obs;
        if full {
            for row in obs.glyphs.iter_mut() {
                row.fill(glyphs::STONE);
            }
        }
        for (x, y) in self.drawn_outside.drain(..) {
            obs.glyphs[y as usize][x as usize] = glyphs::STONE;
        }
        let room = game.room;
        for i in 0..room.cells() {
            let (x, y) = room.pos(i);
            let glyph = match game.floor[i].last() {
                Some(top) => top.glyph,
                None if (x, y) == game.stairs => glyphs::STAIRS_UP,
                None => glyphs::FLOOR,
            };
            obs.glyphs[y as usize][x as usize] = glyph;
        }
        for m in &game.monsters {
            let (x, y) = m.pos;
            obs.glyphs[y as usize][x as usize] = m.glyph();
            if !room.contains(x, y) {
                self.drawn_outside.push((x, y));
            }
        }
        obs.glyphs[game.hero.1 as usize][game.hero.0 as usize] = glyphs::AGENT;

        let a = &game.attributes;
        let b = &mut obs.blstats;
        b[bl::X] = game.hero.0;
        b[bl::Y] = game.hero.1;
        b[bl::STR25] = a.str25();
        b[bl::STR125] = a.str125;
        b[bl::DEX] = a.dex;
        b[bl::CON] = a.con;
        b[bl::INT] = a.int;
        b[bl::WIS] = a.wis;
        b[bl::CHA] = a.cha;
        b[bl::HP] = game.hp.max(0);
        b[bl::HPMAX] = game.hpmax;
        b[bl::DEPTH] = 1;
        b[bl::ENE] = 2;
        b[bl::ENEMAX] = 2;
        b[bl::AC] = game::HERO_AC;
        b[bl::XP] = 1;
        b[bl::TIME] = game.time;
        b[bl::HUNGER] = 1;
        b[bl::DLEVEL] = 1;
        b[bl::CONDITION] = if game.levitating { BL_MASK_LEV } else { 0 };

        write_nul_str(&mut obs.message, game.tty.last());
        let lines = game.tty.lines();
        obs.messages.truncate(lines.len());
        for (i, line) in lines.iter().enumerate() {
            match obs.messages.get_mut(i) {
                Some(slot) => slot.clone_from(line),
                None => obs.messages.push(line.clone()),
            }
        }

        if full || game.inventory_dirty {
            let mut text = String::with_capacity(80);
            for slot in 0..INV_SLOTS {
                match game.inv.get(slot) {
                    Some(obj) => {
                        obs.inv_glyphs[slot] = obj.glyph;
                        obs.inv_letters[slot] = obj.invlet;
                        obs.inv_oclasses[slot] = obj.kind.oclass();
                        text.clear();
                        obj.doname(game.known.has(obj.kind), &mut text);
                        write_nul_str(&mut obs.inv_strs[slot], &text);
                    }
                    None if obs.inv_letters[slot] == 0 => break,
                    None => {
                        obs.inv_glyphs[slot] = glyphs::NO_GLYPH;
                        obs.inv_letters[slot] = 0;
                        obs.inv_oclasses[slot] = glyphs::NO_CLASS;
                        obs.inv_strs[slot].fill(0);
                    }
                }
            }
        }
        obs.end_status = game.end;
        obs.snapshot = game.end != EndStatus::Running;
    }
}

impl Env for LiteEnv {
    type Obs = NleObs;
    type Info = NleInfo;

    fn num_actions(&self) -> usize {
        self.task.actions().len()
    }

    fn reset(&mut self, seed: u64) -> Result<(&NleObs, NleInfo), EnvError> {
        let mut rng = component_rng(seed, STREAM);
        let spawn = level::spawn(self.task, &mut rng);
        self.game = Some(Game::new(self.task, spawn, rng));
        self.render(true);
        // The bridge's message list is empty at reset (reset is not a `step`).
        self.obs.messages.clear();
        let info = NleInfo {
            end_status: EndStatus::Running,
        };
        Ok((&self.obs, info))
    }

    fn step(&mut self, action: usize) -> Result<Step<'_, NleObs, NleInfo>, EnvError> {
        let actions = self.task.actions();
        let command = *actions.get(action).ok_or(EnvError::ActionOutOfRange {
            action,
            num_actions: actions.len(),
        })?;
        let game = self.game.as_mut().ok_or(EnvError::NotReset)?;
        if game.end != EndStatus::Running {
            return Err(EnvError::EpisodeFinished { steps: game.steps });
        }
        let outcome = game.step(command);
        self.render(false);
        let end_status = outcome.end;
        Ok(Step {
            obs: &self.obs,
            reward: outcome.reward,
            terminated: end_status != EndStatus::Running,
            truncated: false,
            info: NleInfo { end_status },
        })
    }

    fn observation(&self) -> &NleObs {
        &self.obs
    }
}
