//! The eight MiniHack tasks: rooms, action sets and reward events (`docs/minihack-game.md`,
//! "Tasks").

use serde::{Deserialize, Serialize};

/// A compass direction, in NLE's `CompassDirection` order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dir {
    /// North (`k`).
    N,
    /// East (`l`).
    E,
    /// South (`j`).
    S,
    /// West (`h`).
    W,
    /// North-east (`u`).
    NE,
    /// South-east (`n`).
    SE,
    /// South-west (`b`).
    SW,
    /// North-west (`y`).
    NW,
}

impl Dir {
    /// All eight, in NLE order (N, E, S, W, NE, SE, SW, NW).
    pub const ALL: [Dir; 8] = [
        Dir::N,
        Dir::E,
        Dir::S,
        Dir::W,
        Dir::NE,
        Dir::SE,
        Dir::SW,
        Dir::NW,
    ];

    /// The (dx, dy) step; y grows southwards.
    pub const fn delta(self) -> (i32, i32) {
        match self {
            Dir::N => (0, -1),
            Dir::E => (1, 0),
            Dir::S => (0, 1),
            Dir::W => (-1, 0),
            Dir::NE => (1, -1),
            Dir::SE => (1, 1),
            Dir::SW => (-1, 1),
            Dir::NW => (-1, -1),
        }
    }

    /// The direction of a (dx, dy) step with components in −1..=1, not both 0.
    pub fn from_delta(dx: i32, dy: i32) -> Option<Dir> {
        Dir::ALL.into_iter().find(|d| d.delta() == (dx, dy))
    }

    /// The NetHack key (vi keys).
    pub const fn key(self) -> u8 {
        match self {
            Dir::N => b'k',
            Dir::E => b'l',
            Dir::S => b'j',
            Dir::W => b'h',
            Dir::NE => b'u',
            Dir::SE => b'n',
            Dir::SW => b'b',
            Dir::NW => b'y',
        }
    }

    /// The direction a key names, if it is a direction key.
    pub fn from_key(key: u8) -> Option<Dir> {
        Dir::ALL.into_iter().find(|d| d.key() == key)
    }

    /// Whether the direction is diagonal.
    pub const fn is_diagonal(self) -> bool {
        let (dx, dy) = self.delta();
        dx != 0 && dy != 0
    }
}

/// A primitive command of the restricted action sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Command {
    /// Move one square (or answer a direction prompt).
    Move(Dir),
    /// `,` pick up.
    Pickup,
    /// `z` zap a wand.
    Zap,
    /// `W` wear.
    Wear,
    /// `a` apply.
    Apply,
    /// `q` quaff.
    Quaff,
    /// `P` put on.
    PutOn,
    /// `f` fire from the quiver.
    Fire,
    /// `r` read.
    Read,
    /// `g` rush prefix.
    Rush,
}

impl Command {
    /// The NetHack key the command sends; prompts read it as a letter.
    pub const fn key(self) -> u8 {
        match self {
            Command::Move(d) => d.key(),
            Command::Pickup => b',',
            Command::Zap => b'z',
            Command::Wear => b'W',
            Command::Apply => b'a',
            Command::Quaff => b'q',
            Command::PutOn => b'P',
            Command::Fire => b'f',
            Command::Read => b'r',
            Command::Rush => b'g',
        }
    }

    /// NLE's name of the command.
    pub const fn name(self) -> &'static str {
        match self {
            Command::Move(Dir::N) => "N",
            Command::Move(Dir::E) => "E",
            Command::Move(Dir::S) => "S",
            Command::Move(Dir::W) => "W",
            Command::Move(Dir::NE) => "NE",
            Command::Move(Dir::SE) => "SE",
            Command::Move(Dir::SW) => "SW",
            Command::Move(Dir::NW) => "NW",
            Command::Pickup => "PICKUP",
            Command::Zap => "ZAP",
            Command::Wear => "WEAR",
            Command::Apply => "APPLY",
            Command::Quaff => "QUAFF",
            Command::PutOn => "PUTON",
            Command::Fire => "FIRE",
            Command::Read => "READ",
            Command::Rush => "RUSH",
        }
    }
}

/// An action set: the eight compass moves (NLE order), then the given commands.
macro_rules! with_compass {
    ($($rest:expr),* $(,)?) => {
        [
            Command::Move(Dir::N),
            Command::Move(Dir::E),
            Command::Move(Dir::S),
            Command::Move(Dir::W),
            Command::Move(Dir::NE),
            Command::Move(Dir::SE),
            Command::Move(Dir::SW),
            Command::Move(Dir::NW),
            $($rest),*
        ]
    };
}

const BOOTS_ACTIONS: [Command; 11] = with_compass!(Command::Pickup, Command::Wear, Command::Fire);
const POTION_ACTIONS: [Command; 11] = with_compass!(Command::Pickup, Command::Quaff, Command::Fire);
const RING_ACTIONS: [Command; 12] = with_compass!(
    Command::Pickup,
    Command::PutOn,
    Command::Fire,
    Command::Read,
);
const HORN_ACTIONS: [Command; 11] = with_compass!(Command::Pickup, Command::Apply, Command::Fire);
const WAND_ACTIONS: [Command; 11] = with_compass!(Command::Pickup, Command::Zap, Command::Fire);
const RANDOM_ACTIONS: [Command; 12] =
    with_compass!(Command::Pickup, Command::Zap, Command::Apply, Command::Fire,);
const CUSTOM_ACTIONS: [Command; 17] = with_compass!(
    Command::Pickup,
    Command::Zap,
    Command::Wear,
    Command::Apply,
    Command::Quaff,
    Command::PutOn,
    Command::Fire,
    Command::Read,
    Command::Rush,
);

/// The levitation messages of MiniHack's `skills_levitate` (any one in the final line is success).
pub const LEVITATION_MESSAGES: [&str; 5] = [
    "You float up",
    "You start to float in the air",
    "Up, up, and awaaaay!",
    "a ring of levitation (on left hand)",
    "a ring of levitation (on right hand)",
];

/// The freeze message of MiniHack's `skills_freeze`.
pub const FREEZE_MESSAGES: [&str; 1] = ["The bolt of cold bounces!"];

/// What ends an episode with reward +1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardEvent {
    /// A levitation message in the step's final line.
    Levitation,
    /// The freeze message in the final line.
    Freeze,
    /// Either (the Sandbox).
    LevitationOrFreeze,
    /// The freeze message ends the episode; the reward is 1 only while levitating
    /// (MEAD-LevitateFreeze; `docs/minihack-game.md`, "The custom tasks").
    FreezeWhileLevitating,
}

impl RewardEvent {
    /// Whether the final line `line` fires the event (the episode ends); the reward then is
    /// [`RewardEvent::reward`].
    pub fn fires(self, line: &str) -> bool {
        let lev = || LEVITATION_MESSAGES.iter().any(|m| line.contains(m));
        let freeze = || FREEZE_MESSAGES.iter().any(|m| line.contains(m));
        match self {
            RewardEvent::Levitation => lev(),
            RewardEvent::Freeze | RewardEvent::FreezeWhileLevitating => freeze(),
            RewardEvent::LevitationOrFreeze => lev() || freeze(),
        }
    }

    /// The reward of a fired event.
    pub fn reward(self, levitating: bool) -> f64 {
        match self {
            RewardEvent::FreezeWhileLevitating if !levitating => 0.0,
            _ => 1.0,
        }
    }
}

/// One of the eight MiniHack tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Task {
    /// MiniHack-Levitate-Boots-Restricted-v0.
    LevitateBoots,
    /// MiniHack-Levitate-Potion-Restricted-v0.
    LevitatePotion,
    /// MiniHack-Levitate-Ring-Restricted-v0.
    LevitateRing,
    /// MiniHack-Freeze-Horn-Restricted-v0.
    FreezeHorn,
    /// MiniHack-Freeze-Wand-Restricted-v0.
    FreezeWand,
    /// MiniHack-Freeze-Random-Restricted-v0.
    FreezeRandom,
    /// MEAD-Sandbox-v0 (paper App. "Sandbox Environment").
    Sandbox,
    /// MEAD-LevitateFreeze-v0 (the paper's compositional task).
    LevitateFreeze,
}

/// A rectangular lit room, in absolute NLE coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Room {
    /// Leftmost column.
    pub x0: i32,
    /// Top row.
    pub y0: i32,
    /// Width in cells.
    pub w: i32,
    /// Height in cells.
    pub h: i32,
}

impl Room {
    /// Whether (x, y) is a room cell.
    pub const fn contains(&self, x: i32, y: i32) -> bool {
        x >= self.x0 && x < self.x0 + self.w && y >= self.y0 && y < self.y0 + self.h
    }

    /// The number of cells.
    pub const fn cells(&self) -> usize {
        (self.w * self.h) as usize
    }

    /// The cell index of (x, y), row-major; the cell must be in the room.
    pub const fn index(&self, x: i32, y: i32) -> usize {
        ((y - self.y0) * self.w + (x - self.x0)) as usize
    }

    /// The (x, y) of cell index `i`.
    pub const fn pos(&self, i: usize) -> (i32, i32) {
        let i = i as i32;
        (self.x0 + i % self.w, self.y0 + i / self.w)
    }
}

/// The 5 × 5 Levitate room (x 36..40, y 9..13).
pub const SMALL_ROOM: Room = Room {
    x0: 36,
    y0: 9,
    w: 5,
    h: 5,
};

/// The 8 × 8 Freeze and custom room (x 36..43, y 7..14).
pub const LARGE_ROOM: Room = Room {
    x0: 36,
    y0: 7,
    w: 8,
    h: 8,
};

/// The episode step limit of every task.
pub const MAX_EPISODE_STEPS: u32 = 250;

impl Task {
    /// All eight tasks.
    pub const ALL: [Task; 8] = [
        Task::LevitateBoots,
        Task::LevitatePotion,
        Task::LevitateRing,
        Task::FreezeHorn,
        Task::FreezeWand,
        Task::FreezeRandom,
        Task::Sandbox,
        Task::LevitateFreeze,
    ];

    /// The gym id of the real task.
    pub const fn gym_id(self) -> &'static str {
        match self {
            Task::LevitateBoots => "MiniHack-Levitate-Boots-Restricted-v0",
            Task::LevitatePotion => "MiniHack-Levitate-Potion-Restricted-v0",
            Task::LevitateRing => "MiniHack-Levitate-Ring-Restricted-v0",
            Task::FreezeHorn => "MiniHack-Freeze-Horn-Restricted-v0",
            Task::FreezeWand => "MiniHack-Freeze-Wand-Restricted-v0",
            Task::FreezeRandom => "MiniHack-Freeze-Random-Restricted-v0",
            Task::Sandbox => "MEAD-Sandbox-v0",
            Task::LevitateFreeze => "MEAD-LevitateFreeze-v0",
        }
    }

    /// The short slug used in task ids (`minihack/<slug>`).
    pub const fn slug(self) -> &'static str {
        match self {
            Task::LevitateBoots => "levitate-boots",
            Task::LevitatePotion => "levitate-potion",
            Task::LevitateRing => "levitate-ring",
            Task::FreezeHorn => "freeze-horn",
            Task::FreezeWand => "freeze-wand",
            Task::FreezeRandom => "freeze-random",
            Task::Sandbox => "sandbox",
            Task::LevitateFreeze => "levitate-freeze",
        }
    }

    /// The room.
    pub const fn room(self) -> Room {
        match self {
            Task::LevitateBoots | Task::LevitatePotion | Task::LevitateRing => SMALL_ROOM,
            _ => LARGE_ROOM,
        }
    }

    /// The restricted action set: `actions()[i]` is action index i.
    pub const fn actions(self) -> &'static [Command] {
        match self {
            Task::LevitateBoots => &BOOTS_ACTIONS,
            Task::LevitatePotion => &POTION_ACTIONS,
            Task::LevitateRing => &RING_ACTIONS,
            Task::FreezeHorn => &HORN_ACTIONS,
            Task::FreezeWand => &WAND_ACTIONS,
            Task::FreezeRandom => &RANDOM_ACTIONS,
            Task::Sandbox | Task::LevitateFreeze => &CUSTOM_ACTIONS,
        }
    }

    /// The action index that sends `key`, if the action set has one.
    pub fn action_of_key(self, key: u8) -> Option<usize> {
        self.actions().iter().position(|c| c.key() == key)
    }

    /// The reward event.
    pub const fn reward_event(self) -> RewardEvent {
        match self {
            Task::LevitateBoots | Task::LevitatePotion | Task::LevitateRing => {
                RewardEvent::Levitation
            }
            Task::FreezeHorn | Task::FreezeWand | Task::FreezeRandom => RewardEvent::Freeze,
            Task::Sandbox => RewardEvent::LevitationOrFreeze,
            Task::LevitateFreeze => RewardEvent::FreezeWhileLevitating,
        }
    }

    /// The task with this slug or gym id.
    pub fn from_name(name: &str) -> Option<Task> {
        Task::ALL
            .into_iter()
            .find(|t| t.slug() == name || t.gym_id() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_sets_have_the_documented_indices() {
        let wand = Task::FreezeWand.actions();
        assert_eq!(wand.len(), 11);
        assert_eq!(wand[7], Command::Move(Dir::NW));
        assert_eq!(wand[9], Command::Zap);
        assert_eq!(wand[10], Command::Fire);
        assert_eq!(Task::LevitateRing.actions()[11], Command::Read);
        assert_eq!(Task::FreezeRandom.actions()[10], Command::Apply);
        let custom = Task::Sandbox.actions();
        assert_eq!(custom.len(), 17);
        assert_eq!(custom[14], Command::Fire);
        assert_eq!(custom[16], Command::Rush);
    }

    #[test]
    fn keys_map_back_to_action_indices() {
        assert_eq!(Task::FreezeHorn.action_of_key(b'a'), Some(9));
        assert_eq!(Task::FreezeHorn.action_of_key(b'z'), None);
        assert_eq!(Task::Sandbox.action_of_key(b'g'), Some(16));
    }

    #[test]
    fn reward_events_read_the_final_line() {
        assert!(
            RewardEvent::Levitation
                .fires("You finish your dressing maneuver.  You start to float in the air!")
        );
        assert!(!RewardEvent::Freeze.fires("You die..."));
        assert_eq!(RewardEvent::FreezeWhileLevitating.reward(false), 0.0);
    }
}
