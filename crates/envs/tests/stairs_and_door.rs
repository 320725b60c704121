//! `crafting/stairs-and-door`, the adversarial task of MEAD's App. "Analysis of Assumptions":
//! the game (two goals at once, no wood after the first craft), its count abstraction, and
//! why single-item behaviours mislead a planner here while two-item ones do not.

use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Behaviours, Change, Env, Item, ObjectMap,
};
use mead_envs::crafting::{CraftingAbMdp, CraftingTask, attr, make_world_abmdp, map};

const K: u32 = 8;

fn abmdp(behaviour_items: u8, seed: u64) -> CraftingAbMdp {
    let task = CraftingTask::StairsAndDoor;
    let abstraction = task.abstraction(behaviour_items);
    make_world_abmdp(task.world(), task.config(), &abstraction, seed, K).unwrap()
}

/// The change "`delta` more of `name`" (0 keeps it) of the item in `state`.
fn change(state: &AbstractState, name: &str, delta: i8) -> Change {
    let world = CraftingTask::StairsAndDoor.world();
    let id = map::identity(world.lookup(name).unwrap());
    let item = *state
        .items()
        .iter()
        .find(|x| x.identity == id)
        .unwrap_or_else(|| panic!("{name} is an item of {state}"));
    let to = Attribute(item.attribute.0.checked_add_signed(delta).unwrap());
    Change::new(item, to)
}

fn count(state: &AbstractState, name: &str) -> u8 {
    change(state, name, 0).item.attribute.0
}

/// The optimal plan as (gain, loss) pairs: the loss is the ingredient a craft uses up; the
/// pure gains (the axe, the wood) are single changes.
const PLAN: [(&str, Option<&str>); 7] = [
    ("Axe", None),
    ("Wood", None),
    ("Wood", None),
    ("Wood Plank", Some("Wood")),
    ("Wood Plank", Some("Wood")),
    ("Wood stairs", Some("Wood Plank")),
    ("Wooden Door", Some("Wood Plank")),
];

/// Runs `behaviour` until it succeeds or the episode ends (options time out after k
/// unchanged steps and resume when re-selected); returns the last step.
fn run(abmdp: &mut CraftingAbMdp, behaviour: &Behaviour) -> mead_abstraction::AbstractStep {
    let before = abmdp.state().clone();
    loop {
        let step = abmdp.step(behaviour).unwrap();
        if step.success || step.done() || step.next != before {
            return step;
        }
    }
}

#[test]
fn items_are_the_inventory_items_with_their_counts_and_the_goal_needs_both() {
    let mut a = abmdp(1, 0);
    let x0 = a.reset(3).unwrap().clone();
    let world = CraftingTask::StairsAndDoor.world();
    let names: Vec<String> = x0
        .items()
        .iter()
        .map(|x| a.map().describe(x.identity))
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        ["Axe", "Wood", "Wood Plank", "Wood stairs", "Wooden Door"],
        "fonts and stations are not items"
    );
    assert!(x0.items().iter().all(|x| x.attribute == attr::count(0)));
    assert_eq!(a.map().attributes().len(), 6);
    let goal = CraftingTask::StairsAndDoor.goal();
    let id = |n: &str| map::identity(world.lookup(n).unwrap());
    let with = |stairs: u32, door: u32| {
        AbstractState::new([
            Item::new(id("Wood stairs"), attr::count(stairs)),
            Item::new(id("Wooden Door"), attr::count(door)),
        ])
    };
    assert!(goal.is_reached(&with(1, 1)));
    assert!(!goal.is_reached(&with(1, 0)) && !goal.is_reached(&with(0, 1)));
    // Single-item candidates are ±1 changes; the two-item set adds every pair of ±1 changes
    // of two items: from X₀ every item can only gain, so 5 singles and 10 pairs.
    assert_eq!(a.behaviours().candidates(&x0).len(), 5);
    let two = abmdp(2, 0);
    let all = two.behaviours().candidates(&x0);
    assert_eq!(all.len(), 15);
    assert_eq!(all.iter().filter(|b| b.is_two_item()).count(), 10);
    assert!(all.iter().all(|b| b.applies_to(&x0)));
}

#[test]
fn two_item_behaviours_predict_every_transition_of_the_optimal_plan() {
    let mut solved = 0;
    for seed in 0..200 {
        let mut a = abmdp(2, seed);
        a.reset(seed).unwrap();
        let mut reward = 0.0;
        for (i, &(gain, loss)) in PLAN.iter().enumerate() {
            let x = a.state().clone();
            let b = match loss {
                Some(loss) => Behaviour::pair(change(&x, gain, 1), change(&x, loss, -1)),
                None => Behaviour::new(change(&x, gain, 1).item, change(&x, gain, 1).to),
            };
            assert!(a.behaviours().candidates(&x).contains(&b), "{b} is offered");
            let step = run(&mut a, &b);
            reward += step.reward;
            assert!(
                step.success,
                "seed {seed} step {i}: {b} from {x} ended in {}",
                step.next
            );
            assert_eq!(Some(step.next.clone()), x.apply(&b), "seed {seed} step {i}");
        }
        assert!(
            a.is_done(),
            "seed {seed}: both products held ends the episode"
        );
        assert_eq!(reward, 5.0, "seed {seed}");
        solved += 1;
    }
    assert_eq!(solved, 200);
}

#[test]
fn with_two_item_behaviours_a_craft_that_names_only_its_product_fails() {
    let mut a = abmdp(2, 4);
    a.reset(4).unwrap();
    for name in ["Axe", "Wood"] {
        let c = change(a.state(), name, 1);
        assert!(run(&mut a, &Behaviour::new(c.item, c.to)).success, "{name}");
    }
    let x = a.state().clone();
    let c = change(&x, "Wood Plank", 1);
    let step = run(&mut a, &Behaviour::new(c.item, c.to));
    assert_eq!(count(&step.next, "Wood Plank"), 1, "the plank was crafted");
    assert!(
        !step.success,
        "but the wood changed too, which the behaviour did not name"
    );
}

#[test]
fn single_item_behaviours_mispredict_crafting_and_their_short_plan_fails() {
    for seed in 0..100 {
        let mut a = abmdp(1, seed);
        a.reset(seed).unwrap();
        // The plan a single-item model makes: it believes crafting keeps the ingredient, so
        // one wood seems enough for the plank, and one plank for the stairs and the door.
        for name in ["Axe", "Wood"] {
            let x = a.state().clone();
            let b = Behaviour::new(change(&x, name, 1).item, change(&x, name, 1).to);
            let step = run(&mut a, &b);
            assert!(
                step.success && Some(step.next) == x.apply(&b),
                "seed {seed} {name}"
            );
        }
        let x = a.state().clone();
        let plank = Behaviour::new(change(&x, "Wood Plank", 1).item, attr::count(1));
        let step = run(&mut a, &plank);
        assert!(step.success, "seed {seed}: the plank is crafted");
        assert_ne!(
            Some(step.next.clone()),
            x.apply(&plank),
            "seed {seed}: Δ(X, b) keeps the wood, the game used it up"
        );
        assert_eq!(count(&step.next, "Wood"), 0);
        let tree = CraftingTask::StairsAndDoor.world().lookup("Tree").unwrap();
        assert!(!a.env().observation().in_world(tree), "the tree closes");
        let x = a.state().clone();
        let stairs = Behaviour::new(change(&x, "Wood stairs", 1).item, attr::count(1));
        assert!(run(&mut a, &stairs).success, "seed {seed}: stairs");
        // No plank and no wood left: neither the door nor more wood can be had.
        let mut reward = 0.0;
        while !a.is_done() {
            let x = a.state().clone();
            for name in ["Wooden Door", "Wood", "Wood Plank"] {
                if a.is_done() {
                    break;
                }
                let c = change(&x, name, 1);
                let step = a.step(&Behaviour::new(c.item, c.to)).unwrap();
                reward += step.reward;
                assert!(!step.success, "seed {seed}: {name} cannot be had");
            }
        }
        assert_eq!(reward, 0.0);
    }
}
