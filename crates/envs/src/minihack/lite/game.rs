//! The game state of one lite episode and the step driver.
//!
//! Command handlers live in `commands.rs`, prompt answers in `prompts.rs`; this file holds
//! the state, the turn clock, the inventory and floor bookkeeping, and the end-of-step rules.

use mead_abstraction::rng::ComponentRng;

use super::bolt::Chance;
use super::level::{Attributes, Spawn};
use super::objects::{Kind, Obj, Worn};
use super::occupants::Monster;
use super::tty::Tty;
use crate::minihack::obs::EndStatus;
use crate::minihack::task::{Command, Dir, MAX_EPISODE_STEPS, Room, Task};

/// The hero's armour class (leather armor on a caveman).
pub(crate) const HERO_AC: i32 = 8;
/// The hero's hit points at the start.
pub(crate) const HERO_HP: i32 = 16;

/// A use of an object chosen at a getobj prompt.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Use {
    Wear,
    PutOn,
    Quaff,
    Zap,
    Apply,
    Throw,
}

/// What a direction prompt is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Aim {
    Zap(u8),
    Horn(u8),
    Throw(u8),
}

/// The prompt left open by the last step, which the next key answers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Prompt {
    #[default]
    None,
    GetObj(Use),
    RingFinger(u8),
    Improvise(u8),
    BreakWand(u8),
    Direction(Aim),
    Rush,
}

/// Object types the hero has identified this episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Known(u16);

impl Known {
    fn bit(kind: Kind) -> u16 {
        1 << (kind as u16)
    }

    pub(crate) fn has(self, kind: Kind) -> bool {
        self.0 & Self::bit(kind) != 0
    }

    pub(crate) fn learn(&mut self, kind: Kind) {
        self.0 |= Self::bit(kind);
    }
}

/// One episode of a lite task.
#[derive(Clone, Debug)]
pub(crate) struct Game {
    pub task: Task,
    pub room: Room,
    pub rng: ComponentRng,
    pub hero: (i32, i32),
    pub hp: i32,
    pub hpmax: i32,
    pub attributes: Attributes,
    /// NetHack's `moves`, shown as `blstats[TIME]`.
    pub time: i32,
    pub stairs: (i32, i32),
    /// Objects per room cell, bottom first: the last one is displayed.
    pub floor: Vec<Vec<Obj>>,
    /// The inventory in NetHack's list order; every object has its letter in `invlet`.
    pub inv: Vec<Obj>,
    /// NetHack's `lastinvnr`: index (0..52) of the last letter handed out.
    pub last_invnr: usize,
    pub levitating: bool,
    pub monsters: Vec<Monster>,
    pub prompt: Prompt,
    pub tty: Tty,
    /// The final message line of the previous step (the RUSH prefix repeats it).
    pub prev_message: String,
    pub known: Known,
    pub steps: u32,
    pub end: EndStatus,
    pub dead: bool,
    /// The inventory changed in the last step (the observation re-renders it).
    pub inventory_dirty: bool,
}

/// The result of one primitive step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Outcome {
    pub reward: f64,
    pub end: EndStatus,
}

impl Game {
    /// A fresh episode from a spawn.
    pub(crate) fn new(task: Task, spawn: Spawn, rng: ComponentRng) -> Self {
        let room = task.room();
        let mut floor = vec![Vec::new(); room.cells()];
        for ((x, y), obj) in spawn.objects {
            floor[room.index(x, y)].push(obj);
        }
        let mut game = Self {
            task,
            room,
            rng,
            hero: spawn.hero,
            hp: HERO_HP,
            hpmax: HERO_HP,
            attributes: spawn.attributes,
            time: 1,
            stairs: spawn.hero,
            floor,
            inv: spawn.inventory,
            last_invnr: 4,
            levitating: false,
            monsters: Vec::new(),
            prompt: Prompt::None,
            tty: Tty::default(),
            prev_message: String::new(),
            known: Known::default(),
            steps: 0,
            end: EndStatus::Running,
            dead: false,
            inventory_dirty: true,
        };
        game.tty
            .put("Hello Agent, welcome to NetHack!  You are a neutral human Caveman.");
        game.look_here();
        game.prev_message.push_str(game.tty.last());
        game
    }

    /// Takes one action of the task's action set; the episode must be running.
    pub(crate) fn step(&mut self, command: Command) -> Outcome {
        self.prev_message.clear();
        self.prev_message.push_str(self.tty.last());
        self.tty.clear();
        self.inventory_dirty = false;
        let time_before = self.time;
        match std::mem::take(&mut self.prompt) {
            Prompt::None => self.command(command),
            open => self.answer(open, command.key()),
        }
        self.steps += 1;
        let event = self.task.reward_event();
        // NLE's time penalty applies to every step that took no game time, the time-limit
        // step included; a death pays 0 and the task's event its reward.
        let penalty = if self.time == time_before { -0.01 } else { 0.0 };
        let (reward, end) = if self.dead {
            (0.0, EndStatus::Death)
        } else if self.steps >= MAX_EPISODE_STEPS {
            (penalty, EndStatus::Aborted)
        } else if event.fires(self.tty.last()) {
            (event.reward(self.levitating), EndStatus::TaskSuccessful)
        } else {
            (penalty, EndStatus::Running)
        };
        self.end = end;
        Outcome { reward, end }
    }

    // ----- the clock ---------------------------------------------------------------------

    /// Game turns pass: the monsters move, and the hero regenerates (XL 1: +1 HP whenever
    /// the clock reaches a multiple of 15).
    pub(crate) fn pass_turns(&mut self, turns: i32) {
        for _ in 0..turns {
            if self.dead {
                return;
            }
            self.monsters_act();
            self.time += 1;
            if self.hp < self.hpmax && self.time % 15 == 0 {
                self.hp += 1;
            }
        }
    }

    /// Damage to the hero; prints "You die..." and marks the death when HP drops below 1.
    pub(crate) fn lose_hp(&mut self, damage: i32) -> bool {
        self.hp -= damage;
        if self.hp < 1 && !self.dead {
            self.dead = true;
            self.tty.put("You die...");
        }
        self.dead
    }

    // ----- the floor ---------------------------------------------------------------------

    pub(crate) fn cell(&self, (x, y): (i32, i32)) -> &Vec<Obj> {
        &self.floor[self.room.index(x, y)]
    }

    pub(crate) fn cell_mut(&mut self, (x, y): (i32, i32)) -> &mut Vec<Obj> {
        let i = self.room.index(x, y);
        &mut self.floor[i]
    }

    /// Puts `obj` on top of the floor at `at`; an identical stack there merges into it
    /// (`stackobj` keeps the new object, so the merged stack is on top).
    pub(crate) fn place_object(&mut self, at: (i32, i32), mut obj: Obj) {
        let cell = self.cell_mut(at);
        if let Some(i) = cell.iter().position(|o| o.merges_with(&obj)) {
            obj.quan += cell.remove(i).quan;
        }
        cell.push(obj);
    }

    pub(crate) fn monster_at(&self, pos: (i32, i32)) -> Option<usize> {
        self.monsters.iter().position(|m| m.pos == pos)
    }

    /// `look_here` after arriving on a square (no message while levitating or for piles).
    pub(crate) fn look_here(&mut self) {
        if self.levitating {
            return;
        }
        let here = self.cell(self.hero);
        if here.len() != 1 {
            return;
        }
        let text = format!("You see here {}.", self.name_of(&here[0]));
        if self.hero == self.stairs {
            self.tty.put("There is a staircase up here.");
        }
        self.tty.put(&text);
    }

    // ----- the inventory -----------------------------------------------------------------

    /// `doname` with the hero's knowledge of the type.
    pub(crate) fn name_of(&self, obj: &Obj) -> String {
        obj.name(self.known.has(obj.kind))
    }

    pub(crate) fn inv_index(&self, letter: u8) -> Option<usize> {
        self.inv.iter().position(|o| o.invlet == letter)
    }

    pub(crate) fn quivered(&self) -> Option<usize> {
        self.inv.iter().position(|o| o.worn == Worn::Quivered)
    }

    /// `addinv`: merges `obj` into a stack (the quiver first) or gives it a letter
    /// (`assigninvlet`: its remembered letter when free, else the next free one after
    /// `lastinvnr`) and files it in letter order. Returns the index of the stack that holds it.
    pub(crate) fn add_to_inventory(&mut self, mut obj: Obj) -> usize {
        self.inventory_dirty = true;
        obj.worn = Worn::No;
        let quiver_first = self.quivered().into_iter();
        let others = 0..self.inv.len();
        for i in quiver_first.chain(others) {
            if self.inv[i].merges_with(&obj) {
                self.inv[i].quan += obj.quan;
                return i;
            }
        }
        let in_use = |letter: u8, inv: &[Obj]| inv.iter().any(|o| o.invlet == letter);
        if obj.invlet == 0 || in_use(obj.invlet, &self.inv) {
            let mut i = self.last_invnr;
            loop {
                i = (i + 1) % 52;
                let letter = letter_of(i);
                if !in_use(letter, &self.inv) {
                    obj.invlet = letter;
                    self.last_invnr = i;
                    break;
                }
                if i == self.last_invnr {
                    obj.invlet = b'#';
                    break;
                }
            }
        }
        // The inventory list is kept in letter order (a..z, then A..Z).
        let rank = |l: u8| (l.is_ascii_uppercase(), l);
        let at = self
            .inv
            .partition_point(|o| rank(o.invlet) < rank(obj.invlet));
        self.inv.insert(at, obj);
        at
    }

    /// Takes `quan` units of inventory slot `i` out (the slot goes when it empties).
    pub(crate) fn take_from_inventory(&mut self, i: usize, quan: u32) -> Obj {
        self.inventory_dirty = true;
        let stack = &mut self.inv[i];
        if stack.quan > quan {
            stack.quan -= quan;
            let mut part = stack.clone();
            part.quan = quan;
            part.worn = Worn::No;
            part
        } else {
            self.inv.remove(i)
        }
    }

    /// The prinv line "f - a pair of jungle boots." for inventory slot `i`.
    pub(crate) fn prinv(&self, i: usize) -> String {
        let obj = &self.inv[i];
        format!("{} - {}.", char::from(obj.invlet), self.name_of(obj))
    }

    // ----- levitation --------------------------------------------------------------------

    /// Starts levitating, with the blessed-item message.
    pub(crate) fn float_up(&mut self) {
        self.tty.put("You start to float in the air!");
        self.levitating = true;
    }

    /// The next free room cell next to the hero, if any (where a released monster appears).
    pub(crate) fn free_neighbour(&mut self) -> Option<(i32, i32)> {
        let mut free = Vec::with_capacity(8);
        for d in Dir::ALL {
            let (dx, dy) = d.delta();
            let p = (self.hero.0 + dx, self.hero.1 + dy);
            if self.room.contains(p.0, p.1) && self.monster_at(p).is_none() {
                free.push(p);
            }
        }
        (!free.is_empty()).then(|| free[self.rng.rn2(free.len() as u32) as usize])
    }
}

/// Inventory letter number `i` (0..52): a..z then A..Z.
pub(crate) fn letter_of(i: usize) -> u8 {
    if i < 26 {
        b'a' + i as u8
    } else {
        b'A' + (i - 26) as u8
    }
}
