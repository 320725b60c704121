//! Quaffing, and the potion occupants: the milky potion's ghost and the smoky potion's djinni
//! (`docs/minihack-game.md`, "Levitation and the potion occupants"). They are the only
//! monsters of the tasks.

use super::bolt::Chance;
use super::game::Game;
use crate::minihack::glyphs;

/// NetHack's ghost names (`rndghostname`); one in seven ghosts takes the player's name.
const GHOST_NAMES: [&str; 33] = [
    "Adri",
    "Andries",
    "Andreas",
    "Bert",
    "David",
    "Dirk",
    "Emile",
    "Frans",
    "Fred",
    "Greg",
    "Hether",
    "Jay",
    "John",
    "Jon",
    "Karnov",
    "Kay",
    "Kenny",
    "Kevin",
    "Maud",
    "Michiel",
    "Mike",
    "Peter",
    "Robert",
    "Ron",
    "Tom",
    "Wilmar",
    "Nick Danger",
    "Phoenix",
    "Jiro",
    "Mizue",
    "Stephan",
    "Lance Braccus",
    "Shadowhawk",
];

/// The glyph of a tame djinni (`GLYPH_PET_OFF` + djinni).
const TAME_DJINNI: i16 = 692;

/// Chance that the milky potion's ghost emerges: 1 in 13 (`POTION_OCCUPANT_CHANCE(0)`).
const GHOST_ONE_IN: u32 = 13;
/// Chance that the smoky potion's djinni emerges: measured 32 in 755 quaffs (1 in 24),
/// not the source's 1 in 13.
const DJINNI_ONE_IN: u32 = 24;

/// Who a monster is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Occupant {
    Ghost(&'static str),
    Djinni,
}

/// A monster released from a potion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Monster {
    pub who: Occupant,
    pub pos: (i32, i32),
    pub hostile: bool,
    pub tame: bool,
}

impl Monster {
    /// The map glyph.
    pub(crate) fn glyph(&self) -> i16 {
        match (self.who, self.tame) {
            (Occupant::Ghost(_), _) => glyphs::GHOST,
            (Occupant::Djinni, false) => glyphs::DJINNI,
            (Occupant::Djinni, true) => TAME_DJINNI,
        }
    }

    fn name(&self) -> String {
        match self.who {
            Occupant::Ghost(name) if name.ends_with('s') => format!("{name}' ghost"),
            Occupant::Ghost(name) => format!("{name}'s ghost"),
            Occupant::Djinni => "The djinni".to_owned(),
        }
    }

    /// Movement per turn in twelfths (ghost speed 3, djinni 12).
    fn speed(&self) -> u32 {
        match self.who {
            Occupant::Ghost(_) => 3,
            Occupant::Djinni => 12,
        }
    }
}

impl Game {
    /// Quaffs one potion of levitation from inventory slot `i`.
    pub(crate) fn quaff(&mut self, i: usize) {
        let glyph = self.inv[i].glyph;
        self.take_from_inventory(i, 1);
        if glyph == glyphs::MILKY_POTION && self.rng.rn2(GHOST_ONE_IN) == 0 {
            self.ghost_from_bottle();
            return;
        }
        if glyph == glyphs::SMOKY_POTION && self.rng.rn2(DJINNI_ONE_IN) == 0 {
            self.djinni_from_bottle();
            self.pass_turns(1);
            return;
        }
        self.float_up();
        self.known.learn(super::objects::Kind::PotionOfLevitation);
        self.pass_turns(1);
    }

    fn ghost_from_bottle(&mut self) {
        let name = if self.rng.rn2(7) == 0 {
            "Agent"
        } else {
            GHOST_NAMES[self.rng.rn2(GHOST_NAMES.len() as u32) as usize]
        };
        // Ghosts pass through rock: any of the eight neighbours, stone included.
        let (dx, dy) = crate::minihack::task::Dir::ALL[self.rng.rn2(8) as usize].delta();
        self.monsters.push(Monster {
            who: Occupant::Ghost(name),
            pos: (self.hero.0 + dx, self.hero.1 + dy),
            hostile: true,
            tame: false,
        });
        self.tty
            .put("As you open the bottle, an enormous ghost emerges!");
        self.tty
            .put("You are frightened to death, and unable to move.");
        self.pass_turns(3);
        if !self.dead {
            self.tty.put("You regain your composure.");
        }
    }

    fn djinni_from_bottle(&mut self) {
        self.tty.put("In a cloud of smoke, a djinni emerges!");
        self.tty.put("The djinni speaks.");
        // Blessed potion: a wish 4 in 5, else tame / peaceful / vanishes / hostile.
        let chance = if self.rng.rn2(5) == 4 {
            self.rng.rnd(4)
        } else {
            0
        };
        let stays = |hostile: bool, tame: bool, game: &mut Game| {
            if let Some(pos) = game.free_neighbour() {
                game.monsters.push(Monster {
                    who: Occupant::Djinni,
                    pos,
                    hostile,
                    tame,
                });
            }
        };
        match chance {
            0 => {
                // NLE cancels the wish prompt; the real game then grants a random object,
                // which the port leaves out (documented deviation).
                self.tty
                    .put("\"I am in your debt.  I will grant one wish!\"");
                self.tty.put("You may wish for an object.");
                self.tty.prompt("For what do you wish? ");
            }
            1 => {
                self.tty.put("\"Thank you for freeing me!\"");
                stays(false, true, self);
            }
            2 => {
                self.tty.put("\"You freed me!\"");
                stays(false, false, self);
            }
            3 => {
                self.tty.put("\"It is about time!\"");
                self.tty.put("The djinni vanishes.");
            }
            _ => {
                self.tty.put("\"You disturbed me, fool!\"");
                stays(true, false, self);
            }
        }
    }

    /// Walking into a monster: attack a hostile one (and miss), swap with a tame one, and stop
    /// at a peaceful one.
    pub(crate) fn bump_into_monster(&mut self, m: usize) {
        let monster = self.monsters[m];
        if monster.tame {
            self.monsters[m].pos = self.hero;
            self.hero = monster.pos;
            self.tty.put("You swap places with your djinni.");
            self.pass_turns(1);
        } else if monster.hostile {
            let name = monster.name().to_lowercase();
            self.tty.put(&format!("You miss {name}."));
            self.pass_turns(1);
        } else {
            self.tty.put("You stop.  The djinni is in your way.");
        }
    }

    /// The monsters' moves for one turn: a hostile monster next to the hero attacks,
    /// otherwise it steps towards him.
    pub(crate) fn monsters_act(&mut self) {
        for m in 0..self.monsters.len() {
            let monster = self.monsters[m];
            if !monster.hostile || self.dead {
                continue;
            }
            // mcalcmove: speed / 12 moves per turn, randomly rounded.
            if self.rng.rn2(12) >= monster.speed() {
                continue;
            }
            let (dx, dy) = (self.hero.0 - monster.pos.0, self.hero.1 - monster.pos.1);
            if dx.abs() <= 1 && dy.abs() <= 1 {
                match monster.who {
                    Occupant::Ghost(_) => {
                        self.tty.put(&format!("{} touches you!", monster.name()));
                        self.lose_hp(1);
                    }
                    Occupant::Djinni => {
                        self.tty.put("The djinni hits!");
                        let damage = self.rng.d(2, 8);
                        self.lose_hp(damage);
                    }
                }
            } else {
                let next = (monster.pos.0 + dx.signum(), monster.pos.1 + dy.signum());
                let passes_rock = matches!(monster.who, Occupant::Ghost(_));
                if (passes_rock || self.room.contains(next.0, next.1))
                    && self.monster_at(next).is_none()
                {
                    self.monsters[m].pos = next;
                }
            }
        }
    }
}
