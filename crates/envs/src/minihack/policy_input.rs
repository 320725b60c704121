//! The input of a learned MiniHack behaviour policy π(s, b): what the hero sees around it,
//! what it carries, the open prompt, and the behaviour.

use mead_abstraction::{Behaviour, PolicyInput};

use super::glyphs::{self, AGENT, TaskObject};
use super::map::attr;
use super::obs::NleObs;
use super::task::{Room, Task};

/// The open prompts a policy must answer, in feature order (matched as message prefixes).
const PROMPTS: [&str; 5] = [
    "What do you want to ",
    "In what direction?",
    "Which ring-finger",
    "Improvise?",
    "Are you really sure",
];

/// Channels of each crop cell: blocked (wall, stone, off the map), the behaviour's item,
/// another object or monster.
const CROP_CHANNELS: usize = 3;

/// The classes an identity is embedded as: the agent, the five task objects, anything else.
const CLASSES: usize = 7;

/// The class index of a glyph (see [`CLASSES`]).
fn class_of(glyph: i16) -> usize {
    if glyph == AGENT {
        return 0;
    }
    match TaskObject::of(glyph) {
        Some(TaskObject::Boots) => 1,
        Some(TaskObject::Ring) => 2,
        Some(TaskObject::Potion) => 3,
        Some(TaskObject::Wand) => 4,
        Some(TaskObject::Horn) => 5,
        None => 6,
    }
}

/// The MiniHack [`PolicyInput`]: one vector of 0/1 features, in this order.
///
/// 1. A `(2r + 1)²` glyph crop centred on the hero (r = [`radius`](Self::radius)), three
///    channels per cell: blocked (wall, stone or off the map), the behaviour's item (its
///    glyph, which is its identity), and any other object or monster; then the item
///    channel's column and row, each one-hot over the crop's width (the item's offset from
///    the hero, which an MLP reads far faster than the cell itself).
/// 2. The hero's cell in the task's room, one-hot (one more entry for "outside the room"):
///    the bolt of cold bounces differently from each cell.
/// 3. Per action of the task's action set, two flags: the inventory letter that action's
///    key types holds the behaviour's item, and holds anything. (The restricted action sets
///    answer the inventory prompts with the keys of their commands: `f` is FIRE.)
/// 4. The open prompt, one-hot over "What do you want to …?", "In what direction?",
///    "Which ring-finger", "Improvise?", "Are you really sure", and any other message.
/// 5. Whether the hero levitates.
/// 6. The behaviour b = (item, new attribute): the item's attribute and the new one, each
///    one-hot over the six attributes, and the item's identity as its class (agent, boots,
///    ring, potion, wand, horn, other).
///
/// The paper embeds the identity with GloVe; the class is the part of that embedding a
/// policy can use (appearances are shuffled per episode, so the glyph number itself carries
/// no meaning across episodes), and the item's glyph enters through the crop and the
/// inventory flags. This is our choice; the paper does not list its policy's inputs.
#[derive(Clone, Debug)]
pub struct MiniHackPolicyInput {
    task: Task,
    radius: i32,
}

impl MiniHackPolicyInput {
    /// The crop radius by default: 7, so that the whole 8 × 8 room is seen from any cell.
    pub const DEFAULT_RADIUS: i32 = 7;

    /// The input for `task`'s action set with the default crop radius.
    pub fn new(task: Task) -> Self {
        Self::with_radius(task, Self::DEFAULT_RADIUS)
    }

    /// The input with a crop of `(2 radius + 1)²` cells (`radius` ≥ 0).
    pub fn with_radius(task: Task, radius: i32) -> Self {
        Self {
            task,
            radius: radius.max(0),
        }
    }

    /// The crop radius r.
    pub fn radius(&self) -> i32 {
        self.radius
    }

    fn side(&self) -> usize {
        (2 * self.radius + 1) as usize
    }

    fn room(&self) -> Room {
        self.task.room()
    }
}

impl PolicyInput<NleObs> for MiniHackPolicyInput {
    fn dim(&self) -> usize {
        let side = self.side();
        side * side * CROP_CHANNELS
            + 2 * side
            + self.room().cells()
            + 1
            + 2 * self.task.actions().len()
            + PROMPTS.len()
            + 1
            + 1
            + 2 * attr::NAMES.len()
            + CLASSES
    }

    fn encode(&self, obs: &NleObs, behaviour: &Behaviour, out: &mut [f32]) {
        assert_eq!(
            out.len(),
            self.dim(),
            "the policy input buffer has the wrong length"
        );
        out.fill(0.0);
        let glyph = i16::try_from(behaviour.item.identity.0).unwrap_or(glyphs::NO_GLYPH);
        let target = (glyph != AGENT).then_some(glyph);
        let (hx, hy) = obs.hero();
        let mut at = 0;
        // 1. The crop.
        let r = self.radius;
        let mut seen = None;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (hx + dx, hy + dy);
                let g = obs.glyph_at(x, y);
                let blocked =
                    g == glyphs::STONE || (glyphs::WALL_FIRST..=glyphs::WALL_LAST).contains(&g);
                if blocked {
                    out[at] = 1.0;
                } else if Some(g) == target {
                    out[at + 1] = 1.0;
                    seen = Some((dx, dy));
                } else if !glyphs::is_scenery(g) && g != glyphs::STAIRS_UP && (dx, dy) != (0, 0) {
                    out[at + 2] = 1.0;
                }
                at += CROP_CHANNELS;
            }
        }
        // The item channel's column and row marginals (of its last cell in scan order).
        let side = self.side();
        if let Some((dx, dy)) = seen {
            out[at + (dx + r) as usize] = 1.0;
            out[at + side + (dy + r) as usize] = 1.0;
        }
        at += 2 * side;
        // 2. The hero's cell in the room.
        let room = self.room();
        let cells = room.cells();
        out[at
            + if room.contains(hx, hy) {
                room.index(hx, hy)
            } else {
                cells
            }] = 1.0;
        at += cells + 1;
        // 3. The inventory letters the actions type.
        for command in self.task.actions() {
            if let Some(slot) = obs.inventory().find(|s| s.letter == command.key()) {
                out[at] = f32::from(u8::from(Some(slot.glyph) == target));
                out[at + 1] = 1.0;
            }
            at += 2;
        }
        // 4. The open prompt.
        let message = obs.message();
        match PROMPTS.iter().position(|p| message.starts_with(p)) {
            Some(i) => out[at + i] = 1.0,
            None if !message.trim().is_empty() => out[at + PROMPTS.len()] = 1.0,
            None => {}
        }
        at += PROMPTS.len() + 1;
        // 5. Levitation.
        out[at] = f32::from(u8::from(obs.levitating()));
        at += 1;
        // 6. The behaviour.
        let n = attr::NAMES.len();
        let one_hot = |a: mead_abstraction::Attribute| (a.0 as usize).min(n - 1);
        out[at + one_hot(behaviour.item.attribute)] = 1.0;
        out[at + n + one_hot(behaviour.to)] = 1.0;
        at += 2 * n;
        out[at + class_of(glyph)] = 1.0;
        debug_assert_eq!(at + CLASSES, out.len());
    }

    /// The identity's class (agent, boots, ring, potion, wand, horn, other): the policy sees
    /// no more of an identity than that, and appearances are shuffled per episode.
    fn identity_group(&self, identity: mead_abstraction::Identity) -> u32 {
        class_of(i16::try_from(identity.0).unwrap_or(glyphs::NO_GLYPH)) as u32
    }
}

#[cfg(test)]
mod tests {
    use mead_abstraction::{Env, Identity, Item, ObjectMap};

    use super::*;
    use crate::minihack::{LiteEnv, MiniHackMap};

    #[test]
    fn the_encoding_marks_the_behaviours_item_and_fills_the_whole_vector() {
        let task = Task::FreezeWand;
        let mut env = LiteEnv::new(task);
        let mut map = MiniHackMap::new(task);
        let (obs, _) = env.reset(3).unwrap();
        let state = map.reset(obs).clone();
        let wand = state
            .distinct()
            .find(|i| TaskObject::of(i.identity.0 as i16) == Some(TaskObject::Wand))
            .expect("the wand is on the map");
        let input = MiniHackPolicyInput::new(task);
        let mut out = vec![f32::NAN; input.dim()];
        input.encode(obs, &Behaviour::new(wand, attr::STANDING_ON), &mut out);
        assert!(
            out.iter().all(|&v| v == 0.0 || v == 1.0),
            "features are 0/1"
        );
        let side = 15;
        let target_cells = (0..side * side).filter(|c| out[c * 3 + 1] == 1.0).count();
        assert_eq!(target_cells, 1, "the wand shows in one crop cell");
        // The same observation for the agent's behaviour marks no target cell.
        let agent = Item::new(Identity(AGENT as u32), attr::IN_WORLD);
        input.encode(obs, &Behaviour::new(agent, attr::LEVITATING), &mut out);
        assert_eq!(
            (0..side * side).filter(|c| out[c * 3 + 1] == 1.0).count(),
            0
        );
        let tail = &out[out.len() - CLASSES..];
        assert_eq!(tail[0], 1.0, "the agent's class");
    }
}
