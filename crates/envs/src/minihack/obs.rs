//! The NLE-shaped observation shared by the lite port and the real-game bridge.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Rows of NLE's glyph grid.
pub const ROWS: usize = 21;
/// Columns of NLE's glyph grid.
pub const COLS: usize = 79;
/// Inventory slots in NLE's `inv_*` arrays.
pub const INV_SLOTS: usize = 55;
/// Bytes of one `inv_strs` row.
pub const INV_STR_LEN: usize = 80;
/// Bytes of the `message` array.
pub const MESSAGE_LEN: usize = 256;
/// Entries of `blstats`.
pub const BLSTATS_LEN: usize = 27;

/// Indices into `blstats` (NLE's `NLE_BL_*`).
pub mod bl {
    /// Hero column.
    pub const X: usize = 0;
    /// Hero row.
    pub const Y: usize = 1;
    /// Strength as displayed, 3..25 (18/xx maps to 19..21).
    pub const STR25: usize = 2;
    /// Raw strength, 3..125 (18/xx is 18 + xx).
    pub const STR125: usize = 3;
    /// Dexterity.
    pub const DEX: usize = 4;
    /// Constitution.
    pub const CON: usize = 5;
    /// Intelligence.
    pub const INT: usize = 6;
    /// Wisdom.
    pub const WIS: usize = 7;
    /// Charisma.
    pub const CHA: usize = 8;
    /// Score.
    pub const SCORE: usize = 9;
    /// Hit points.
    pub const HP: usize = 10;
    /// Maximum hit points.
    pub const HPMAX: usize = 11;
    /// Dungeon depth.
    pub const DEPTH: usize = 12;
    /// Gold.
    pub const GOLD: usize = 13;
    /// Energy.
    pub const ENE: usize = 14;
    /// Maximum energy.
    pub const ENEMAX: usize = 15;
    /// Armour class.
    pub const AC: usize = 16;
    /// Monster level (when polymorphed).
    pub const HD: usize = 17;
    /// Experience level.
    pub const XP: usize = 18;
    /// Experience points.
    pub const EXP: usize = 19;
    /// Game time (turns); the −0.01 penalty applies when it does not advance.
    pub const TIME: usize = 20;
    /// Hunger state.
    pub const HUNGER: usize = 21;
    /// Carrying capacity state.
    pub const CAP: usize = 22;
    /// Dungeon number.
    pub const DNUM: usize = 23;
    /// Level number.
    pub const DLEVEL: usize = 24;
    /// Condition bits (`BL_MASK_*`).
    pub const CONDITION: usize = 25;
    /// Alignment.
    pub const ALIGN: usize = 26;
}

/// `BL_MASK_LEV`: the levitation condition bit of `blstats[CONDITION]`.
pub const BL_MASK_LEV: i32 = 0x400;

/// NLE's `info["end_status"]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(i8)]
pub enum EndStatus {
    /// The time limit ended the episode (`terminated` is true, as in the real game).
    Aborted = -1,
    /// The episode goes on.
    #[default]
    Running = 0,
    /// The hero died.
    Death = 1,
    /// The task's reward event fired.
    TaskSuccessful = 2,
}

impl EndStatus {
    /// The status from NLE's integer code; `None` for an unknown code.
    pub fn from_code(code: i8) -> Option<Self> {
        match code {
            -1 => Some(Self::Aborted),
            0 => Some(Self::Running),
            1 => Some(Self::Death),
            2 => Some(Self::TaskSuccessful),
            _ => None,
        }
    }
}

/// The per-step info of a MiniHack environment (gymnasium's `info` dict).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NleInfo {
    /// `info["end_status"]`.
    pub end_status: EndStatus,
}

/// One NLE observation: the arrays the bridge protocol carries (`docs/real-minihack.md`,
/// "Frames"), the step's message lines, the end status, and whether the arrays are the
/// terminal snapshot.
///
/// On a terminal step the real game returns garbage (`docs/real-minihack.md`, "The terminal
/// observation"); both the lite port and the bridge instead return the state just before the
/// game quit or at "You die...", and set `snapshot`.
#[derive(Clone, PartialEq, Eq)]
pub struct NleObs {
    /// `glyphs[y][x]`, 21 × 79.
    pub glyphs: [[i16; COLS]; ROWS],
    /// The bottom-line statistics; see [`bl`].
    pub blstats: [i32; BLSTATS_LEN],
    /// The final tty top line of the step, NUL-padded.
    pub message: [u8; MESSAGE_LEN],
    /// Glyph per inventory slot; [`NO_GLYPH`](super::glyphs::NO_GLYPH) when empty.
    pub inv_glyphs: [i16; INV_SLOTS],
    /// Letter per inventory slot; 0 when empty.
    pub inv_letters: [u8; INV_SLOTS],
    /// Object class per inventory slot.
    pub inv_oclasses: [u8; INV_SLOTS],
    /// Description per inventory slot, NUL-padded.
    pub inv_strs: [[u8; INV_STR_LEN]; INV_SLOTS],
    /// Every message line of the step, in order, including pages dismissed with --More--.
    pub messages: Vec<String>,
    /// The end status after the step.
    pub end_status: EndStatus,
    /// The arrays are the terminal snapshot (see above).
    pub snapshot: bool,
}

/// One occupied inventory slot of an [`NleObs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InvSlot<'a> {
    /// The inventory letter.
    pub letter: u8,
    /// The object's glyph.
    pub glyph: i16,
    /// The object class.
    pub oclass: u8,
    /// The description ("19 uncursed flint stones (in quiver pouch)").
    pub text: &'a str,
}

impl Default for NleObs {
    fn default() -> Self {
        Self {
            glyphs: [[super::glyphs::STONE; COLS]; ROWS],
            blstats: [0; BLSTATS_LEN],
            message: [0; MESSAGE_LEN],
            inv_glyphs: [super::glyphs::NO_GLYPH; INV_SLOTS],
            inv_letters: [0; INV_SLOTS],
            inv_oclasses: [super::glyphs::NO_CLASS; INV_SLOTS],
            inv_strs: [[0; INV_STR_LEN]; INV_SLOTS],
            messages: Vec::new(),
            end_status: EndStatus::Running,
            snapshot: false,
        }
    }
}

impl NleObs {
    /// The hero's (x, y).
    pub fn hero(&self) -> (i32, i32) {
        (self.blstats[bl::X], self.blstats[bl::Y])
    }

    /// The glyph at (x, y); stone outside the grid.
    pub fn glyph_at(&self, x: i32, y: i32) -> i16 {
        match (usize::try_from(y), usize::try_from(x)) {
            (Ok(y), Ok(x)) if y < ROWS && x < COLS => self.glyphs[y][x],
            _ => super::glyphs::STONE,
        }
    }

    /// The final message line as text.
    pub fn message(&self) -> &str {
        nul_str(&self.message)
    }

    /// The game time.
    pub fn time(&self) -> i32 {
        self.blstats[bl::TIME]
    }

    /// Whether the levitation condition bit is set.
    pub fn levitating(&self) -> bool {
        self.blstats[bl::CONDITION] & BL_MASK_LEV != 0
    }

    /// The occupied inventory slots, in slot order.
    pub fn inventory(&self) -> impl Iterator<Item = InvSlot<'_>> + '_ {
        (0..INV_SLOTS)
            .take_while(|&i| self.inv_letters[i] != 0)
            .map(|i| InvSlot {
                letter: self.inv_letters[i],
                glyph: self.inv_glyphs[i],
                oclass: self.inv_oclasses[i],
                text: nul_str(&self.inv_strs[i]),
            })
    }

    /// Whether any message line of the step, or the final line, contains `needle`.
    pub fn any_message_contains(&self, needle: &str) -> bool {
        self.message().contains(needle) || self.messages.iter().any(|m| m.contains(needle))
    }
}

impl fmt::Debug for NleObs {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("NleObs")
            .field("hero", &self.hero())
            .field("time", &self.time())
            .field("message", &self.message())
            .field("messages", &self.messages)
            .field("inventory", &self.inventory().collect::<Vec<_>>())
            .field("end_status", &self.end_status)
            .field("snapshot", &self.snapshot)
            .finish_non_exhaustive()
    }
}

/// The text before the first NUL, as Latin-1-compatible ASCII (invalid UTF-8 is cut).
pub fn nul_str(bytes: &[u8]) -> &str {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    match std::str::from_utf8(&bytes[..end]) {
        Ok(s) => s,
        Err(e) => std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or_default(),
    }
}

/// Writes `text` NUL-padded into `dst`, cutting it to fit (the last byte stays NUL).
pub fn write_nul_str(dst: &mut [u8], text: &str) {
    let n = text.len().min(dst.len().saturating_sub(1));
    dst[..n].copy_from_slice(&text.as_bytes()[..n]);
    dst[n..].fill(0);
}
