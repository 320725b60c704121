//! Observation encoders (`docs/crafting.md`, "Observations"): the AYH flat vector over a
//! pluggable word embedding, and a symbolic one-hot encoding for learned low-level policies,
//! which need the agent, walls and door that MEAD's observation leaves out.
//!
//! Both read a [`CraftingObs`] and write into a caller's buffer, so a rollout allocates
//! nothing per step. Grids are laid out `[x][y]` ([`Pos::index`]), channels innermost.
//!
//! | part (AYH flat vector, in order) | length | content |
//! |---|---|---|
//! | depth | 1 | the spawn's `count` |
//! | grid embedding | 25 · D | E(name) of the font, station or ground item of each cell (agent, walls, door, switch and key are invisible) |
//! | grid one-hot | 25 · 7 | Corner, Agent, any token containing "Door", Key, Switch, Block, closed |
//! | goal | D | E(first word) + E(second word) of the goal item |
//! | inventory | D | Σ E(name) over the inventory entries, zero counts included |
//!
//! E(phrase) is the sum of the word vectors of its lower-cased, space-separated words. The
//! AYH game used GloVe 840B (D = 300); [`HashedWords`] is the deterministic default (a unit
//! vector per word, from a ChaCha stream named by the word), and [`GloveVectors`] plugs in a
//! real GloVe file (load it filtered to [`AYH_WORDS`]).

use mead_abstraction::GloveVectors;
use mead_abstraction::rng::{component_rng, unit};

use super::game::{CELLS, CraftingObs, Gate, ObjectKind, Pos};
use super::recipes::NameId;
use super::world::World;

/// The word list of the AYH gym wrapper (its GloVe vocabulary; "station" appears twice).
pub const AYH_WORDS: [&str; 33] = [
    "gold",
    "ore",
    "vein",
    "key",
    "pickaxe",
    "iron",
    "diamond",
    "boots",
    "station",
    "brick",
    "stairs",
    "factory",
    "cobblestone",
    "stash",
    "sword",
    "ingot",
    "coal",
    "leggins",
    "leggings",
    "leather",
    "rabbit",
    "hide",
    "chestplate",
    "helmet",
    "wood",
    "plank",
    "station",
    "door",
    "tree",
    "wooden",
    "axe",
    "stick",
    "stone",
];

/// The AYH word-vector width (GloVe 300-d).
pub const AYH_DIM: usize = 300;

/// The channels of the AYH one-hot grid.
pub const ONE_HOT_CHANNELS: usize = 7;

/// One-hot channel: a Corner marker.
pub const CH_CORNER: usize = 0;
/// One-hot channel: the agent.
pub const CH_AGENT: usize = 1;
/// One-hot channel: any token containing "Door" (the Door, but also "Wooden Door Station").
pub const CH_DOOR: usize = 2;
/// One-hot channel: the key.
pub const CH_KEY: usize = 3;
/// One-hot channel: the switch (its state is not encoded).
pub const CH_SWITCH: usize = 4;
/// One-hot channel: a Block.
pub const CH_BLOCK: usize = 5;
/// One-hot channel: the token `closed` (a closed door).
pub const CH_CLOSED: usize = 6;

/// A table of word vectors: the pluggable part of the AYH observation.
pub trait WordEmbedding {
    /// The width of every vector.
    fn dim(&self) -> usize;

    /// Adds the vector of `word` (already lower-cased) to `out` (`dim()` long). A word the
    /// table does not hold adds nothing.
    fn add_word(&self, word: &str, out: &mut [f32]);
}

/// The deterministic default embedding: a pseudo-random unit vector per word, drawn from the
/// ChaCha stream `component_rng(seed, word)`, so every word has a fixed vector and distinct
/// words are nearly orthogonal. Bit-identical on every platform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HashedWords {
    dim: usize,
    seed: u64,
}

impl HashedWords {
    /// The default seed.
    pub const DEFAULT_SEED: u64 = 0x6372_6166_7469_6e67; // "crafting"

    /// `dim`-wide vectors with the default seed.
    pub const fn new(dim: usize) -> Self {
        Self::with_seed(dim, Self::DEFAULT_SEED)
    }

    /// `dim`-wide vectors with another seed.
    pub const fn with_seed(dim: usize, seed: u64) -> Self {
        Self { dim, seed }
    }
}

impl WordEmbedding for HashedWords {
    fn dim(&self) -> usize {
        self.dim
    }

    fn add_word(&self, word: &str, out: &mut [f32]) {
        let mut rng = component_rng(self.seed, word);
        let v: Vec<f64> = (0..self.dim).map(|_| 2.0 * unit(&mut rng) - 1.0).collect();
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let scale = if norm > 0.0 { 1.0 / norm } else { 0.0 };
        for (o, x) in out.iter_mut().zip(v) {
            *o += (x * scale) as f32;
        }
    }
}

impl WordEmbedding for GloveVectors {
    fn dim(&self) -> usize {
        GloveVectors::dim(self)
    }

    fn add_word(&self, word: &str, out: &mut [f32]) {
        if let Some(v) = self.get(word) {
            for (o, x) in out.iter_mut().zip(v) {
                *o += x;
            }
        }
    }
}

/// E(phrase): the sum of the vectors of the lower-cased, space-separated words.
pub fn embed_phrase(words: &(impl WordEmbedding + ?Sized), phrase: &str) -> Vec<f32> {
    let mut out = vec![0.0; words.dim()];
    for w in phrase.split_whitespace() {
        words.add_word(&w.to_lowercase(), &mut out);
    }
    out
}

/// The one-hot channels a name token lights: equal to a type token, or containing "Door".
fn name_channels(name: &str) -> u8 {
    let mut bits = 0u8;
    for (ch, token) in [
        (CH_CORNER, "Corner"),
        (CH_AGENT, "Agent"),
        (CH_KEY, "Key"),
        (CH_SWITCH, "Switch"),
        (CH_BLOCK, "Block"),
        (CH_CLOSED, "closed"),
    ] {
        if name == token {
            bits |= 1 << ch;
        }
    }
    if name.contains("Door") {
        bits |= 1 << CH_DOOR;
    }
    bits
}

fn check_len(what: &str, got: usize, want: usize) {
    assert_eq!(got, want, "the {what} buffer must hold {want} floats");
}

/// The AYH observation encoder for one world: the word vectors of every name and goal are
/// computed once. Encode observations of that world only (another world's names and spawns
/// may lie outside the encoder's tables, which panics).
#[derive(Clone, Debug, PartialEq)]
pub struct ObsEncoder {
    dim: usize,
    names: Vec<Vec<f32>>,
    goals: Vec<Vec<f32>>,
    channels: Vec<u8>,
}

impl ObsEncoder {
    /// The encoder of `world` with the word table `words`.
    pub fn new(world: &World, words: &(impl WordEmbedding + ?Sized)) -> Self {
        let book = world.book();
        let names = book
            .names()
            .iter()
            .map(|n| embed_phrase(words, n))
            .collect();
        let goals = world
            .spawns()
            .iter()
            .map(|s| {
                // Decision: the goal vector embeds the first two words of the goal item, which
                // for every canonical goal are the 2nd and 3rd tokens AYH reads from the text.
                let two: Vec<&str> = world.name(s.goal).split_whitespace().take(2).collect();
                embed_phrase(words, &two.join(" "))
            })
            .collect();
        let channels = book.names().iter().map(|n| name_channels(n)).collect();
        Self {
            dim: words.dim(),
            names,
            goals,
            channels,
        }
    }

    /// The encoder of `world` with the default [`HashedWords`] of width 300.
    pub fn hashed(world: &World) -> Self {
        Self::new(world, &HashedWords::new(AYH_DIM))
    }

    /// The word-vector width D.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The length of the flat vector: 1 + 25·D + 25·7 + D + D (8276 for D = 300).
    pub fn flat_len(&self) -> usize {
        1 + CELLS * self.dim + CELLS * ONE_HOT_CHANNELS + 2 * self.dim
    }

    /// E(name) of a name.
    pub fn name_vector(&self, name: NameId) -> &[f32] {
        &self.names[name.index()]
    }

    /// The flat AYH vector of `obs` in a new buffer.
    pub fn flat(&self, obs: &CraftingObs) -> Vec<f32> {
        let mut out = vec![0.0; self.flat_len()];
        self.encode_flat(obs, &mut out);
        out
    }

    /// Writes the flat AYH vector (see the [module docs](self)).
    ///
    /// # Panics
    ///
    /// If `out` is not [`flat_len`](Self::flat_len) long.
    pub fn encode_flat(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("flat", out.len(), self.flat_len());
        let d = self.dim;
        out[0] = obs.spawn().count as f32;
        let (grid, rest) = out[1..].split_at_mut(CELLS * d);
        let (hot, rest) = rest.split_at_mut(CELLS * ONE_HOT_CHANNELS);
        let (goal, inventory) = rest.split_at_mut(d);
        self.encode_grid(obs, grid);
        self.encode_one_hot(obs, hot);
        self.encode_goal(obs, goal);
        self.encode_inventory(obs, inventory);
    }

    /// Writes the (5, 5, D) grid embedding: E(name) of each cell's font, station or ground item.
    ///
    /// # Panics
    ///
    /// If `out` is not 25·D long.
    pub fn encode_grid(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("grid", out.len(), CELLS * self.dim);
        for (cell, chunk) in obs.cells().iter().zip(out.chunks_exact_mut(self.dim)) {
            match cell.object {
                Some(o) if o.kind != ObjectKind::Key => {
                    chunk.copy_from_slice(&self.names[o.name.index()]);
                }
                _ => chunk.fill(0.0),
            }
        }
    }

    /// Writes the (5, 5, 7) AYH one-hot grid (channels [`CH_CORNER`] .. [`CH_CLOSED`]).
    ///
    /// # Panics
    ///
    /// If `out` is not 175 long.
    pub fn encode_one_hot(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("one-hot", out.len(), CELLS * ONE_HOT_CHANNELS);
        out.fill(0.0);
        let agent = obs.agent().index();
        for (i, (cell, chunk)) in obs
            .cells()
            .iter()
            .zip(out.chunks_exact_mut(ONE_HOT_CHANNELS))
            .enumerate()
        {
            let mut bits = 0u8;
            if cell.corner {
                bits |= 1 << CH_CORNER;
            }
            if i == agent {
                bits |= 1 << CH_AGENT;
            }
            if cell.block {
                bits |= 1 << CH_BLOCK;
            }
            if cell.door {
                bits |= 1 << CH_DOOR;
                if !obs.door_open() {
                    bits |= 1 << CH_CLOSED;
                }
            }
            if cell.switch {
                bits |= 1 << CH_SWITCH;
            }
            match cell.object {
                Some(o) if o.kind == ObjectKind::Key => bits |= 1 << CH_KEY,
                Some(o) => bits |= self.channels[o.name.index()],
                None => {}
            }
            for (ch, x) in chunk.iter_mut().enumerate() {
                if bits & (1 << ch) != 0 {
                    *x = 1.0;
                }
            }
        }
    }

    /// Writes the goal embedding (D).
    ///
    /// # Panics
    ///
    /// If `out` is not D long.
    pub fn encode_goal(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("goal", out.len(), self.dim);
        out.copy_from_slice(&self.goals[obs.spawn_index()]);
    }

    /// Writes the inventory embedding (D): Σ E(name) over the entries, zero counts included.
    ///
    /// # Panics
    ///
    /// If `out` is not D long.
    pub fn encode_inventory(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("inventory", out.len(), self.dim);
        out.fill(0.0);
        for (name, _) in obs.inventory() {
            for (o, x) in out.iter_mut().zip(&self.names[name.index()]) {
                *o += x;
            }
        }
    }
}

/// The fixed channels of the symbolic grid, before one channel per vocabulary name.
pub const SYMBOLIC_FIXED: [&str; 8] = [
    "agent",
    "block",
    "door_closed",
    "door_open",
    "switch_off",
    "switch_on",
    "key",
    "corner",
];

/// A symbolic encoding for learned low-level policies: everything a policy
/// needs to act (agent, walls, door state, gate, objects), unlike the AYH grid embedding.
///
/// Layout: the grid (25 cells × ([`SYMBOLIC_FIXED`] + V name channels)), then the inventory
/// (V counts, each `min(count, 5) / 5`, then 1.0 if the key is held), then the goal (V, one-hot),
/// where V is the vocabulary given at construction.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SymbolicEncoder {
    vocab: Vec<NameId>,
    slot: Vec<Option<usize>>,
}

impl SymbolicEncoder {
    /// The encoder over `vocab` (e.g. a task's item set); names outside it are not encoded.
    pub fn new(world: &World, vocab: &[NameId]) -> Self {
        let mut slot = vec![None; world.num_names()];
        let mut kept = Vec::with_capacity(vocab.len());
        for &n in vocab {
            if n.index() < slot.len() && slot[n.index()].is_none() {
                slot[n.index()] = Some(kept.len());
                kept.push(n);
            }
        }
        Self { vocab: kept, slot }
    }

    /// The encoder over every name of `world`.
    pub fn for_world(world: &World) -> Self {
        let all: Vec<NameId> = (0..world.num_names()).map(|i| NameId(i as u16)).collect();
        Self::new(world, &all)
    }

    /// The channel slot of a name, if it is in the vocabulary.
    fn slot_of(&self, name: NameId) -> Option<usize> {
        self.slot.get(name.index()).copied().flatten()
    }

    /// The vocabulary, in channel order.
    pub fn vocab(&self) -> &[NameId] {
        &self.vocab
    }

    /// Channels per cell: 8 fixed + V.
    pub fn channels(&self) -> usize {
        SYMBOLIC_FIXED.len() + self.vocab.len()
    }

    /// The length of the whole encoding: 25·(8 + V) + (V + 1) + V.
    pub fn len(&self) -> usize {
        CELLS * self.channels() + 2 * self.vocab.len() + 1
    }

    /// Whether the encoding is empty (never: the fixed channels are always there).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The encoding of `obs` in a new buffer.
    pub fn encode_vec(&self, obs: &CraftingObs) -> Vec<f32> {
        let mut out = vec![0.0; self.len()];
        self.encode(obs, &mut out);
        out
    }

    /// Writes the encoding of `obs`.
    ///
    /// # Panics
    ///
    /// If `out` is not [`len`](Self::len) long.
    pub fn encode(&self, obs: &CraftingObs, out: &mut [f32]) {
        check_len("symbolic", out.len(), self.len());
        out.fill(0.0);
        let c = self.channels();
        let v = self.vocab.len();
        let (grid, rest) = out.split_at_mut(CELLS * c);
        let (inventory, goal) = rest.split_at_mut(v + 1);
        for (i, chunk) in grid.chunks_exact_mut(c).enumerate() {
            self.encode_cell(obs, Pos::from_index(i), chunk);
        }
        self.encode_inventory_and_goal(obs, inventory, goal);
    }

    /// Writes one cell's channels (`channels()` long, zeroed by the caller): the fixed ones
    /// and the cell's name.
    pub(crate) fn encode_cell(&self, obs: &CraftingObs, p: Pos, chunk: &mut [f32]) {
        let cell = obs.cell(p);
        chunk[0] = f32::from(u8::from(p == obs.agent()));
        chunk[1] = f32::from(u8::from(cell.block));
        if cell.door {
            chunk[if obs.door_open() { 3 } else { 2 }] = 1.0;
        }
        if cell.switch && obs.gate() == Gate::Switch {
            chunk[if obs.switch_state() == 1 { 5 } else { 4 }] = 1.0;
        }
        chunk[7] = f32::from(u8::from(cell.corner));
        if let Some(o) = cell.object {
            if o.kind == ObjectKind::Key {
                chunk[6] = 1.0;
            }
            if let Some(s) = self.slot_of(o.name) {
                chunk[SYMBOLIC_FIXED.len() + s] = 1.0;
            }
        }
    }

    /// Writes the inventory (V + 1 long) and the goal (V long), both zeroed by the caller.
    pub(crate) fn encode_inventory_and_goal(
        &self,
        obs: &CraftingObs,
        inventory: &mut [f32],
        goal: &mut [f32],
    ) {
        let v = self.vocab.len();
        for (name, count) in obs.inventory() {
            if let Some(s) = self.slot_of(name) {
                inventory[s] = count.min(5) as f32 / 5.0;
            }
        }
        inventory[v] = f32::from(u8::from(obs.count(obs.world().key()) > 0));
        if let Some(s) = self.slot_of(obs.goal()) {
            goal[s] = 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn name_tokens_light_the_channels_a_type_token_would() {
        assert_eq!(name_channels("Wooden Door Station"), 1 << CH_DOOR);
        assert_eq!(name_channels("Iron Door"), 1 << CH_DOOR);
        assert_eq!(name_channels("Key"), 1 << CH_KEY);
        assert_eq!(name_channels("key"), 0);
        assert_eq!(name_channels("Wood stairs Station"), 0);
    }

    #[test]
    fn the_default_vectors_are_fixed_and_distinct() {
        let words = HashedWords::new(AYH_DIM);
        let a = embed_phrase(&words, "gold ore");
        assert_eq!(a, embed_phrase(&words, "Gold  Ore"));
        let b = embed_phrase(&words, "iron ore");
        let dot: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        // "ore" is shared: the dot product is about 1 (one common unit vector).
        assert!((dot - 1.0).abs() < 0.3, "{dot}");
    }
}
