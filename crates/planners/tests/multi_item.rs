//! The paper's App. "Analysis of Assumptions" on abstract dynamics alone: with the true
//! success probabilities, Dijkstra over single-item behaviours plans through states in which
//! crafting kept its ingredient and cannot reach "stairs and door", while two-item behaviours
//! that succeed only when X′ = Δ(X, b) plan the six steps (mine twice, two planks, stairs,
//! door) and reach it. Counts are the attributes; no wood once crafting has started.

use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Change, Goal, Identity, Item, SuccessModel,
    single_item_behaviours_with, up_to_two_changes_with,
};
use mead_planners::{DijkstraConfig, plan_to_goal};

const WOOD: Identity = Identity(1);
const PLANK: Identity = Identity(2);
const STAIRS: Identity = Identity(3);
const DOOR: Identity = Identity(4);
const MAX: u8 = 3;

fn count(x: &AbstractState, id: Identity) -> u8 {
    x.items()
        .iter()
        .find(|i| i.identity == id)
        .unwrap()
        .attribute
        .0
}

fn state(wood: u8, plank: u8, stairs: u8, door: u8) -> AbstractState {
    AbstractState::new([
        Item::new(WOOD, Attribute(wood)),
        Item::new(PLANK, Attribute(plank)),
        Item::new(STAIRS, Attribute(stairs)),
        Item::new(DOOR, Attribute(door)),
    ])
}

/// The true next state when b's policy runs: the policy of its gain (else of its loss), as
/// the crafting behaviours do. Mining needs that nothing was crafted yet.
fn step(x: &AbstractState, b: &Behaviour) -> AbstractState {
    let (w, p, s, d) = (
        count(x, WOOD),
        count(x, PLANK),
        count(x, STAIRS),
        count(x, DOOR),
    );
    let driver = b
        .changes()
        .find(|c| c.to > c.item.attribute)
        .or_else(|| b.changes().find(|c| c.to < c.item.attribute))
        .unwrap();
    let gain = driver.to > driver.item.attribute;
    match (driver.item.identity, gain) {
        (WOOD, true) if p + s + d == 0 && w < MAX => state(w + 1, p, s, d),
        (PLANK, true) | (WOOD, false) if w > 0 && p < MAX => state(w - 1, p + 1, s, d),
        (STAIRS, true) | (PLANK, false) if p > 0 && s < MAX => state(w, p - 1, s + 1, d),
        (DOOR, true) if p > 0 && d < MAX => state(w, p - 1, s, d + 1),
        _ => x.clone(),
    }
}

/// The true success probability (0.99 or 0.01) under the paper's test or the exact one.
struct Truth {
    exact: bool,
}

impl SuccessModel for Truth {
    fn success_probs(&self, x: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        out.extend(bs.iter().map(|b| {
            let next = step(x, b);
            let ok = if self.exact {
                b.happened_exactly(x, &next)
            } else {
                b.succeeded(x, &next)
            };
            if ok { 0.99 } else { 0.01 }
        }));
    }
}

fn plus_minus_one(item: Item) -> Vec<Attribute> {
    let a = item.attribute.0;
    let mut out = Vec::new();
    if a > 0 {
        out.push(Attribute(a - 1));
    }
    if a < MAX {
        out.push(Attribute(a + 1));
    }
    out
}

fn single(x: &AbstractState) -> Vec<Behaviour> {
    single_item_behaviours_with(x, plus_minus_one)
}

fn up_to_two(x: &AbstractState) -> Vec<Behaviour> {
    up_to_two_changes_with(x, plus_minus_one)
}

fn goal() -> Goal {
    Goal::All(vec![
        Goal::item(Item::new(STAIRS, Attribute(1))),
        Goal::item(Item::new(DOOR, Attribute(1))),
    ])
}

/// Plans from the real state, executes the first behaviour in the true dynamics, replans;
/// returns whether the goal was reached and the first plan.
fn replan_until_done(
    model: &Truth,
    candidates: fn(&AbstractState) -> Vec<Behaviour>,
) -> (bool, Vec<Behaviour>) {
    let config = DijkstraConfig {
        min_prob: 0.5,
        ..DijkstraConfig::default()
    };
    let mut x = state(0, 0, 0, 0);
    let first = plan_to_goal(model, &candidates, &x, &goal(), &config)
        .expect("a plan from the start")
        .behaviours;
    for _ in 0..20 {
        if goal().is_reached(&x) {
            return (true, first);
        }
        let Some(plan) = plan_to_goal(model, &candidates, &x, &goal(), &config) else {
            return (false, first);
        };
        x = step(&x, &plan.behaviours[0]);
    }
    (goal().is_reached(&x), first)
}

#[test]
fn single_item_plans_mine_one_wood_and_fail() {
    let (reached, first) = replan_until_done(&Truth { exact: false }, single);
    assert_eq!(first.len(), 4, "wood, plank, stairs, door: {first:?}");
    assert!(
        !reached,
        "after the stairs there is neither plank nor wood for the door"
    );
}

#[test]
fn two_item_plans_mine_two_wood_and_succeed() {
    let (reached, first) = replan_until_done(&Truth { exact: true }, up_to_two);
    assert_eq!(first.len(), 6, "{first:?}");
    let wood = |n| Item::new(WOOD, Attribute(n));
    let plank = |n| Item::new(PLANK, Attribute(n));
    assert_eq!(first[0], Behaviour::new(wood(0), Attribute(1)));
    assert_eq!(first[1], Behaviour::new(wood(1), Attribute(2)));
    assert_eq!(
        first[2],
        Behaviour::pair(
            Change::new(plank(0), Attribute(1)),
            Change::new(wood(2), Attribute(1))
        )
    );
    assert!(reached);
}
