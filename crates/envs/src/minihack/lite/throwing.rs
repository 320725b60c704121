//! Throwing (FIRE): readying, the flight, landing, and the levitating hero's recoil.

use super::bolt::Chance;
use super::game::{Aim, Game, Prompt};
use super::objects::{Kind, Worn};
use crate::minihack::task::Dir;

impl Game {
    /// A letter chosen at the "What do you want to throw?" prompt: worn or wielded things are
    /// thrown as they are; anything else is readied in the quiver first ("You ready: ...").
    pub(crate) fn ready_to_throw(&mut self, i: usize) {
        let letter = self.inv[i].invlet;
        if self.inv[i].worn == Worn::No {
            // prinv("You ready:") runs with the quiver bit cleared: no "(in quiver pouch)".
            let line = format!("You ready: {}", self.prinv(i));
            self.tty.put(&line);
            self.inv[i].worn = Worn::Quivered;
            self.inventory_dirty = true;
        }
        self.tty.prompt("In what direction? ");
        self.prompt = Prompt::Direction(Aim::Throw(letter));
    }

    /// Throws one object of inventory letter `letter` in `dir`.
    pub(crate) fn throw(&mut self, letter: u8, dir: Dir) {
        let Some(i) = self.inv_index(letter) else {
            return;
        };
        let mut obj = self.take_from_inventory(i, 1);
        obj.worn = Worn::No;
        obj.was_thrown = true;
        // urange = ACURRSTR / 2, less the object's weight / 40 (0 for every object here).
        let urange = self.attributes.str25() / 2;
        let mut range = urange.max(1);
        let mut recoil = 0;
        if self.levitating {
            // Newton's third law: the hero is pushed back, and the object flies less far.
            recoil = (urange - range).max(1);
            range = (range - recoil).max(1);
        }
        let (dx, dy) = dir.delta();
        let mut land = self.hero;
        for _ in 0..range {
            let next = (land.0 + dx, land.1 + dy);
            if !self.room.contains(next.0, next.1) {
                break;
            }
            land = next;
        }
        if obj.breaks_when_thrown() {
            // breakmsg: "A milky potion shatters!", "A glass wand shatters into a thousand pieces!"
            let name = self.name_of(&obj);
            let pieces = if obj.kind == Kind::WandOfCold {
                " into a thousand pieces"
            } else {
                ""
            };
            let mut text = format!("{name} shatters{pieces}!");
            text[..1].make_ascii_uppercase();
            self.tty.put(&text);
            let (ddx, ddy) = (land.0 - self.hero.0, land.1 - self.hero.1);
            if obj.kind == Kind::PotionOfLevitation && ddx * ddx + ddy * ddy <= 2 {
                self.tty.put("You smell a peculiar odor...");
            }
        } else {
            self.place_object(land, obj);
        }
        if recoil > 0 {
            self.hurtle((-dx, -dy));
        }
        if !self.dead {
            self.pass_turns(1);
        }
    }

    /// `hurtle` by one cell: the hero floats back, or bumps into stone for rnd(3) damage.
    fn hurtle(&mut self, (dx, dy): (i32, i32)) {
        self.tty.put("You float in the opposite direction.");
        let next = (self.hero.0 + dx, self.hero.1 + dy);
        if self.room.contains(next.0, next.1) && self.monster_at(next).is_none() {
            self.hero = next;
        } else {
            self.tty.put("Ouch!");
            let damage = self.rng.rnd(3) as i32;
            self.lose_hp(damage);
        }
    }

    /// The pickup line, naming the picked-up count with the stack's letter and suffix:
    /// "c - 2 uncursed flint stones (in quiver pouch)."
    pub(crate) fn prinv_count(&self, i: usize, quan: u32) -> String {
        let mut shown = self.inv[i].clone();
        shown.quan = quan;
        format!("{} - {}.", char::from(shown.invlet), self.name_of(&shown))
    }
}
