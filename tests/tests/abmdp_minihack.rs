//! The MiniHack tasks as Ab-MDPs, end to end: registry → lite env → object map → scripted
//! behaviours. A planner that picks behaviours from the abstract state alone solves every
//! task about as often as the primitive expert, and the task's goal predicate holds on the
//! final abstract state exactly when the environment paid its reward.

use mead_abstraction::{AbstractState, Attribute, Behaviour, Goal, Item};
use mead_envs::lookup;
use mead_envs::minihack::glyphs::{AGENT, TaskObject};
use mead_envs::minihack::map::attr;

fn is_levitation_item(glyph: u32) -> bool {
    TaskObject::of(glyph as i16).is_some_and(TaskObject::levitates)
}

fn is_freeze_item(glyph: u32) -> bool {
    TaskObject::of(glyph as i16).is_some_and(TaskObject::freezes)
}

/// The next step towards holding `item` and then using it.
fn fetch_or_use(item: Item, use_it: bool) -> Option<Behaviour> {
    match item.attribute {
        attr::IN_WORLD => Some(Behaviour::new(item, attr::STANDING_ON)),
        attr::STANDING_ON => Some(Behaviour::new(item, attr::IN_INVENTORY)),
        attr::IN_INVENTORY if use_it => Some(Behaviour::new(item, attr::USED)),
        _ => None,
    }
}

/// A hand-written abstract policy: fetch and use the task objects in the task's order.
fn abstract_expert(slug: &str, x: &AbstractState) -> Behaviour {
    let agent = x
        .items()
        .iter()
        .copied()
        .find(|i| i.identity.0 == AGENT as u32)
        .expect("agent");
    // Of several copies, the one furthest along: held, then stood on, then in the world.
    let rank = |i: &Item| match i.attribute {
        attr::IN_INVENTORY => 3,
        attr::STANDING_ON => 2,
        attr::IN_WORLD => 1,
        _ => 0,
    };
    let best = |is: fn(u32) -> bool| {
        x.items()
            .iter()
            .copied()
            .filter(|i| is(i.identity.0) && rank(i) > 0)
            .max_by_key(rank)
    };
    let freeze = best(is_freeze_item);
    let lev = best(is_levitation_item);
    let plan = match slug {
        "levitate-freeze" => {
            let f = freeze.and_then(|f| fetch_or_use(f, false));
            let l = lev.and_then(|l| fetch_or_use(l, false));
            f.or(l)
                .or_else(|| {
                    (agent.attribute != attr::LEVITATING)
                        .then(|| Behaviour::new(agent, attr::LEVITATING))
                })
                .or_else(|| freeze.and_then(|f| fetch_or_use(f, true)))
        }
        _ => freeze.or(lev).and_then(|i| fetch_or_use(i, true)),
    };
    // Nothing to do (the object lies under the hero): any incompetent behaviour moves on.
    plan.unwrap_or(Behaviour::new(agent, attr::STANDING_ON))
}

fn run(slug: &str, episodes: u64, at_least: f64) {
    let spec = lookup(&format!("minihack/{slug}")).unwrap();
    let mut m = spec.build(&mead_envs::TaskOptions::new(7, 8)).unwrap();
    let (mut successes, mut frames) = (0u32, 0u64);
    for seed in 0..episodes {
        let mut x = m.reset(seed).unwrap().clone();
        let mut reward;
        let mut abstract_steps = 0;
        loop {
            let b = abstract_expert(slug, &x);
            assert!(
                m.candidates().contains(&b),
                "{slug}: {b} is not a candidate of {x}"
            );
            let out = m.step(&b).unwrap();
            frames += u64::from(out.frames);
            abstract_steps += 1;
            reward = out.reward;
            let done = out.done();
            x = out.next;
            if done {
                break;
            }
        }
        let success = reward > 0.5;
        successes += u32::from(success);
        assert_eq!(
            spec.goal.is_reached(&x),
            success,
            "{slug} seed {seed}: goal {:?} on {x} after {abstract_steps} abstract steps, final reward {reward}",
            spec.goal
        );
    }
    assert_eq!(m.frames(), frames, "every primitive step counts as a frame");
    let rate = f64::from(successes) / episodes as f64;
    println!("{slug}: abstract expert success {rate:.3} over {episodes} episodes");
    assert!(
        rate >= at_least,
        "{slug}: abstract expert success {rate} < {at_least}"
    );
}

#[test]
fn levitate_tasks_are_solved_through_the_abstraction() {
    for slug in ["levitate-boots", "levitate-potion", "levitate-ring"] {
        run(slug, 300, 0.97);
    }
}

#[test]
fn freeze_tasks_are_solved_through_the_abstraction() {
    // The expert's ceiling is about 0.93 (the bolt can kill the hero).
    for slug in ["freeze-horn", "freeze-wand", "freeze-random"] {
        run(slug, 400, 0.85);
    }
}

#[test]
fn custom_tasks_are_solved_through_the_abstraction() {
    run("sandbox", 400, 0.85);
    run("levitate-freeze", 400, 0.80);
}

#[test]
fn goals_name_the_paper_attributes() {
    let lev = Goal::item(Item::new(
        mead_abstraction::Identity(AGENT as u32),
        attr::LEVITATING,
    ));
    assert_eq!(lookup("minihack/levitate-potion").unwrap().goal, lev);
    assert_eq!(
        lookup("minihack/freeze-wand").unwrap().goal,
        Goal::any_with(Attribute(4))
    );
}
