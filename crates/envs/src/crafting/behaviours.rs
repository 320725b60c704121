//! The scripted behaviours π_b of the crafting Ab-MDP (`docs/crafting.md`, "Behaviours"),
//! written against
//! [`CraftingObs`] only.
//!
//! Every policy is stateless and closed-loop: each primitive step is recomputed from the
//! observation, so an option that timed out after k steps simply resumes when re-selected.
//!
//! | behaviour b | policy |
//! |---|---|
//! | (G → in_inventory), G a ground item on the map | NAV(cells with G) → `grab` |
//! | (P → in_inventory), P made by a rule whose inputs are held, at a location on the map | NAV(the nearest such location) → its action (`mine` / `craft` / `grab`) |
//! | (I → absent), I an inventory item some rule consumes, inputs held, location on the map | NAV(the nearest such location) → its action |
//! | (F → absent), F a depleting font (only with `deplete_fonts`) | NAV(F) → use it |
//! | anything else (no drop action; stations, fonts and tools are never removed) | uniformly random primitive actions from a seeded stream until the option ends (there is no no-op action) |
//!
//! With count attributes ([`AttributeKind::Count`]) a change is ±1: +1 obtains one more of
//! the item (as "→ in_inventory" above, also when some are held), −1 uses one up (as "→
//! absent").
//!
//! With two-item behaviours ([`AbstractionConfig::behaviour_items`] = 2, paper App.
//! "Multi-Item Behaviours") the candidates are every single change and every pair of changes
//! of two items, and a behaviour succeeds only when X′ = Δ(X, b)
//! ([`Behaviour::happened_exactly`]): the items it names change as it says and no other item
//! changes. A pair runs the policy of its gain (of its first change when both are losses, or
//! both gains, which no single action makes); the success test, not the policy, tells
//! whether the other item did what the behaviour says.
//!
//! Why the exact test: under the paper's test (the named items take their attributes), the
//! paper's I = 2 set of (N choose 2) × m² behaviours holds "plank + 1, keep the door", which
//! succeeds whenever a plank is crafted, while its Δ keeps the wood the craft used up: the
//! single-item error again. We measured it: on stairs-and-door that set planned through
//! such pairs and ended at 0.00 success (seed 0, 50k frames; commit e847a65). The exact
//! test makes the keeps redundant (a change with a keep is the single change), so they are
//! not offered.
//!
//! NAV is a BFS over the 4-connected map, neighbours in the fixed order up, down, right, left
//! (ties go to the first target found); Blocks and the closed Door block it. When no target
//! is reachable, the closed door is in the way and NAV opens it first: in switch mode walk to
//! the switch and toggle it (only while the door is closed); in key mode grab the key, walk to
//! a cell 4-adjacent to the door and toggle.

use std::sync::Arc;

use mead_abstraction::rng::{ComponentRng, below, component_rng};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Behaviours, Change, Item, other_attributes,
    single_item_behaviours_with, up_to_two_changes_with,
};

use super::env::NUM_ACTIONS;
use super::game::{Action, CELLS, CraftingObs, Gate, ObjectKind, Pos};
use super::map::{AbstractionConfig, AttributeKind, attr, name_of};
use super::recipes::{NameId, NameKind, Rule};
use super::world::World;

/// The stream name of the behaviours' random fallback: `component_rng(seed, STREAM)`.
pub const STREAM: &str = "crafting-behaviours";

const UNREACHED: u8 = u8::MAX;

/// Shortest paths from the agent: a BFS with the neighbour order up, down, right, left.
#[derive(Clone, Debug)]
pub struct Paths {
    dist: [u8; CELLS],
    first: [Option<Action>; CELLS],
    order: [u8; CELLS],
    reached: usize,
}

impl Paths {
    /// The BFS from the agent's cell of `obs`.
    pub fn from_agent(obs: &CraftingObs) -> Paths {
        let mut p = Paths {
            dist: [UNREACHED; CELLS],
            first: [None; CELLS],
            order: [0; CELLS],
            reached: 0,
        };
        let start = obs.agent();
        p.dist[start.index()] = 0;
        p.order[0] = start.index() as u8;
        p.reached = 1;
        let mut head = 0;
        while head < p.reached {
            let here = Pos::from_index(usize::from(p.order[head]));
            head += 1;
            for m in Action::MOVES {
                let Some(next) = here.moved(m) else { continue };
                let i = next.index();
                if p.dist[i] != UNREACHED || !obs.passable(next) {
                    continue;
                }
                p.dist[i] = p.dist[here.index()] + 1;
                p.first[i] = if here == start {
                    Some(m)
                } else {
                    p.first[here.index()]
                };
                p.order[p.reached] = i as u8;
                p.reached += 1;
            }
        }
        p
    }

    /// The number of moves to `p`, if it is reachable.
    pub fn distance(&self, p: Pos) -> Option<u8> {
        let d = self.dist[p.index()];
        (d != UNREACHED).then_some(d)
    }

    /// The first move of a shortest path to `p` (`None` if unreachable or the agent's cell).
    pub fn first_move(&self, p: Pos) -> Option<Action> {
        self.first[p.index()]
    }

    /// The reachable cell satisfying `target` that the BFS meets first (the nearest one).
    pub fn nearest(&self, target: impl Fn(Pos) -> bool) -> Option<Pos> {
        self.order[..self.reached]
            .iter()
            .map(|&i| Pos::from_index(usize::from(i)))
            .find(|&p| target(p))
    }
}

/// The scripted crafting behaviours; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct CraftingBehaviours {
    world: Arc<World>,
    kind: AttributeKind,
    two_item: bool,
    consumers: Vec<Vec<u16>>,
    rng: ComponentRng,
}

impl CraftingBehaviours {
    /// The single-item behaviours of `world` over presence attributes; `seed` seeds the
    /// random fallback.
    pub fn new(world: Arc<World>, seed: u64) -> Self {
        Self::with_abstraction(world, &AbstractionConfig::default(), seed)
    }

    /// The behaviours of `world` for `abstraction`'s attributes and items per behaviour
    /// (2 gives two-item behaviours, anything else single-item ones).
    pub fn with_abstraction(world: Arc<World>, abstraction: &AbstractionConfig, seed: u64) -> Self {
        let mut consumers = vec![Vec::new(); world.num_names()];
        for (r, rule) in world.book().rules().iter().enumerate() {
            for &(n, _) in &rule.consumes {
                consumers[n.index()].push(r as u16);
            }
        }
        Self {
            world,
            kind: abstraction.attributes,
            two_item: abstraction.behaviour_items == 2,
            consumers,
            rng: component_rng(seed, STREAM),
        }
    }

    /// Restarts the fallback's random stream.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = component_rng(seed, STREAM);
    }

    /// The scripted action of `behaviour` in `obs`, or `None` when the change is impossible
    /// from here (then [`Behaviours::act`] acts at random).
    pub fn script(&self, behaviour: &Behaviour, obs: &CraftingObs) -> Option<Action> {
        let gains = |c: &Change| match self.kind {
            AttributeKind::Presence => c.to == attr::IN_INVENTORY,
            AttributeKind::Count => c.to > c.item.attribute,
        };
        let driver = behaviour
            .changes()
            .find(gains)
            .or_else(|| behaviour.changes().find(|c| !c.is_keep()))?;
        let name = name_of(driver.item.identity).filter(|n| n.index() < self.world.num_names())?;
        match self.kind {
            AttributeKind::Presence => match driver.to {
                attr::IN_INVENTORY => self.obtain(name, obs, false),
                attr::ABSENT => self.remove(name, obs),
                _ => None,
            },
            AttributeKind::Count if gains(&driver) => self.obtain(name, obs, true),
            AttributeKind::Count => self.remove(name, obs),
        }
    }

    /// A rule the agent can fire now (inputs held, a primitive action for its verb).
    fn usable(&self, rule: &Rule, obs: &CraftingObs) -> bool {
        Action::of_verb(rule.verb).is_some() && obs.satisfies(rule)
    }

    /// NAV to the nearest location of one of `rules` (indices) and fire the first usable rule there.
    fn go_fire(&self, rules: &[u16], obs: &CraftingObs) -> Option<Action> {
        let book = self.world.book();
        let usable: Vec<&Rule> = rules
            .iter()
            .map(|&r| book.rule(usize::from(r)))
            .filter(|r| self.usable(r, obs))
            .collect();
        if usable.is_empty() {
            return None;
        }
        let at = |p: Pos| {
            obs.cell(p).object.and_then(|o| {
                matches!(o.kind, ObjectKind::Font | ObjectKind::Station)
                    .then(|| usable.iter().find(|r| r.location == o.name))
                    .flatten()
            })
        };
        go(
            obs,
            |p| at(p).is_some(),
            |p| at(p).and_then(|r| Action::of_verb(r.verb)),
        )
    }

    /// The next action towards one more `name`; `more`: also when some are held.
    fn obtain(&self, name: NameId, obs: &CraftingObs, more: bool) -> Option<Action> {
        if (obs.count(name) > 0 && !more) || self.world.kind(name) != NameKind::Item {
            return None;
        }
        let ground = |p: Pos| {
            obs.cell(p).object.is_some_and(|o| {
                o.name == name && matches!(o.kind, ObjectKind::Item | ObjectKind::Key)
            })
        };
        if (0..CELLS).any(|i| ground(Pos::from_index(i))) {
            return go(obs, ground, |_| Some(Action::Grab));
        }
        self.go_fire(self.world.book().producers(name), obs)
    }

    fn remove(&self, name: NameId, obs: &CraftingObs) -> Option<Action> {
        match self.world.kind(name) {
            NameKind::Item if obs.count(name) > 0 => {
                self.go_fire(&self.consumers[name.index()], obs)
            }
            NameKind::Font => {
                let depleting = obs
                    .cells_with(name)
                    .any(|p| obs.cell(p).uses_left().is_some());
                if depleting {
                    self.go_fire(self.world.book().rules_at(name), obs)
                } else {
                    None
                }
            }
            _ => None,
        }
    }
}

/// NAV to the nearest cell satisfying `target`, then `arrive` there; opens the door when it
/// is in the way. `None` when no target exists or cannot be reached.
fn go(
    obs: &CraftingObs,
    target: impl Fn(Pos) -> bool,
    arrive: impl Fn(Pos) -> Option<Action>,
) -> Option<Action> {
    let paths = Paths::from_agent(obs);
    match paths.nearest(&target) {
        Some(p) if p == obs.agent() => arrive(p),
        Some(p) => paths.first_move(p),
        None if (0..CELLS).any(|i| target(Pos::from_index(i))) => open_door(obs, &paths),
        None => None,
    }
}

/// The next step towards opening the closed door, when no target is reachable (NAV's second
/// step, see the [module docs](self)).
fn open_door(obs: &CraftingObs, paths: &Paths) -> Option<Action> {
    if obs.door_open() {
        return None;
    }
    let agent = obs.agent();
    let toward = |p: Pos| {
        if p == agent {
            None
        } else {
            paths.first_move(p)
        }
    };
    match obs.gate() {
        Gate::Switch => {
            let s = obs.switch_cell()?;
            if s == agent {
                Some(Action::Toggle)
            } else {
                toward(s)
            }
        }
        Gate::Key if !obs.has_key() => {
            let key = paths.nearest(|p| {
                obs.cell(p)
                    .object
                    .is_some_and(|o| o.kind == ObjectKind::Key)
            })?;
            if key == agent {
                Some(Action::Grab)
            } else {
                toward(key)
            }
        }
        Gate::Key => {
            let door = obs.wall().door();
            if agent.is_adjacent(door) {
                Some(Action::Toggle)
            } else {
                toward(paths.nearest(|p| p.is_adjacent(door))?)
            }
        }
    }
}

/// The count changes a behaviour may ask for: one more or one fewer.
fn plus_minus_one(item: Item) -> Vec<Attribute> {
    let a = item.attribute.0;
    let mut out = Vec::with_capacity(2);
    if a > 0 {
        out.push(Attribute(a - 1));
    }
    if a < attr::MAX_COUNT {
        out.push(Attribute(a + 1));
    }
    out
}

impl Behaviours<CraftingObs> for CraftingBehaviours {
    fn candidates(&self, state: &AbstractState) -> Vec<Behaviour> {
        let moves = |item: Item| match self.kind {
            AttributeKind::Presence => other_attributes(attr::NAMES.len())(item),
            AttributeKind::Count => plus_minus_one(item),
        };
        if self.two_item {
            up_to_two_changes_with(state, moves)
        } else {
            single_item_behaviours_with(state, moves)
        }
    }

    fn succeeded(
        &self,
        behaviour: &Behaviour,
        before: &AbstractState,
        after: &AbstractState,
    ) -> bool {
        if self.two_item {
            behaviour.happened_exactly(before, after)
        } else {
            behaviour.succeeded(before, after)
        }
    }

    fn act(&mut self, behaviour: &Behaviour, _state: &AbstractState, obs: &CraftingObs) -> usize {
        match self.script(behaviour, obs) {
            Some(a) => a.index(),
            None => below(&mut self.rng, NUM_ACTIONS as u32) as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crafting::{CraftingConfig, CraftingEnv, CraftingTask, Scenario, Wall};
    use mead_abstraction::Env;

    fn env(agent: Pos) -> CraftingEnv {
        let mut env = CraftingEnv::new(CraftingTask::TwoSteps.world(), CraftingConfig::default());
        let scenario = Scenario {
            spawn: 0,
            wall: Wall {
                vertical: true,
                line: 3,
                opening: 0,
                side: -1,
            },
            gate: Gate::Switch,
            gate_pos: agent,
            agent,
            objects: Vec::new(),
            inventory: Vec::new(),
        };
        env.reset_to(&scenario).expect("valid");
        env
    }

    #[test]
    fn the_bfs_stops_at_the_closed_door_and_goes_through_the_open_one() {
        let mut env = env(Pos::new(0, 4));
        let paths = Paths::from_agent(env.observation());
        assert_eq!(paths.distance(Pos::new(0, 4)), Some(0));
        assert_eq!(paths.distance(Pos::new(2, 0)), Some(6));
        assert_eq!(
            paths.distance(Pos::new(4, 0)),
            None,
            "behind the closed door"
        );
        assert_eq!(paths.distance(Pos::new(3, 2)), None, "a Block");
        assert_eq!(paths.first_move(Pos::new(2, 0)), Some(Action::Down));
        env.step(Action::Toggle.index()).expect("running");
        let paths = Paths::from_agent(env.observation());
        assert_eq!(paths.distance(Pos::new(3, 0)), Some(7), "the door cell");
        assert_eq!(paths.distance(Pos::new(4, 4)), Some(12));
        let nearest = paths.nearest(|p| p.x == 4);
        assert_eq!(nearest, Some(Pos::new(4, 0)));
    }
}
