//! Answers to open prompts: getobj letters, the ring finger, Improvise?, break-wand, directions.
//! No action is ESC, so a getobj prompt stays open until a held letter answers it.

use super::bolt::{self, Chance};
use super::game::{Aim, Game, Prompt, Use};
use super::objects::{Kind, Worn};
use crate::minihack::task::Dir;

impl Game {
    /// Answers the prompt `open` with `key`.
    pub(crate) fn answer(&mut self, open: Prompt, key: u8) {
        match open {
            Prompt::None => unreachable!("no prompt to answer"),
            Prompt::GetObj(use_) => match self.inv_index(key) {
                Some(i) => self.use_object(use_, i),
                None => {
                    self.tty.put("You don't have that object.");
                    self.show_use_prompt(use_);
                }
            },
            Prompt::RingFinger(letter) => match key {
                b'r' | b'l' => self.put_on_ring(letter, key == b'r'),
                _ => self.reprompt(open, "Which ring-finger, Right or Left? [rl] "),
            },
            Prompt::Improvise(letter) => match key {
                b'y' => self.play_horn(letter),
                b'n' => {
                    self.tty
                        .prompt("What tune are you playing? [5 notes, A-G] ");
                    self.tty.put("Never mind.");
                }
                b'q' => self.tty.put("Never mind."),
                _ => self.reprompt(open, "Improvise? [ynq] (q) "),
            },
            Prompt::BreakWand(letter) => {
                let text = self.break_wand_question(letter);
                match key {
                    b'y' => self.break_wand(letter),
                    b'n' => {
                        self.tty.prompt(&text);
                        self.tty.echo(b'n');
                    }
                    _ => self.reprompt(open, &text),
                }
            }
            Prompt::Direction(aim) => match Dir::from_key(key) {
                Some(dir) => self.aim(aim, dir),
                None => self.strange_direction(aim),
            },
            Prompt::Rush => match Dir::from_key(key) {
                Some(dir) => self.rush(dir),
                None => self.tty.put("Invalid direction for 'g' prefix."),
            },
        }
    }

    fn reprompt(&mut self, open: Prompt, text: &str) {
        self.tty.prompt(text);
        self.prompt = open;
    }

    /// A held object chosen at a getobj prompt (`docs/minihack-game.md`, "Commands and
    /// prompts").
    fn use_object(&mut self, use_: Use, i: usize) {
        let (_, allow_all) = self.use_candidates(use_);
        let kind = self.inv[i].kind;
        let letter = self.inv[i].invlet;
        let unworn = self.inv[i].worn == Worn::No;
        match (use_, kind) {
            (Use::Wear | Use::PutOn, Kind::LevitationBoots) if unworn => self.wear_boots(i),
            (Use::Wear | Use::PutOn, Kind::RingOfLevitation) if unworn => {
                self.tty.prompt("Which ring-finger, Right or Left? [rl] ");
                self.prompt = Prompt::RingFinger(letter);
            }
            (Use::Wear | Use::PutOn, _) => {
                // getobj lets the item through when a wearable of the other command's class
                // is held, or when the class is in its list (armour for W; tools for P).
                let in_class = match use_ {
                    Use::Wear => matches!(kind, Kind::LeatherArmor | Kind::FrostHorn),
                    _ => kind == Kind::FrostHorn,
                };
                if allow_all || in_class {
                    self.tty.put("You can't wear that!");
                } else if use_ == Use::Wear {
                    self.tty.put("That is a silly thing to wear.");
                } else {
                    self.tty.put("That is a silly thing to put on.");
                }
            }
            (Use::Quaff, Kind::PotionOfLevitation) => self.quaff(i),
            (Use::Quaff, _) => self.tty.put("That is a silly thing to drink."),
            (Use::Zap, Kind::WandOfCold) => self.zap_wand(i),
            (Use::Zap, _) => self.tty.put("That is a silly thing to zap."),
            (Use::Apply, Kind::FrostHorn) => {
                self.tty.prompt("Improvise? [ynq] (q) ");
                self.prompt = Prompt::Improvise(letter);
            }
            (Use::Apply, Kind::WandOfCold) => {
                let text = self.break_wand_question(letter);
                self.tty.prompt(&text);
                self.prompt = Prompt::BreakWand(letter);
            }
            (Use::Apply, Kind::Club | Kind::Sling) => {
                self.tty.put("Sorry, I don't know how to use that.");
            }
            (Use::Apply, _) if allow_all => self.tty.put("Sorry, I don't know how to use that."),
            (Use::Apply, _) => self.tty.put("That is a silly thing to use or apply."),
            (Use::Throw, _) => self.ready_to_throw(i),
        }
    }

    /// Wearing the levitation boots takes two turns and identifies them.
    fn wear_boots(&mut self, i: usize) {
        self.inventory_dirty = true;
        let boots = &mut self.inv[i];
        boots.worn = Worn::Boots;
        boots.spe_known = true;
        self.known.learn(Kind::LevitationBoots);
        self.tty.put("You finish your dressing maneuver.");
        self.float_up();
        self.pass_turns(2);
    }

    fn put_on_ring(&mut self, letter: u8, right: bool) {
        let Some(i) = self.inv_index(letter) else {
            return;
        };
        self.inventory_dirty = true;
        self.inv[i].worn = if right {
            Worn::RightRing
        } else {
            Worn::LeftRing
        };
        self.float_up();
        self.known.learn(Kind::RingOfLevitation);
        let line = self.prinv(i);
        self.tty.put(&line);
        self.pass_turns(1);
    }

    /// `zappable`: a charge is used when the wand is chosen, before the direction.
    fn zap_wand(&mut self, i: usize) {
        let letter = self.inv[i].invlet;
        let spe = self.inv[i].spe;
        if spe < 0 || (spe == 0 && self.rng.rn2(121) != 0) {
            self.tty.put("Nothing happens.");
            self.pass_turns(1);
            return;
        }
        if spe == 0 {
            self.tty
                .put("You wrest one last charge from the worn-out wand.");
        }
        self.inv[i].spe -= 1;
        self.tty.prompt("In what direction? ");
        self.prompt = Prompt::Direction(Aim::Zap(letter));
    }

    /// Improvise `y`: a charged frost horn asks for a direction; an empty one is a tooled horn.
    fn play_horn(&mut self, letter: u8) {
        let Some(i) = self.inv_index(letter) else {
            return;
        };
        let horn = if self.known.has(Kind::FrostHorn) {
            "You start playing your frost horn."
        } else {
            "You start playing your horn."
        };
        self.tty.put(horn);
        if self.inv[i].spe > 0 {
            self.inv[i].spe -= 1;
            self.tty.prompt("In what direction? ");
            self.prompt = Prompt::Direction(Aim::Horn(letter));
        } else {
            self.tty.put("You produce a frightful, grave sound.");
            self.pass_turns(1);
        }
    }

    fn break_wand_question(&self, letter: u8) -> String {
        let name = self
            .inv_index(letter)
            .map(|i| {
                let obj = &self.inv[i];
                let mut one = obj.clone();
                one.worn = Worn::No;
                let full = self.name_of(&one);
                full.trim_start_matches("a ")
                    .trim_start_matches("an ")
                    .to_owned()
            })
            .unwrap_or_default();
        format!("Are you really sure you want to break your {name}? [yn] (n) ")
    }

    /// Breaking a wand of cold: the explosion kills the caveman (measured in every trial).
    fn break_wand(&mut self, letter: u8) {
        let Some(i) = self.inv_index(letter) else {
            return;
        };
        let name = self.break_wand_question(letter);
        let name = name
            .trim_start_matches("Are you really sure you want to break your ")
            .trim_end_matches("? [yn] (n) ")
            .to_owned();
        self.take_from_inventory(i, 1);
        self.tty.put(&format!(
            "Raising your {name} high above your head, you break it in two!"
        ));
        self.tty.put("You are caught in the ball of cold!");
        self.tty.put("It is fatal.");
        self.hp = 0;
        self.dead = true;
    }

    /// A non-direction key at a direction prompt.
    fn strange_direction(&mut self, aim: Aim) {
        self.tty.put("What a strange direction!");
        match aim {
            Aim::Throw(_) => {}
            Aim::Zap(letter) => {
                if let Some(i) = self.inv_index(letter) {
                    let name = self.the_xname(i);
                    self.tty.put(&format!("{name} glows and fades."));
                    self.after_zap(i);
                }
                self.pass_turns(1);
            }
            Aim::Horn(_) => {
                self.tty.put("The horn vibrates.");
                self.pass_turns(1);
            }
        }
    }

    /// "The silver wand" / "The wand of cold".
    fn the_xname(&self, i: usize) -> String {
        let mut one = self.inv[i].clone();
        one.worn = Worn::No;
        one.quan = 1;
        let name = self.name_of(&one);
        let bare = name
            .strip_prefix("an ")
            .or_else(|| name.strip_prefix("a "))
            .unwrap_or(&name);
        format!("The {bare}")
    }

    /// A wand whose last (wrested) charge was used turns to dust.
    fn after_zap(&mut self, i: usize) {
        if self.inv[i].spe < 0 {
            let name = self.the_xname(i);
            self.tty.put(&format!("{name} turns to dust."));
            self.take_from_inventory(i, 1);
        }
    }

    /// A direction at a direction prompt.
    fn aim(&mut self, aim: Aim, dir: Dir) {
        match aim {
            Aim::Zap(letter) => {
                let Some(i) = self.inv_index(letter) else {
                    return;
                };
                self.cold_bolt(dir, bolt::WAND_DICE);
                self.known.learn(Kind::WandOfCold);
                self.inventory_dirty = true;
                if !self.dead {
                    self.after_zap(i);
                }
                self.pass_turns_unless_dead();
            }
            Aim::Horn(_) => {
                let nd = bolt::frost_horn_dice(&mut self.rng);
                self.cold_bolt(dir, nd);
                self.known.learn(Kind::FrostHorn);
                self.inventory_dirty = true;
                self.pass_turns_unless_dead();
            }
            Aim::Throw(letter) => self.throw(letter, dir),
        }
    }

    /// The snapshot of a death is taken before the clock moves (measured: dT 0).
    fn pass_turns_unless_dead(&mut self) {
        if !self.dead {
            self.pass_turns(1);
        }
    }

    /// A bolt of cold with `nd` damage dice from the hero.
    fn cold_bolt(&mut self, dir: Dir, nd: u32) {
        let Game {
            room,
            hero,
            rng,
            tty,
            hp,
            inv,
            ..
        } = self;
        let mut died = false;
        bolt::buzz(
            *room,
            *hero,
            dir.delta(),
            super::game::HERO_AC,
            rng,
            tty,
            |rng, tty| {
                // zhitu: d(nd, 6) damage, then 1 in 3 that carried potions may shatter.
                let damage = rng.d(nd, 6);
                if rng.rn2(3) == 0 {
                    for obj in inv
                        .iter_mut()
                        .filter(|o| o.kind == Kind::PotionOfLevitation)
                    {
                        let extra = rng.rnd(4) as i32;
                        let shattered = (0..obj.quan).filter(|_| rng.rn2(3) == 0).count() as u32;
                        if shattered == 0 {
                            continue;
                        }
                        tty.put(if shattered == obj.quan {
                            if obj.quan == 1 {
                                "Your potion freezes and shatters!"
                            } else {
                                "Your potions freeze and shatter!"
                            }
                        } else if shattered == 1 {
                            "One of your potions freezes and shatters!"
                        } else {
                            "Some of your potions freeze and shatter!"
                        });
                        obj.quan -= shattered;
                        *hp -= extra;
                    }
                    inv.retain(|o| o.quan > 0);
                }
                *hp -= damage;
                if *hp < 1 {
                    tty.put("You die...");
                    died = true;
                }
                died
            },
        );
        self.dead |= died;
        self.inventory_dirty = true;
    }
}
