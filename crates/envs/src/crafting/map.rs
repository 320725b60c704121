//! The crafting object map M (`docs/crafting.md`, "The abstraction"): a fixed, ordered item
//! set per world, each item with one of three attributes read from the observation.

use std::sync::Arc;

use mead_abstraction::{AbstractState, Attribute, Goal, Identity, Item, ObjectMap};
use serde::{Deserialize, Serialize};

use super::game::CraftingObs;
use super::recipes::{NameId, NameKind};
use super::world::World;

/// The three attributes of MEAD's table "2D Crafting attributes", in its order.
pub mod attr {
    use mead_abstraction::Attribute;

    /// On the map (some object there has the item's name).
    pub const IN_WORLD: Attribute = Attribute(0);
    /// In the inventory with a positive count.
    pub const IN_INVENTORY: Attribute = Attribute(1);
    /// Neither.
    pub const ABSENT: Attribute = Attribute(2);
    /// Their names, indexed by the attribute number.
    pub const NAMES: [&str; 3] = ["in_world", "in_inventory", "absent"];

    /// The largest count attribute ([`AttributeKind::Count`](super::AttributeKind::Count)):
    /// the game's creation cap; larger counts read as this one.
    pub const MAX_COUNT: u8 = 5;
    /// The count attributes' names, indexed by the count.
    pub const COUNT_NAMES: [&str; MAX_COUNT as usize + 1] = [
        "count_0", "count_1", "count_2", "count_3", "count_4", "count_5",
    ];

    /// The attribute "the inventory holds `count` of the item" (capped at [`MAX_COUNT`]).
    pub fn count(count: u32) -> Attribute {
        Attribute(count.min(u32::from(MAX_COUNT)) as u8)
    }
}

/// What an item's attribute says (MEAD's three attributes, or the paper's adversarial task).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttributeKind {
    /// MEAD's three attributes: in the world, in the inventory, absent.
    #[default]
    Presence,
    /// The inventory count, 0 to [`attr::MAX_COUNT`] (paper App. "Analysis of Assumptions":
    /// "the attribute here is the quantity of the item in the inventory"). Only the
    /// inventory items (tools and products) are items; fonts and stations, which never
    /// enter the inventory, are not.
    Count,
}

impl AttributeKind {
    /// The attribute names, indexed by the attribute number.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            AttributeKind::Presence => &attr::NAMES,
            AttributeKind::Count => &attr::COUNT_NAMES,
        }
    }

    /// The attribute "held in the inventory `count` times" of a goal item.
    pub fn held(self, count: u32) -> Attribute {
        match self {
            AttributeKind::Presence => attr::IN_INVENTORY,
            AttributeKind::Count => attr::count(count),
        }
    }
}

/// Which names make up the item set (`docs/crafting.md`, "The item set is the spawns'
/// closure").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ItemSetKind {
    /// The closure over the spawns: spawned objects, the products of rules at
    /// spawned locations, and those rules' producible inputs. 3 / 5 / 9 items for MEAD's tasks.
    #[default]
    Closure,
    /// Every name any rule mentions (most permanently absent): an exploration stress test.
    AllRules,
}

/// Settings of the abstraction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AbstractionConfig {
    /// Which names are items.
    pub item_set: ItemSetKind,
    /// Append the door key to the item set (default `false`: `docs/crafting.md`, "The key is
    /// not an item").
    pub include_key_item: bool,
    /// What the attributes say (default: presence).
    pub attributes: AttributeKind,
    /// Items one behaviour changes: 1 (the paper's default) or 2 (paper App. "Multi-Item
    /// Behaviours": single changes and pairs of changes, which succeed only when X′ = Δ(X, b);
    /// see [`behaviours`](super::behaviours)). With count attributes a change is ±1.
    pub behaviour_items: u8,
}

impl Default for AbstractionConfig {
    fn default() -> Self {
        Self {
            item_set: ItemSetKind::Closure,
            include_key_item: false,
            attributes: AttributeKind::Presence,
            behaviour_items: 1,
        }
    }
}

/// The ordered item set of `world`.
///
/// [`ItemSetKind::Closure`] orders it as a production plan: the spawned ground items (tools)
/// first, then, for each rule at a spawned location whose inputs are already listed (rules
/// in file order, repeated until nothing changes), its unlisted producible inputs, its
/// location and its product; then any spawned object still missing. For MEAD's 4 Steps this
/// gives Axe, Tree, Wood, Wood Plank Station, Wood Plank, Wood stairs Station, Wood stairs,
/// Wooden Door Station, Wooden Door.
pub fn item_set(world: &World, config: &AbstractionConfig) -> Vec<NameId> {
    let book = world.book();
    let mut out: Vec<NameId> = Vec::new();
    let push = |out: &mut Vec<NameId>, n: NameId| {
        if !out.contains(&n) {
            out.push(n);
        }
    };
    let mut spawned: Vec<NameId> = Vec::new();
    for s in world.spawns() {
        for &o in &s.objects {
            push(&mut spawned, o);
        }
    }
    match config.item_set {
        ItemSetKind::Closure => {
            for &o in &spawned {
                if world.kind(o) == NameKind::Item {
                    push(&mut out, o);
                }
            }
            let relevant: Vec<usize> = (0..book.rules().len())
                .filter(|&r| spawned.contains(&book.rule(r).location))
                .collect();
            let products: Vec<NameId> = relevant.iter().map(|&r| book.rule(r).creates).collect();
            let made_here = |n: NameId| products.contains(&n);
            let emit = |out: &mut Vec<NameId>, r: usize| {
                let rule = book.rule(r);
                for (n, _) in rule.inputs() {
                    if !book.producers(n).is_empty() {
                        push(out, n);
                    }
                }
                push(out, rule.location);
                push(out, rule.creates);
            };
            let mut pending = relevant;
            while !pending.is_empty() {
                let before = pending.len();
                pending.retain(|&r| {
                    let ready = book
                        .rule(r)
                        .inputs()
                        .all(|(n, _)| out.contains(&n) || !made_here(n));
                    if ready {
                        emit(&mut out, r);
                    }
                    !ready
                });
                if pending.len() == before {
                    // A cycle of rules: take the first as it is and go on.
                    emit(&mut out, pending.remove(0));
                }
            }
            for &o in &spawned {
                push(&mut out, o);
            }
        }
        ItemSetKind::AllRules => {
            for rule in book.rules() {
                for (n, _) in rule.inputs() {
                    push(&mut out, n);
                }
                push(&mut out, rule.location);
                push(&mut out, rule.creates);
            }
            for &o in &spawned {
                push(&mut out, o);
            }
        }
    }
    out.retain(|&n| n != world.key());
    if config.attributes == AttributeKind::Count {
        out.retain(|&n| world.kind(n) == NameKind::Item);
    }
    if config.include_key_item {
        out.push(world.key());
    }
    out
}

/// The identity of a name: its [`NameId`], so identities agree across worlds that share a
/// recipe book (MEAD's three tasks do).
pub const fn identity(name: NameId) -> Identity {
    Identity(name.0 as u32)
}

/// The name of an identity, if it is one.
pub fn name_of(identity: Identity) -> Option<NameId> {
    u16::try_from(identity.0).ok().map(NameId)
}

/// The attribute of `name` in `obs`: in the inventory if its count is positive,
/// else in the world if some object has its name, else absent.
pub fn attribute_of(obs: &CraftingObs, name: NameId) -> Attribute {
    if obs.count(name) > 0 {
        attr::IN_INVENTORY
    } else if obs.in_world(name) {
        attr::IN_WORLD
    } else {
        attr::ABSENT
    }
}

/// The goal of an episode: its goal items in the inventory (presence attributes).
pub fn episode_goal(obs: &CraftingObs) -> Goal {
    spawn_goal(obs.spawn(), AttributeKind::Presence)
}

/// The goal of a spawn over abstract states with `kind` attributes: every goal item held
/// with its count.
pub fn spawn_goal(spawn: &super::Spawn, kind: AttributeKind) -> Goal {
    let mut goals: Vec<Goal> = spawn
        .goals()
        .map(|(g, n)| Goal::item(Item::new(identity(g), kind.held(n))))
        .collect();
    if goals.len() == 1 {
        goals.remove(0)
    } else {
        Goal::All(goals)
    }
}

/// The crafting object map M; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct CraftingMap {
    world: Arc<World>,
    kind: AttributeKind,
    items: Vec<NameId>,
    attrs: Vec<Attribute>,
    present: Vec<bool>,
    state: AbstractState,
}

impl CraftingMap {
    /// The map of `world` with `config`'s item set.
    pub fn new(world: Arc<World>, config: &AbstractionConfig) -> Self {
        let items = item_set(&world, config);
        let n = world.num_names();
        Self {
            attrs: vec![attr::ABSENT; items.len()],
            present: vec![false; n],
            items,
            world,
            kind: config.attributes,
            state: AbstractState::default(),
        }
    }

    /// The item set, in order.
    pub fn items(&self) -> &[NameId] {
        &self.items
    }

    /// The world.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }

    /// Recomputes the attributes; rebuilds the state only when one changed.
    fn refresh(&mut self, obs: &CraftingObs, force: bool) {
        self.present.fill(false);
        for c in obs.cells() {
            if let Some(o) = c.object {
                self.present[o.name.index()] = true;
            }
        }
        let mut changed = force;
        for (a, &n) in self.attrs.iter_mut().zip(&self.items) {
            let new = if self.kind == AttributeKind::Count {
                attr::count(obs.count(n))
            } else if obs.count(n) > 0 {
                attr::IN_INVENTORY
            } else if self.present[n.index()] {
                attr::IN_WORLD
            } else {
                attr::ABSENT
            };
            changed |= new != *a;
            *a = new;
        }
        if changed {
            self.state = self
                .items
                .iter()
                .zip(&self.attrs)
                .map(|(&n, &a)| Item::new(identity(n), a))
                .collect();
        }
    }
}

impl ObjectMap<CraftingObs> for CraftingMap {
    fn attributes(&self) -> &[&'static str] {
        self.kind.names()
    }

    fn describe(&self, identity: Identity) -> String {
        match name_of(identity) {
            Some(n) if n.index() < self.world.num_names() => self.world.name(n).to_owned(),
            _ => format!("unknown crafting item {identity}"),
        }
    }

    fn reset(&mut self, obs: &CraftingObs) -> &AbstractState {
        self.refresh(obs, true);
        &self.state
    }

    fn update(&mut self, _action: usize, obs: &CraftingObs, _done: bool) -> &AbstractState {
        self.refresh(obs, false);
        &self.state
    }

    fn state(&self) -> &AbstractState {
        &self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_of_rules_still_lists_every_item_once() {
        let text = r#"
[[rule]]
name = "craft_Egg"
action = "craft"
location = "Coop"
consumes = { Chicken = 1 }
creates = { Egg = 1 }

[[rule]]
name = "craft_Chicken"
action = "craft"
location = "Nest"
consumes = { Egg = 1 }
creates = { Chicken = 1 }

[[spawn]]
goal = "Make Chicken (Chicken=1)"
objects = ["Coop", "Nest"]
"#;
        let world = World::from_toml(text).unwrap();
        let items = item_set(&world, &AbstractionConfig::default());
        let names: Vec<&str> = items.iter().map(|&n| world.name(n)).collect();
        // Neither rule is ready (each needs the other's product): the first is taken as it is.
        assert_eq!(names, ["Chicken", "Coop", "Egg", "Nest"]);
    }
}
