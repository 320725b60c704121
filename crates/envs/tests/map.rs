//! The object map M on whole episodes (`docs/minihack-game.md`, "The object map").

use mead_abstraction::{AbstractState, Env, Item, ObjectMap};
use mead_envs::minihack::expert::{DirRule, Expert};
use mead_envs::minihack::glyphs::{AGENT, STAIRS_UP};
use mead_envs::minihack::map::attr;
use mead_envs::minihack::{LiteEnv, MiniHackMap, Task};

/// The items whose attribute changed from `a` to `b`, as (identity, new attribute).
fn changes(a: &AbstractState, b: &AbstractState) -> Vec<(u32, u8)> {
    b.distinct()
        .filter(|i| b.count(*i) > a.count(*i))
        .map(|i: Item| (i.identity.0, i.attribute.0))
        .collect()
}

/// The real game's example (`docs/minihack-game.md`, "The object map"), on the lite port:
/// the LevitateFreeze expert's episode passes through stairs in_world, freeze object
/// standing_on then in_inventory, levitation object standing_on then in_inventory, agent
/// levitating, freeze object used.
#[test]
fn the_levitate_freeze_expert_episode_has_the_papers_seven_changes() {
    let task = Task::LevitateFreeze;
    let mut env = LiteEnv::new(task);
    let mut checked = 0;
    for seed in 0..200 {
        let mut map = MiniHackMap::new(task);
        let mut expert = Expert::new(task, DirRule::Best, seed);
        let (obs, _) = env.reset(seed).unwrap();
        if !expert.reset(obs) {
            continue;
        }
        let mut x = map.reset(obs).clone();
        let freeze = x
            .items()
            .iter()
            .find(|i| {
                i.identity.0 != AGENT as u32
                    && (i.identity.0 == 2131 || (2289..=2315).contains(&i.identity.0))
            })
            .map(|i| i.identity.0);
        let mut seq = Vec::new();
        let mut reward;
        loop {
            let action = expert.act(env.observation());
            let step = env.step(action).unwrap();
            reward = step.reward;
            let done = step.done();
            let next = map.update(action, step.obs, done).clone();
            seq.extend(changes(&x, &next));
            x = next;
            if done {
                break;
            }
        }
        if reward < 0.5 || seq.first() != Some(&(STAIRS_UP as u32, attr::IN_WORLD.0)) {
            continue; // a death, or the path never left the stairs' square first
        }
        let Some(freeze) = freeze else { continue };
        let used: Vec<_> = seq.iter().filter(|c| c.1 == attr::USED.0).collect();
        assert_eq!(used, [&(freeze, attr::USED.0)], "seed {seed}: {seq:?}");
        assert!(
            seq.contains(&(freeze, attr::STANDING_ON.0)),
            "seed {seed}: {seq:?}"
        );
        assert!(
            seq.contains(&(freeze, attr::IN_INVENTORY.0)),
            "seed {seed}: {seq:?}"
        );
        assert!(
            seq.contains(&(AGENT as u32, attr::LEVITATING.0)),
            "seed {seed}: {seq:?}"
        );
        let lev_changes: Vec<_> = seq
            .iter()
            .filter(|c| c.0 != freeze && c.0 != AGENT as u32 && c.0 != STAIRS_UP as u32)
            .collect();
        assert!(
            lev_changes.iter().any(|c| c.1 == attr::IN_INVENTORY.0),
            "seed {seed}: {seq:?}"
        );
        checked += 1;
    }
    assert!(checked > 100, "{checked} episodes checked");
}

/// The agent is item 329, and a thrown flint stone becomes a new item in the world.
#[test]
fn a_thrown_flint_stone_becomes_a_new_item_in_the_world() {
    let task = Task::FreezeWand;
    let mut env = LiteEnv::new(task);
    let fire = task.action_of_key(b'f').unwrap();
    let north = task.action_of_key(b'k').unwrap();
    let flint = Item::new(mead_abstraction::Identity(2351), attr::IN_WORLD);
    let mut tried = 0;
    for seed in 0..50 {
        let mut map = MiniHackMap::new(task);
        let (obs, _) = env.reset(seed).unwrap();
        if obs.hero().1 == task.room().y0 {
            continue; // a stone thrown north from the top row lands under the hero
        }
        let mut x = map.reset(obs).clone();
        assert!(x.contains(Item::new(
            mead_abstraction::Identity(AGENT as u32),
            attr::IN_WORLD
        )));
        assert!(!x.contains(flint));
        for action in [fire, north] {
            let step = env.step(action).unwrap();
            let done = step.done();
            x = map.update(action, step.obs, done).clone();
        }
        assert!(x.contains(flint), "seed {seed}: {x}");
        tried += 1;
    }
    assert!(tried > 30);
}

/// The abstract expert of the skill tasks (walk onto the object, pick it up, use it) does as
/// well through the Ab-MDP as the scripted low-level experts do (their rates are in
/// `docs/minihack-game.md`, "Experts"); the Sandbox and LevitateFreeze have none.
#[test]
fn the_abstract_expert_solves_the_skill_tasks_through_the_ab_mdp() {
    use mead_abstraction::AbstractEnv;
    for (id, floor) in [
        ("minihack/freeze-horn", 0.8),
        ("minihack/freeze-wand", 0.8),
        // An object under the start square is unknown until the hero steps off it, and the
        // expert has nothing to do (the data collector then takes a random behaviour).
        ("minihack/levitate-potion", 0.9),
        ("minihack/levitate-boots", 0.9),
    ] {
        let task = mead_envs::lookup(id).unwrap();
        let mut env = task.build(&mead_envs::TaskOptions::new(3, 8)).unwrap();
        let expert = env.expert().expect("a skill task has an abstract expert");
        let episodes = 200;
        let mut solved = 0;
        for seed in 0..episodes {
            let mut state = env.reset(seed).unwrap().clone();
            while let Some(b) = expert(&state) {
                let out = env.step(&b).unwrap();
                if out.done() {
                    solved += usize::from(out.reward > 0.5);
                    break;
                }
                state = out.next;
            }
        }
        let rate = solved as f64 / episodes as f64;
        assert!(rate >= floor, "{id}: the abstract expert solved {rate}");
    }
    for id in ["minihack/sandbox", "minihack/levitate-freeze"] {
        let task = mead_envs::lookup(id).unwrap();
        let env = task.build(&mead_envs::TaskOptions::new(3, 8)).unwrap();
        assert!(env.expert().is_none(), "{id}");
    }
}
