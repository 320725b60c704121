//! The hand-crafted object map M of the paper's MiniHack appendix (`docs/minihack-game.md`,
//! "The object map").
//!
//! It reads only the [`NleObs`] (glyphs, hero position, condition bits, the message line and
//! the step's message list, the inventory letters and glyphs, the end status), so the same map
//! runs on the lite port and on the real game.

use mead_abstraction::{AbstractState, Attribute, Identity, Item, ObjectMap};

use super::glyphs::{self, AGENT};
use super::obs::{EndStatus, NleObs};
use super::task::{Command, FREEZE_MESSAGES, LEVITATION_MESSAGES, Task};

/// The six attributes of the paper's table "Object Attributes and how to infer them".
pub mod attr {
    use mead_abstraction::Attribute;

    /// The object is in the world (on the map).
    pub const IN_WORLD: Attribute = Attribute(0);
    /// The hero stands on the object.
    pub const STANDING_ON: Attribute = Attribute(1);
    /// The object is in the inventory.
    pub const IN_INVENTORY: Attribute = Attribute(2);
    /// The agent is levitating.
    pub const LEVITATING: Attribute = Attribute(3);
    /// The object was used (its use ended the episode successfully).
    pub const USED: Attribute = Attribute(4);
    /// The object disappeared while not stood on.
    pub const REMOVED: Attribute = Attribute(5);
    /// Their names, indexed by the attribute number.
    pub const NAMES: [&str; 6] = [
        "in_world",
        "standing_on",
        "in_inventory",
        "levitating",
        "used",
        "removed",
    ];
}

/// A remembered item: identity (glyph), attribute, and where it was last seen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct MapItem {
    glyph: i16,
    attr: Attribute,
    pos: (i32, i32),
    letter: u8,
}

/// The MiniHack object map M (`docs/minihack-game.md`, "The object map").
///
/// Identities are glyph ids; the agent is glyph 329. The map remembers each item's position
/// or inventory letter for the episode, which is what makes `standing_on` and `removed`
/// computable from single frames.
#[derive(Clone, Debug)]
pub struct MiniHackMap {
    keys: Vec<u8>,
    items: Vec<MapItem>,
    /// The message line of the previous frame (an open "What do you want to ...?" prompt).
    prompt: String,
    /// The inventory item chosen at the last use prompt (index into `items`).
    selected: Option<usize>,
    state: AbstractState,
    /// Scratch buffers reused between frames.
    world: Vec<((i32, i32), i16)>,
    inventory: Vec<(u8, i16)>,
}

/// The verbs of the prompts that precede a use.
const USE_VERBS: [&str; 5] = ["wear", "drink", "put on", "zap", "use or apply"];

fn is_use_prompt(message: &str) -> bool {
    message
        .strip_prefix("What do you want to ")
        .and_then(|rest| rest.split_once('?'))
        .is_some_and(|(verb, _)| USE_VERBS.contains(&verb))
}

impl MiniHackMap {
    /// The map for `task`, whose action set tells which key each action index sends.
    pub fn new(task: Task) -> Self {
        Self::with_actions(task.actions())
    }

    /// The map for an explicit action set.
    pub fn with_actions(actions: &[Command]) -> Self {
        Self {
            keys: actions.iter().map(|c| c.key()).collect(),
            items: Vec::new(),
            prompt: String::new(),
            selected: None,
            state: AbstractState::default(),
            world: Vec::new(),
            inventory: Vec::new(),
        }
    }

    fn scan(&mut self, obs: &NleObs) {
        let hero = obs.hero();
        self.world.clear();
        for (y, row) in obs.glyphs.iter().enumerate() {
            for (x, &g) in row.iter().enumerate() {
                let p = (x as i32, y as i32);
                if !glyphs::is_scenery(g) && p != hero {
                    self.world.push((p, g));
                }
            }
        }
        self.inventory.clear();
        self.inventory
            .extend(obs.inventory().map(|slot| (slot.letter, slot.glyph)));
    }

    /// Adds what the scan left unmatched: map glyphs as new in_world items, inventory letters
    /// as new in_inventory items.
    fn add_unmatched(&mut self) {
        let world = self.world.iter().map(|&(pos, glyph)| MapItem {
            glyph,
            attr: attr::IN_WORLD,
            pos,
            letter: 0,
        });
        let inventory = self.inventory.iter().map(|&(letter, glyph)| MapItem {
            glyph,
            attr: attr::IN_INVENTORY,
            pos: (0, 0),
            letter,
        });
        self.items.extend(world.chain(inventory));
    }

    fn rebuild_state(&mut self) {
        self.state = self
            .items
            .iter()
            .map(|it| Item::new(Identity(it.glyph as u32), it.attr))
            .collect();
    }
}

fn any_message(obs: &NleObs, needles: &[&str]) -> bool {
    needles.iter().any(|m| obs.any_message_contains(m))
}

impl ObjectMap<NleObs> for MiniHackMap {
    fn attributes(&self) -> &[&'static str] {
        &attr::NAMES
    }

    fn describe(&self, identity: Identity) -> String {
        glyphs::describe(identity.0 as i16)
    }

    fn reset(&mut self, obs: &NleObs) -> &AbstractState {
        self.items.clear();
        self.selected = None;
        let hero = obs.hero();
        self.items.push(MapItem {
            glyph: AGENT,
            attr: attr::IN_WORLD,
            pos: hero,
            letter: 0,
        });
        self.scan(obs);
        self.add_unmatched();
        self.prompt.clear();
        self.prompt.push_str(obs.message());
        self.rebuild_state();
        &self.state
    }

    fn update(&mut self, action: usize, obs: &NleObs, done: bool) -> &AbstractState {
        let key = self.keys.get(action).copied().unwrap_or(0);
        // Remember which inventory item answered a use prompt.
        if is_use_prompt(&self.prompt)
            && let Some(i) = self.items.iter().position(|it| {
                it.letter == key && matches!(it.attr, attr::IN_INVENTORY | attr::USED)
            })
        {
            self.selected = Some(i);
        }
        let usable = !done || obs.snapshot;
        if usable {
            self.scan(obs);
            let hero = obs.hero();
            let alive = self.items.len();
            // 1. Inventory items keep their letter's glyph, or are removed.
            for it in self.items[1..alive].iter_mut() {
                if !matches!(it.attr, attr::IN_INVENTORY | attr::USED) {
                    continue;
                }
                match self
                    .inventory
                    .iter()
                    .position(|&(l, g)| l == it.letter && g == it.glyph)
                {
                    Some(at) => {
                        self.inventory.remove(at);
                    }
                    None => {
                        it.attr = attr::REMOVED;
                        it.letter = 0;
                    }
                }
            }
            // 2. World items are still there, stood on, picked up, or removed.
            for it in self.items[1..alive].iter_mut() {
                if !matches!(it.attr, attr::IN_WORLD | attr::STANDING_ON) {
                    continue;
                }
                if let Some(at) = self
                    .world
                    .iter()
                    .position(|&(p, g)| p == it.pos && g == it.glyph)
                {
                    it.attr = attr::IN_WORLD;
                    self.world.remove(at);
                } else if it.pos == hero {
                    let picked = self.inventory.iter().position(|&(_, g)| g == it.glyph);
                    match picked {
                        Some(at) if key == b',' => {
                            it.attr = attr::IN_INVENTORY;
                            it.letter = self.inventory.remove(at).0;
                        }
                        _ => it.attr = attr::STANDING_ON,
                    }
                } else {
                    it.attr = attr::REMOVED;
                }
            }
            // 3. New map glyphs (stairs revealed, thrown stones, a ghost) and 4. new letters.
            self.add_unmatched();
            // 5. The agent levitates while the condition bit is set (or a message says so).
            let agent = &mut self.items[0];
            if obs.levitating() || any_message(obs, &LEVITATION_MESSAGES) {
                agent.attr = attr::LEVITATING;
            } else if agent.attr == attr::LEVITATING {
                agent.attr = attr::IN_WORLD;
            }
            agent.pos = hero;
        }
        // 6. Used: the task ended successfully with a levitation or freeze message.
        if done
            && obs.end_status == EndStatus::TaskSuccessful
            && (any_message(obs, &LEVITATION_MESSAGES) || any_message(obs, &FREEZE_MESSAGES))
            && let Some(i) = self.selected
        {
            self.items[i].attr = attr::USED;
        }
        self.prompt.clear();
        if usable {
            self.prompt.push_str(obs.message());
        }
        self.rebuild_state();
        &self.state
    }

    fn state(&self) -> &AbstractState {
        &self.state
    }
}
