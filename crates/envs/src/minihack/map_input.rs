//! The input of a learned MiniHack object map: the glyphs of the task's room, the
//! inventory's glyphs, and the few flags the hand-crafted map reads from the rest of the
//! observation.

use mead_abstraction::{ABSENT_TOKEN, EncodedObs, MapInput, MapInputShape};

use super::obs::{EndStatus, NleObs};
use super::task::{FREEZE_MESSAGES, LEVITATION_MESSAGES, Room, Task};

/// Inventory slots read (the skill tasks carry 5 to 10 items).
pub const INVENTORY_TOKENS: usize = 16;

/// The flags, in feature order (see [`MiniHackMapInput`]).
const FEATURES: usize = 7;

/// The MiniHack [`MapInput`].
///
/// 1. The grid: the glyph ids of the task's room and a one-cell border around it (10 × 10
///    cells for the 8 × 8 rooms, 7 × 7 for the 5 × 5 ones). Every object and the hero are in
///    the room, so this is the whole map that can change; the hero's glyph covers what it
///    stands on, as in the observation.
/// 2. The tokens: the glyph ids of the first [`INVENTORY_TOKENS`] inventory slots, in slot
///    order ([`ABSENT_TOKEN`] where the slot is empty).
/// 3. The features, 0 or 1: the levitation condition bit; the observation ends the episode;
///    the episode ended successfully; a levitation message and a freeze message in the step's
///    messages; a use prompt ("What do you want to ...") open; the terminal frame is a real
///    one (the real game's last frame of an episode is not, unless it is a snapshot).
///
/// The paper's learned map reads the low-level observation with a convolutional encoder
/// without saying which parts; this input is our choice: the parts the hand-crafted map reads.
#[derive(Clone, Debug)]
pub struct MiniHackMapInput {
    room: Room,
}

impl MiniHackMapInput {
    /// The input for `task`'s room.
    pub fn new(task: Task) -> Self {
        Self { room: task.room() }
    }
}

impl MapInput<NleObs> for MiniHackMapInput {
    fn shape(&self) -> MapInputShape {
        MapInputShape {
            rows: (self.room.h + 2) as usize,
            cols: (self.room.w + 2) as usize,
            tokens: INVENTORY_TOKENS,
            features: FEATURES,
        }
    }

    fn encode(&self, obs: &NleObs, done: bool, out: &mut EncodedObs) {
        let room = self.room;
        let mut at = 0;
        for y in room.y0 - 1..room.y0 + room.h + 1 {
            for x in room.x0 - 1..room.x0 + room.w + 1 {
                out.grid[at] = obs.glyph_at(x, y) as u32;
                at += 1;
            }
        }
        out.tokens.fill(ABSENT_TOKEN);
        for (token, slot) in out.tokens.iter_mut().zip(obs.inventory()) {
            *token = slot.glyph as u32;
        }
        let any = |needles: &[&str]| needles.iter().any(|m| obs.any_message_contains(m));
        let flags = [
            obs.levitating(),
            done,
            obs.end_status == EndStatus::TaskSuccessful,
            any(&LEVITATION_MESSAGES),
            any(&FREEZE_MESSAGES),
            obs.message().starts_with("What do you want to "),
            !done || obs.snapshot,
        ];
        for (f, flag) in out.features.iter_mut().zip(flags) {
            *f = f32::from(u8::from(flag));
        }
    }
}

#[cfg(test)]
mod tests {
    use mead_abstraction::{Env, ObjectMap};

    use super::*;
    use crate::minihack::glyphs::AGENT;
    use crate::minihack::map::attr;
    use crate::minihack::{LiteEnv, MiniHackMap};

    #[test]
    fn the_encoding_holds_the_room_the_hero_and_the_inventory() {
        let task = Task::FreezeHorn;
        let mut env = LiteEnv::new(task);
        let (obs, _) = env.reset(5).unwrap();
        let state = MiniHackMap::new(task).reset(obs).clone();
        let input = MiniHackMapInput::new(task);
        let shape = input.shape();
        assert_eq!((shape.rows, shape.cols), (10, 10));
        let mut out = shape.empty();
        input.encode(obs, false, &mut out);
        assert_eq!(out.grid.iter().filter(|&&g| g == AGENT as u32).count(), 1);
        let carried = state
            .items()
            .iter()
            .filter(|i| i.attribute == attr::IN_INVENTORY)
            .count();
        let tokens = out.tokens.iter().filter(|&&t| t != ABSENT_TOKEN).count();
        assert_eq!(tokens, carried, "one token per carried item");
        assert_eq!(out.features, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
