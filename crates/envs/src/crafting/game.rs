//! The game state and its rule engine: movement, the door and its gate, grab, mine and craft,
//! the inventory caps and the goal test (`docs/crafting.md`, "The game" to "A step").
//!
//! The game is fully observed, so the state *is* the observation: [`CraftingObs`] holds the
//! grid, the agent, the door and gate, the inventory and the goal, and offers read-only
//! accessors. The encoders of [`obs`](super::obs) turn it into the AYH vectors.

use std::sync::Arc;

use super::recipes::{NameId, NameKind, Rule, Verb};
use super::world::{Spawn, World};

/// The width and height of the map.
pub const SIZE: usize = 5;

/// The number of cells.
pub const CELLS: usize = SIZE * SIZE;

/// A created item stops growing at this count, as in the original game.
pub const CREATE_CAP: u32 = 5;

/// Using a font does nothing while some inventory entry equals this count.
pub const FONT_ENTRY_GUARD: u32 = 5;

/// Using a font or crafting does nothing while the inventory total equals this count.
pub const TOTAL_GUARD: u32 = 10;

/// A cell (x, y): x is the column 0..5, y the row 0..5, and `up` is y + 1 (the original's
/// axes: its human UI draws y = 4 at the top).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Pos {
    /// The column.
    pub x: u8,
    /// The row.
    pub y: u8,
}

impl Pos {
    /// The cell (x, y).
    pub const fn new(x: u8, y: u8) -> Pos {
        Pos { x, y }
    }

    /// Whether the cell is on the map.
    pub const fn on_map(self) -> bool {
        (self.x as usize) < SIZE && (self.y as usize) < SIZE
    }

    /// The index of the cell in `[x][y]` order (`x * 5 + y`), the order of every grid encoding.
    pub const fn index(self) -> usize {
        self.x as usize * SIZE + self.y as usize
    }

    /// The cell of index `i` (`i < 25`).
    pub const fn from_index(i: usize) -> Pos {
        Pos::new((i / SIZE) as u8, (i % SIZE) as u8)
    }

    /// The neighbouring cell in direction `action` (a move), if it is on the map.
    pub fn moved(self, action: Action) -> Option<Pos> {
        let (dx, dy) = action.delta()?;
        let x = self.x.checked_add_signed(dx)?;
        let y = self.y.checked_add_signed(dy)?;
        let p = Pos::new(x, y);
        p.on_map().then_some(p)
    }

    /// Whether `other` is 4-adjacent (Manhattan distance 1; diagonals don't count).
    pub const fn is_adjacent(self, other: Pos) -> bool {
        self.x.abs_diff(other.x) + self.y.abs_diff(other.y) == 1
    }
}

/// The eight primitive actions, with the AYH gym indices (`docs/crafting.md`, "Actions").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    /// 0: move to (x, y + 1) (MEAD's N).
    Up,
    /// 1: move to (x, y − 1) (S).
    Down,
    /// 2: move to (x + 1, y) (E).
    Right,
    /// 3: move to (x − 1, y) (W).
    Left,
    /// 4: `toggle_switch`: flip the switch under the agent, or open a 4-adjacent door with the key.
    Toggle,
    /// 5: pick up the ground item under the agent (or use a font with `grab` rules).
    Grab,
    /// 6: use the font under the agent.
    Mine,
    /// 7: use the station under the agent.
    Craft,
}

impl Action {
    /// All eight, by index.
    pub const ALL: [Action; 8] = [
        Action::Up,
        Action::Down,
        Action::Right,
        Action::Left,
        Action::Toggle,
        Action::Grab,
        Action::Mine,
        Action::Craft,
    ];

    /// The four moves, in the fixed neighbour order of the behaviours' BFS.
    pub const MOVES: [Action; 4] = [Action::Up, Action::Down, Action::Right, Action::Left];

    /// The gym action index.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The action of gym index `i`.
    pub fn from_index(i: usize) -> Option<Action> {
        Action::ALL.get(i).copied()
    }

    /// The engine's name (`up`, ..., `toggle_switch`, `grab`, `mine`, `craft`).
    pub const fn name(self) -> &'static str {
        match self {
            Action::Up => "up",
            Action::Down => "down",
            Action::Right => "right",
            Action::Left => "left",
            Action::Toggle => "toggle_switch",
            Action::Grab => "grab",
            Action::Mine => "mine",
            Action::Craft => "craft",
        }
    }

    /// MEAD's name (N, S, E, W, toggle, grab, mine, craft).
    pub const fn mead_name(self) -> &'static str {
        match self {
            Action::Up => "N",
            Action::Down => "S",
            Action::Right => "E",
            Action::Left => "W",
            Action::Toggle => "toggle",
            Action::Grab => "grab",
            Action::Mine => "mine",
            Action::Craft => "craft",
        }
    }

    /// The (dx, dy) of a move; `None` for the other actions.
    pub const fn delta(self) -> Option<(i8, i8)> {
        match self {
            Action::Up => Some((0, 1)),
            Action::Down => Some((0, -1)),
            Action::Right => Some((1, 0)),
            Action::Left => Some((-1, 0)),
            _ => None,
        }
    }

    /// The action that fires rules of `verb`, if a primitive action does (`chop` has none).
    pub const fn of_verb(verb: Verb) -> Option<Action> {
        match verb {
            Verb::Mine => Some(Action::Mine),
            Verb::Craft => Some(Action::Craft),
            Verb::Grab => Some(Action::Grab),
            Verb::Chop => None,
        }
    }
}

/// What a named object on the map is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObjectKind {
    /// A resource font (`ResourceFont`).
    Font,
    /// A crafting station (`CraftingContainer`).
    Station,
    /// A ground item (`CraftingItem`), e.g. a tool.
    Item,
    /// The door key (a `CraftingItem` named `"key"` whose type token is `Key`).
    Key,
}

/// A named object on the map. No two share a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Object {
    /// What it is.
    pub kind: ObjectKind,
    /// Its name (`str_id`).
    pub name: NameId,
}

/// One map cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Cell {
    /// The named object (font, station, ground item or key), if any.
    pub object: Option<Object>,
    /// A wall Block (impassable).
    pub block: bool,
    /// The Door (passable only while open).
    pub door: bool,
    /// The Switch (switch mode only).
    pub switch: bool,
    /// An inert Corner marker.
    pub corner: bool,
    uses_left: u32,
}

impl Cell {
    const EMPTY: Cell = Cell {
        object: None,
        block: false,
        door: false,
        switch: false,
        corner: false,
        uses_left: u32::MAX,
    };

    /// How many more times the font here can be used, when fonts deplete
    /// ([`CraftingConfig::deplete_fonts`](super::CraftingConfig::deplete_fonts));
    /// `None` for an infinite font or no font.
    pub fn uses_left(&self) -> Option<u32> {
        match self.object {
            Some(Object {
                kind: ObjectKind::Font,
                ..
            }) if self.uses_left != u32::MAX => Some(self.uses_left),
            _ => None,
        }
    }
}

/// What opens the door.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Gate {
    /// A switch: the door is open exactly while the switch is in state 1.
    Switch,
    /// A key: `toggle_switch` next to the door with the key in the inventory opens it for good.
    Key,
}

/// The wall: four Blocks and the Door on one line, splitting the map into two rooms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Wall {
    /// `false`: a horizontal wall at y = `line` (AYH `dim = 0`); `true`: vertical, at x = `line`.
    pub vertical: bool,
    /// The line, in 1..=3.
    pub line: u8,
    /// The position of the Door along the line, in 0..=4.
    pub opening: u8,
    /// The agent's side: +1 or −1 (the cells with `side · (coord − line) > 0`).
    pub side: i8,
}

impl Wall {
    /// The Door's cell.
    pub const fn door(&self) -> Pos {
        if self.vertical {
            Pos::new(self.line, self.opening)
        } else {
            Pos::new(self.opening, self.line)
        }
    }

    /// Which side of the wall `p` lies on: +1, −1, or 0 on the line.
    pub const fn side_of(&self, p: Pos) -> i8 {
        let c = if self.vertical { p.x } else { p.y };
        if c > self.line {
            1
        } else if c < self.line {
            -1
        } else {
            0
        }
    }

    /// Whether `p` is strictly on the agent's side.
    pub const fn on_agent_side(&self, p: Pos) -> bool {
        self.side_of(p) == self.side
    }

    /// Whether `p` is strictly on the far side (behind the door).
    pub const fn on_far_side(&self, p: Pos) -> bool {
        self.side_of(p) == -self.side
    }

    /// Whether the wall is well formed: line in 1..=3, opening in 0..=4, side ±1.
    pub const fn is_valid(&self) -> bool {
        self.line >= 1 && self.line <= 3 && self.opening < SIZE as u8 && self.side.abs() == 1
    }
}

/// The full game state, which is also the observation (the game is fully observed).
#[derive(Clone, Debug, PartialEq)]
pub struct CraftingObs {
    world: Arc<World>,
    cells: [Cell; CELLS],
    agent: Pos,
    wall: Wall,
    gate: Gate,
    door_open: bool,
    switch_state: u8,
    inventory: Vec<Option<u32>>,
    inventory_order: Vec<NameId>,
    spawn: usize,
    steps: u32,
    finished: bool,
    close_fonts_on_craft: bool,
}

impl CraftingObs {
    /// An empty map for `world` (before the first reset): no wall, nothing placed.
    pub(crate) fn blank(world: Arc<World>) -> CraftingObs {
        let n = world.num_names();
        CraftingObs {
            world,
            cells: [Cell::EMPTY; CELLS],
            agent: Pos::new(0, 0),
            wall: Wall {
                vertical: false,
                line: 2,
                opening: 0,
                side: 1,
            },
            gate: Gate::Switch,
            door_open: false,
            switch_state: 0,
            inventory: vec![None; n],
            inventory_order: Vec::new(),
            spawn: 0,
            steps: 0,
            finished: false,
            close_fonts_on_craft: false,
        }
    }

    /// Makes every font vanish at the first successful craft of an episode (see
    /// [`CraftingConfig::close_fonts_on_craft`](super::CraftingConfig::close_fonts_on_craft)).
    pub(crate) fn set_close_fonts_on_craft(&mut self, close: bool) {
        self.close_fonts_on_craft = close;
    }

    /// Clears the map and draws the wall and the closed door (steps 2–3 of a reset).
    pub(crate) fn start(&mut self, spawn: usize, wall: Wall, gate: Gate) {
        self.cells = [Cell::EMPTY; CELLS];
        for i in 0..SIZE as u8 {
            let p = if wall.vertical {
                Pos::new(wall.line, i)
            } else {
                Pos::new(i, wall.line)
            };
            let c = &mut self.cells[p.index()];
            if i == wall.opening {
                c.door = true;
            } else {
                c.block = true;
            }
        }
        self.wall = wall;
        self.gate = gate;
        self.door_open = false;
        self.switch_state = 0;
        self.inventory.fill(None);
        self.inventory_order.clear();
        self.spawn = spawn;
        self.steps = 0;
        self.finished = false;
    }

    /// Places `name` (of the world's kind) at `p`; `uses` is a font's capacity (`None`: infinite).
    pub(crate) fn put_object(&mut self, p: Pos, name: NameId, uses: Option<u32>) {
        let kind = if name == self.world.key() {
            ObjectKind::Key
        } else {
            match self.world.kind(name) {
                NameKind::Font => ObjectKind::Font,
                NameKind::Station => ObjectKind::Station,
                NameKind::Item => ObjectKind::Item,
            }
        };
        let c = &mut self.cells[p.index()];
        c.object = Some(Object { kind, name });
        c.uses_left = match (kind, uses) {
            (ObjectKind::Font, Some(n)) => n,
            _ => u32::MAX,
        };
    }

    /// Places the switch at `p`.
    pub(crate) fn put_switch(&mut self, p: Pos) {
        self.cells[p.index()].switch = true;
    }

    /// Sets the agent's cell.
    pub(crate) fn put_agent(&mut self, p: Pos) {
        self.agent = p;
    }

    /// Sets an inventory entry (a count of 0 keeps a zero entry).
    pub(crate) fn set_inventory(&mut self, name: NameId, count: u32) {
        let slot = &mut self.inventory[name.index()];
        if slot.is_none() {
            self.inventory_order.push(name);
        }
        *slot = Some(count);
    }

    /// Adds the corner markers and runs the per-step hook once (the last steps of a reset).
    pub(crate) fn finish_reset(&mut self) {
        for p in [
            Pos::new(0, 0),
            Pos::new(0, 4),
            Pos::new(4, 0),
            Pos::new(4, 4),
        ] {
            self.cells[p.index()].corner = true;
        }
        self.hook();
    }

    /// The world this state belongs to.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }

    /// The cell at `p`.
    pub fn cell(&self, p: Pos) -> &Cell {
        &self.cells[p.index()]
    }

    /// Every cell, in `[x][y]` order ([`Pos::index`]).
    pub fn cells(&self) -> &[Cell; CELLS] {
        &self.cells
    }

    /// The agent's cell.
    pub fn agent(&self) -> Pos {
        self.agent
    }

    /// The wall.
    pub fn wall(&self) -> Wall {
        self.wall
    }

    /// What opens the door.
    pub fn gate(&self) -> Gate {
        self.gate
    }

    /// Whether the door is open.
    pub fn door_open(&self) -> bool {
        self.door_open
    }

    /// The switch's state (0 or 1; always 0 in key mode).
    pub fn switch_state(&self) -> u8 {
        self.switch_state
    }

    /// Whether the agent may enter `p`: on the map, no Block, no closed Door.
    pub fn passable(&self, p: Pos) -> bool {
        let c = &self.cells[p.index()];
        !c.block && (!c.door || self.door_open)
    }

    /// The inventory entry of `name`: `None` if it never entered the inventory, `Some(0)` once
    /// used up (as in the original game, entries are never deleted).
    pub fn entry(&self, name: NameId) -> Option<u32> {
        self.inventory[name.index()]
    }

    /// The inventory count of `name` (0 when there is no entry).
    pub fn count(&self, name: NameId) -> u32 {
        self.inventory[name.index()].unwrap_or(0)
    }

    /// The inventory entries, zero counts included, in the order they were created.
    pub fn inventory(&self) -> impl Iterator<Item = (NameId, u32)> + '_ {
        self.inventory_order
            .iter()
            .map(|&n| (n, self.inventory[n.index()].unwrap_or(0)))
    }

    /// The sum of all inventory counts.
    pub fn total(&self) -> u64 {
        self.inventory().map(|(_, c)| u64::from(c)).sum()
    }

    /// Whether the inventory holds the key (an entry exists: the toggle's own test).
    pub fn has_key(&self) -> bool {
        self.entry(self.world.key()).is_some()
    }

    /// The index of the episode's spawn in [`World::spawns`].
    pub fn spawn_index(&self) -> usize {
        self.spawn
    }

    /// The episode's spawn: its goal text, goal item and depth.
    pub fn spawn(&self) -> &Spawn {
        self.world.spawn(self.spawn)
    }

    /// The goal item.
    pub fn goal(&self) -> NameId {
        self.spawn().goal
    }

    /// Primitive steps taken this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether the goal was reached (every action is a no-op from then on).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The cells holding a named object called `name`, in index order.
    pub fn cells_with(&self, name: NameId) -> impl Iterator<Item = Pos> + '_ {
        (0..CELLS)
            .filter(move |&i| self.cells[i].object.is_some_and(|o| o.name == name))
            .map(Pos::from_index)
    }

    /// Whether some object on the map is called `name`.
    pub fn in_world(&self, name: NameId) -> bool {
        self.cells
            .iter()
            .any(|c| c.object.is_some_and(|o| o.name == name))
    }

    /// Whether the inventory satisfies every input of `rule`.
    pub fn satisfies(&self, rule: &Rule) -> bool {
        rule.inputs().all(|(n, c)| self.count(n) >= c)
    }

    /// The switch's cell, in switch mode.
    pub fn switch_cell(&self) -> Option<Pos> {
        (0..CELLS)
            .find(|&i| self.cells[i].switch)
            .map(Pos::from_index)
    }

    /// Takes one action, runs the per-step hook and the goal test (`docs/crafting.md`, "A
    /// step").
    /// A finished game ignores every action.
    pub(crate) fn apply(&mut self, action: Action) {
        if self.finished {
            return;
        }
        self.steps += 1;
        match action {
            Action::Up | Action::Down | Action::Right | Action::Left => {
                if let Some(t) = self.agent.moved(action)
                    && self.passable(t)
                {
                    self.agent = t;
                }
            }
            Action::Toggle => {
                if self.cells[self.agent.index()].switch {
                    self.switch_state = (self.switch_state + 1) % 2;
                } else if self.has_key() && self.wall.door().is_adjacent(self.agent) {
                    self.door_open = true;
                }
            }
            Action::Grab => match self.cells[self.agent.index()].object {
                Some(Object {
                    kind: ObjectKind::Font,
                    name,
                }) => self.use_font(name, Verb::Grab),
                Some(Object {
                    kind: ObjectKind::Item | ObjectKind::Key,
                    name,
                }) => {
                    self.cells[self.agent.index()].object = None;
                    let n = self.count(name);
                    self.set_inventory(name, n.saturating_add(1));
                }
                _ => {}
            },
            Action::Mine => {
                if let Some(Object {
                    kind: ObjectKind::Font,
                    name,
                }) = self.cells[self.agent.index()].object
                {
                    self.use_font(name, Verb::Mine);
                }
            }
            Action::Craft => {
                if let Some(Object {
                    kind: ObjectKind::Station,
                    name,
                }) = self.cells[self.agent.index()].object
                    && self.total() != u64::from(TOTAL_GUARD)
                    && self.fire(name, Verb::Craft)
                    && self.close_fonts_on_craft
                {
                    for c in &mut self.cells {
                        if c.object.is_some_and(|o| o.kind == ObjectKind::Font) {
                            c.object = None;
                            c.uses_left = u32::MAX;
                        }
                    }
                }
            }
        }
        self.hook();
        let spawn = self.world.spawn(self.spawn);
        self.finished = spawn.goals().all(|(g, n)| self.entry(g) == Some(n));
    }

    /// A font use: the inventory guard, then the first satisfied rule, then depletion.
    fn use_font(&mut self, font: NameId, verb: Verb) {
        let guard = self.inventory().any(|(_, c)| c == FONT_ENTRY_GUARD)
            || self.total() == u64::from(TOTAL_GUARD);
        if guard || !self.fire(font, verb) {
            return;
        }
        let c = &mut self.cells[self.agent.index()];
        if c.uses_left != u32::MAX {
            c.uses_left -= 1;
            if c.uses_left == 0 {
                c.object = None;
                c.uses_left = u32::MAX;
            }
        }
    }

    /// Applies the first rule of `verb` at `location` whose inputs the inventory holds.
    fn fire(&mut self, location: NameId, verb: Verb) -> bool {
        let world = Arc::clone(&self.world);
        let book = world.book();
        let Some(rule) = book
            .rules_at(location)
            .iter()
            .map(|&r| book.rule(r as usize))
            .find(|r| r.verb == verb && self.satisfies(r))
        else {
            return false;
        };
        for &(item, n) in &rule.consumes {
            let c = self.count(item);
            self.set_inventory(item, c - n);
        }
        self.create(rule.creates, rule.amount);
        true
    }

    /// The creation cap: add below 5, nothing at 5 or more, set when absent (the original's
    /// rule).
    fn create(&mut self, item: NameId, amount: u32) {
        match self.entry(item) {
            Some(c) if c < CREATE_CAP => self.set_inventory(item, c.saturating_add(amount)),
            Some(_) => {}
            None => self.set_inventory(item, amount),
        }
    }

    /// The per-step hook: in switch mode the door is open exactly while the switch is 1.
    fn hook(&mut self) {
        if self.gate == Gate::Switch {
            self.door_open = self.switch_state == 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_follow_the_ayh_axes_and_stop_at_the_edge() {
        let p = Pos::new(0, 4);
        assert_eq!(p.moved(Action::Up), None, "up is y + 1, off the top row");
        assert_eq!(p.moved(Action::Down), Some(Pos::new(0, 3)));
        assert_eq!(p.moved(Action::Right), Some(Pos::new(1, 4)));
        assert_eq!(p.moved(Action::Left), None);
        assert_eq!(p.moved(Action::Grab), None);
        assert_eq!(Pos::from_index(p.index()), p);
        assert_eq!(Pos::new(2, 3).index(), 13, "[x][y] order");
        assert!(Pos::new(2, 2).is_adjacent(Pos::new(2, 1)));
        assert!(!Pos::new(2, 2).is_adjacent(Pos::new(1, 1)));
        assert!(!Pos::new(2, 2).is_adjacent(Pos::new(2, 2)));
        for (i, a) in Action::ALL.into_iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(Action::from_index(i), Some(a));
        }
        assert_eq!(Action::from_index(8), None);
    }

    #[test]
    fn the_wall_splits_the_map_into_two_sides() {
        let wall = Wall {
            vertical: true,
            line: 1,
            opening: 4,
            side: 1,
        };
        assert_eq!(wall.door(), Pos::new(1, 4));
        assert!(wall.on_agent_side(Pos::new(3, 0)));
        assert!(wall.on_far_side(Pos::new(0, 0)));
        assert_eq!(wall.side_of(Pos::new(1, 2)), 0);
        assert!(wall.is_valid());
        assert!(!Wall { line: 0, ..wall }.is_valid());
        assert!(!Wall { side: 0, ..wall }.is_valid());
    }
}
