//! Episode generation (`docs/crafting.md`, "Episode generation") and explicit layouts
//! ([`Scenario`]) for tests and replays.

use mead_abstraction::rng::{ComponentRng, below};
use thiserror::Error;

use super::game::{CELLS, CraftingObs, Gate, ObjectKind, Pos, SIZE, Wall};
use super::recipes::{KEY_NAME, NameKind};

/// Draws a new episode into `obs` with the original game's distributions, from the port's own
/// seeded stream (`docs/crafting.md`, "Episode generation" and "The port's own random
/// streams"). `font_uses` is a font's capacity when fonts deplete.
pub(crate) fn sample(obs: &mut CraftingObs, rng: &mut ComponentRng, font_uses: Option<u32>) {
    let world = std::sync::Arc::clone(obs.world());
    // 1. The spawn.
    let spawn = below(rng, world.spawns().len() as u32) as usize;
    // 2–4. The wall, the closed door, the agent's side.
    let vertical = below(rng, 2) == 1;
    let line = 1 + below(rng, 3) as u8;
    let opening = below(rng, SIZE as u32) as u8;
    let side = if below(rng, 2) == 0 { -1 } else { 1 };
    // 5. The gate.
    let gate = if below(rng, 2) == 0 {
        Gate::Switch
    } else {
        Gate::Key
    };
    let wall = Wall {
        vertical,
        line,
        opening,
        side,
    };
    obs.start(spawn, wall, gate);
    let mut cells = [Pos::new(0, 0); CELLS];
    let mut n = 0;
    for i in 0..CELLS {
        let p = Pos::from_index(i);
        if wall.on_agent_side(p) {
            cells[n] = p;
            n += 1;
        }
    }
    let gate_cell = cells[below(rng, n as u32) as usize];
    match gate {
        Gate::Switch => obs.put_switch(gate_cell),
        Gate::Key => obs.put_object(gate_cell, world.key(), None),
    }
    // 6. The agent: may share the gate's cell.
    obs.put_agent(cells[below(rng, n as u32) as usize]);
    // 7. The reachability check always passes by construction (both lie on the agent side).
    // 8. The spawn's objects, each on a free cell of either side (the agent's cell included).
    for &name in &world.spawn(spawn).objects {
        let mut n = 0;
        for i in 0..CELLS {
            let c = &obs.cells()[i];
            if c.object.is_none() && !c.block && !c.door && !c.switch {
                cells[n] = Pos::from_index(i);
                n += 1;
            }
        }
        // A validated spawn has at most 19 objects, and 19 cells are free before the first.
        let p = cells[below(rng, n as u32) as usize];
        obs.put_object(p, name, font_uses);
    }
    // 9–10. Corners and the per-step hook.
    obs.finish_reset();
}

/// An explicit episode layout: every choice of a reset (spawn, wall, gate, agent, objects)
/// made by hand.
///
/// [`CraftingEnv::reset_to`](super::CraftingEnv::reset_to) loads it; [`Scenario::of`] reads
/// one back from a state, so a sampled episode can be edited and replayed. Names are the
/// world's exact strings.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scenario {
    /// The spawn (index into the world's spawns): the goal and the task depth.
    pub spawn: usize,
    /// The wall (its `side` is the agent's side).
    pub wall: Wall,
    /// What opens the door.
    pub gate: Gate,
    /// Where the switch or the key lies.
    pub gate_pos: Pos,
    /// The agent's cell.
    pub agent: Pos,
    /// The named objects (fonts, stations, ground items) and their cells. They need not be
    /// the spawn's objects.
    pub objects: Vec<(String, Pos)>,
    /// The starting inventory (a count of 0 makes a zero entry).
    pub inventory: Vec<(String, u32)>,
}

/// Why a [`Scenario`] cannot be loaded.
#[derive(Debug, Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The spawn index is out of range.
    #[error("spawn {spawn} does not exist: the world has {spawns} spawns")]
    NoSuchSpawn {
        /// The refused index.
        spawn: usize,
        /// The number of spawns.
        spawns: usize,
    },
    /// The wall's line must be 1..=3, its opening 0..=4 and its side ±1.
    #[error("the wall {wall:?} is malformed: line in 1..=3, opening in 0..=4, side +1 or -1")]
    BadWall {
        /// The refused wall.
        wall: Wall,
    },
    /// A position is off the 5 × 5 map.
    #[error("{what} at ({x}, {y}) is off the 5 x 5 map", x = pos.x, y = pos.y)]
    OffMap {
        /// What was placed.
        what: String,
        /// Where.
        pos: Pos,
    },
    /// A position is on the wall line (a Block or the Door).
    #[error("{what} at ({x}, {y}) is on the wall", x = pos.x, y = pos.y)]
    OnWall {
        /// What was placed.
        what: String,
        /// Where.
        pos: Pos,
    },
    /// Two named objects (or an object and the gate) on one cell.
    #[error("{what} at ({x}, {y}) shares its cell with {other}", x = pos.x, y = pos.y)]
    Occupied {
        /// What was placed.
        what: String,
        /// Where.
        pos: Pos,
        /// What is there already.
        other: String,
    },
    /// A name the world does not know, or one of the wrong kind.
    #[error("{name:?} cannot be used as {role}: {problem}")]
    BadName {
        /// The refused name.
        name: String,
        /// Where it was used ("an object", "an inventory item").
        role: &'static str,
        /// Why.
        problem: &'static str,
    },
}

impl Scenario {
    /// The layout of `obs` (its objects and inventory as they are now).
    pub fn of(obs: &CraftingObs) -> Scenario {
        let world = obs.world();
        let mut gate_pos = Pos::new(0, 0);
        let mut objects = Vec::new();
        for (i, c) in obs.cells().iter().enumerate() {
            let p = Pos::from_index(i);
            if c.switch {
                gate_pos = p;
            }
            match c.object {
                Some(o) if o.kind == ObjectKind::Key => gate_pos = p,
                Some(o) => objects.push((world.name(o.name).to_owned(), p)),
                None => {}
            }
        }
        Scenario {
            spawn: obs.spawn_index(),
            wall: obs.wall(),
            gate: obs.gate(),
            gate_pos,
            agent: obs.agent(),
            objects,
            inventory: obs
                .inventory()
                .map(|(n, c)| (world.name(n).to_owned(), c))
                .collect(),
        }
    }

    /// Loads the layout into `obs` (whose world resolves the names).
    pub(crate) fn load(
        &self,
        obs: &mut CraftingObs,
        font_uses: Option<u32>,
    ) -> Result<(), ScenarioError> {
        let world = std::sync::Arc::clone(obs.world());
        if self.spawn >= world.spawns().len() {
            return Err(ScenarioError::NoSuchSpawn {
                spawn: self.spawn,
                spawns: world.spawns().len(),
            });
        }
        if !self.wall.is_valid() {
            return Err(ScenarioError::BadWall { wall: self.wall });
        }
        let on_wall = |p: Pos| (if self.wall.vertical { p.x } else { p.y }) == self.wall.line;
        let check = |what: &str, p: Pos| {
            if !p.on_map() {
                Err(ScenarioError::OffMap {
                    what: what.to_owned(),
                    pos: p,
                })
            } else if on_wall(p) {
                Err(ScenarioError::OnWall {
                    what: what.to_owned(),
                    pos: p,
                })
            } else {
                Ok(())
            }
        };
        let gate_word = match self.gate {
            Gate::Switch => "the switch",
            Gate::Key => "the key",
        };
        check(gate_word, self.gate_pos)?;
        check("the agent", self.agent)?;
        let mut taken: Vec<(Pos, String)> = vec![(self.gate_pos, gate_word.to_owned())];
        let mut placed = Vec::with_capacity(self.objects.len());
        for (name, p) in &self.objects {
            let id = world.lookup(name).ok_or(ScenarioError::BadName {
                name: name.clone(),
                role: "an object",
                problem: "the world has no such name",
            })?;
            if name == KEY_NAME {
                return Err(ScenarioError::BadName {
                    name: name.clone(),
                    role: "an object",
                    problem: "the key is placed as the gate (gate = Key, gate_pos)",
                });
            }
            check(name, *p)?;
            if let Some((_, other)) = taken.iter().find(|(q, _)| q == p) {
                return Err(ScenarioError::Occupied {
                    what: name.clone(),
                    pos: *p,
                    other: other.clone(),
                });
            }
            taken.push((*p, name.clone()));
            placed.push((id, *p));
        }
        let mut inventory = Vec::with_capacity(self.inventory.len());
        for (name, count) in &self.inventory {
            let id = world.lookup(name).ok_or(ScenarioError::BadName {
                name: name.clone(),
                role: "an inventory item",
                problem: "the world has no such name",
            })?;
            if world.kind(id) != NameKind::Item {
                return Err(ScenarioError::BadName {
                    name: name.clone(),
                    role: "an inventory item",
                    problem: "fonts and stations never enter the inventory",
                });
            }
            inventory.push((id, *count));
        }
        obs.start(self.spawn, self.wall, self.gate);
        match self.gate {
            Gate::Switch => obs.put_switch(self.gate_pos),
            Gate::Key => obs.put_object(self.gate_pos, world.key(), None),
        }
        obs.put_agent(self.agent);
        for (id, p) in placed {
            obs.put_object(p, id, font_uses);
        }
        for (id, count) in inventory {
            obs.set_inventory(id, count);
        }
        obs.finish_reset();
        Ok(())
    }
}
