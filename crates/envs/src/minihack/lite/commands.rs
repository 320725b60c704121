//! Commands given with no prompt open: moving, picking up, opening the use prompts, firing.
//! Every message and time cost here is measured on the real game (`docs/minihack-game.md`,
//! "Commands and prompts").

use super::game::{Aim, Game, Prompt, Use};
use super::objects::{Kind, Worn};
use crate::minihack::task::{Command, Dir};

impl Game {
    /// Dispatches a command with no prompt open.
    pub(crate) fn command(&mut self, command: Command) {
        match command {
            Command::Move(dir) => {
                self.walk(dir);
            }
            Command::Pickup => self.pickup(),
            Command::Wear => self.open_use_prompt(Use::Wear),
            Command::PutOn => self.open_use_prompt(Use::PutOn),
            Command::Quaff => self.open_use_prompt(Use::Quaff),
            Command::Zap => self.open_use_prompt(Use::Zap),
            Command::Apply => self.open_use_prompt(Use::Apply),
            Command::Fire => self.fire(),
            Command::Read => self.tty.put("You don't have anything to read."),
            Command::Rush => {
                // The prefix prints nothing: the top line still shows the previous message.
                if !self.prev_message.is_empty() {
                    let stale = std::mem::take(&mut self.prev_message);
                    self.tty.put(&stale);
                    self.prev_message = stale;
                }
                self.prompt = Prompt::Rush;
            }
        }
    }

    /// The cell one step from the hero in `dir`, if it is in the room.
    pub(crate) fn ahead(&self, dir: Dir) -> Option<(i32, i32)> {
        let (dx, dy) = dir.delta();
        let p = (self.hero.0 + dx, self.hero.1 + dy);
        self.room.contains(p.0, p.1).then_some(p)
    }

    /// One step; returns whether the hero moved.
    pub(crate) fn walk(&mut self, dir: Dir) -> bool {
        let Some(next) = self.ahead(dir) else {
            self.tty.put("It's solid stone.");
            return false;
        };
        if let Some(m) = self.monster_at(next) {
            self.bump_into_monster(m);
            return false;
        }
        self.hero = next;
        self.pass_turns(1);
        self.look_here();
        true
    }

    /// `g` + direction: runs until stone, a monster ahead, the stairs or an object underfoot
    /// (unless levitating), and stops where NetHack's `lookaround` sees the stairs or a
    /// monster next to the hero, unless behind him (`docs/minihack-game.md`, "Commands and
    /// prompts").
    pub(crate) fn rush(&mut self, dir: Dir) {
        if !self.walk(dir) {
            return;
        }
        let (dx, dy) = dir.delta();
        loop {
            if self.dead {
                return;
            }
            let standing_on_objects = !self.levitating && !self.cell(self.hero).is_empty();
            if standing_on_objects || self.hero == self.stairs || self.lookaround_stops(dx, dy) {
                return;
            }
            match self.ahead(dir) {
                Some(next) if self.monster_at(next).is_none() => {
                    self.hero = next;
                    self.pass_turns(1);
                    self.look_here();
                }
                Some(_) => return,
                None => {
                    self.tty.put("It's solid stone.");
                    return;
                }
            }
        }
    }

    /// NetHack's `lookaround` for rush mode: stop when the stairs or a monster are next to
    /// the hero, unless they are behind him.
    fn lookaround_stops(&self, dx: i32, dy: i32) -> bool {
        let (ux, uy) = self.hero;
        let neighbours = (-1..=1).flat_map(|ox| (-1..=1).map(move |oy| (ux + ox, uy + oy)));
        for (x, y) in neighbours.filter(|&p| p != (ux, uy)) {
            if self.monsters.iter().any(|m| m.pos == (x, y) && !m.tame) {
                return true;
            }
            if (x, y) != self.stairs {
                continue;
            }
            if (x, y) == (ux - dx, uy - dy) {
                continue;
            }
            let behind = (x == ux - dx && y != uy + dy) || (y == uy - dy && x != ux + dx);
            if !behind {
                return true;
            }
        }
        false
    }

    fn pickup(&mut self) {
        let here = self.cell(self.hero).len();
        if here == 0 {
            self.tty.put(if self.hero == self.stairs {
                "The stairs are solidly fixed to the floor."
            } else {
                "There is nothing here to pick up."
            });
            return;
        }
        if self.levitating {
            self.tty.put("You cannot reach the floor.");
            return;
        }
        if here > 1 {
            // The "Pick up what?" menu is dismissed by NLE: nothing happens.
            return;
        }
        let obj = self.cell_mut(self.hero).pop().expect("one object here");
        let quan = obj.quan;
        let was_thrown = obj.was_thrown;
        let ammo = obj.is_missile();
        let i = self.add_to_inventory(obj);
        if was_thrown && ammo && self.quivered().is_none() {
            self.inv[i].worn = Worn::Quivered; // pickup_thrown refills an empty quiver
        }
        self.inv[i].was_thrown = false;
        let line = self.prinv_count(i, quan);
        self.tty.put(&line);
        self.pass_turns(1);
    }

    /// The held objects a use prompt lists, and whether an "acceptable but unlisted" object
    /// is held (which makes getobj accept every letter).
    pub(crate) fn use_candidates(&self, use_: Use) -> (Vec<u8>, bool) {
        let mut listed = Vec::new();
        let mut unlisted = false;
        for obj in &self.inv {
            let unworn = obj.worn == Worn::No || obj.worn == Worn::Quivered;
            let (lists, accepts) = match (use_, obj.kind) {
                (Use::Wear, Kind::LevitationBoots) => (unworn, false),
                (Use::Wear, Kind::RingOfLevitation) => (false, unworn),
                (Use::PutOn, Kind::RingOfLevitation) => (unworn, false),
                (Use::PutOn, Kind::LevitationBoots) => (false, unworn),
                (Use::Quaff, Kind::PotionOfLevitation) => (true, false),
                (Use::Zap, Kind::WandOfCold) => (true, false),
                (Use::Apply, Kind::WandOfCold | Kind::FrostHorn) => (true, false),
                (Use::Apply, Kind::PotionOfLevitation) => {
                    (false, !self.known.has(Kind::PotionOfLevitation))
                }
                (Use::Throw, Kind::Club | Kind::Sling) => (true, false),
                _ => (false, false),
            };
            if lists {
                listed.push(obj.invlet);
            }
            unlisted |= accepts;
        }
        (listed, unlisted)
    }

    /// W / P / q / z / a with no prompt open.
    fn open_use_prompt(&mut self, use_: Use) {
        let (listed, unlisted) = self.use_candidates(use_);
        if listed.is_empty() && !unlisted {
            self.tty.put(match use_ {
                Use::Wear => "You don't have anything else to wear.",
                Use::PutOn => "You don't have anything else to put on.",
                Use::Quaff => "You don't have anything to drink.",
                Use::Zap => "You don't have anything to zap.",
                Use::Apply => "You don't have anything to use or apply.",
                Use::Throw => unreachable!("the throw prompt always opens"),
            });
            return;
        }
        self.show_use_prompt(use_);
    }

    /// Prints the getobj prompt of `use_` and leaves it open.
    pub(crate) fn show_use_prompt(&mut self, use_: Use) {
        let (listed, _) = self.use_candidates(use_);
        let verb = match use_ {
            Use::Wear => "wear",
            Use::PutOn => "put on",
            Use::Quaff => "drink",
            Use::Zap => "zap",
            Use::Apply => "use or apply",
            Use::Throw => "throw",
        };
        let text = if listed.is_empty() {
            format!("What do you want to {verb}? [*] ")
        } else {
            format!(
                "What do you want to {verb}? [{} or ?*] ",
                compactify(&listed)
            )
        };
        self.tty.prompt(&text);
        self.prompt = Prompt::GetObj(use_);
    }

    /// `f`: throw from the quiver, or ask what to throw when it is empty.
    fn fire(&mut self) {
        if let Some(i) = self.quivered() {
            let letter = self.inv[i].invlet;
            self.tty.prompt("In what direction? ");
            self.prompt = Prompt::Direction(Aim::Throw(letter));
        } else {
            self.tty.put("You have no ammunition readied.");
            self.show_use_prompt(Use::Throw);
        }
    }
}

/// NetHack's letter list: runs of three or more consecutive letters become "a-c".
fn compactify(letters: &[u8]) -> String {
    let mut sorted = letters.to_vec();
    sorted.sort_unstable_by_key(|&l| (l.is_ascii_uppercase(), l));
    let mut out = String::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[j] + 1 {
            j += 1;
        }
        out.push(char::from(sorted[i]));
        if j >= i + 2 {
            out.push('-');
            out.push(char::from(sorted[j]));
        } else if j == i + 1 {
            out.push(char::from(sorted[j]));
        }
        i = j + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::compactify;

    #[test]
    fn letter_lists_compact_runs_of_three() {
        assert_eq!(compactify(b"ab"), "ab");
        assert_eq!(compactify(b"fgh"), "f-h");
        assert_eq!(compactify(b"hf"), "fh");
    }
}
