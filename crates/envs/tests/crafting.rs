//! The 2D crafting port against the original game as `docs/crafting.md` describes it: the
//! rule engine ("The game" to "A step"), the recipe-file validation, spawn statistics
//! ("Episode generation"), determinism, the abstraction, the scripted behaviours, and the
//! numbers measured on the original ("Measured on the original").

use std::sync::Arc;

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Behaviours, Env, EnvError, GloveVectors, Item, ObjectMap,
};
use mead_envs::crafting::obs::{
    AYH_DIM, CH_AGENT, CH_CLOSED, CH_DOOR, CH_KEY, CH_SWITCH, ONE_HOT_CHANNELS, embed_phrase,
};
use mead_envs::crafting::{
    AbstractionConfig, Action, CraftingBehaviours, CraftingConfig, CraftingEnv, CraftingMap,
    CraftingObs, CraftingTask, Gate, HashedWords, ItemSetKind, ObjectKind, ObsEncoder, Pos,
    RecipeBook, RecipeError, Scenario, ScenarioError, SymbolicEncoder, Wall, World, attr, item_set,
    make_abmdp, make_world_abmdp, map, rollout,
};

// ---------------------------------------------------------------------------------------------
// Helpers

/// A horizontal wall at y = 2 with the door at (2, 2); the agent's side is y < 2.
const WALL: Wall = Wall {
    vertical: false,
    line: 2,
    opening: 2,
    side: -1,
};

fn scenario(gate: Gate, gate_pos: (u8, u8), agent: (u8, u8)) -> Scenario {
    Scenario {
        spawn: 0,
        wall: WALL,
        gate,
        gate_pos: Pos::new(gate_pos.0, gate_pos.1),
        agent: Pos::new(agent.0, agent.1),
        objects: Vec::new(),
        inventory: Vec::new(),
    }
}

fn with(mut s: Scenario, objects: &[(&str, (u8, u8))], inventory: &[(&str, u32)]) -> Scenario {
    s.objects = objects
        .iter()
        .map(|&(n, (x, y))| (n.to_owned(), Pos::new(x, y)))
        .collect();
    s.inventory = inventory.iter().map(|&(n, c)| (n.to_owned(), c)).collect();
    s
}

fn env_at(task: CraftingTask, s: &Scenario) -> CraftingEnv {
    let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
    env.reset_to(s).expect("a valid scenario");
    env
}

fn entry(env: &CraftingEnv, name: &str) -> Option<u32> {
    let obs = env.observation();
    obs.entry(obs.world().lookup(name).expect("a known name"))
}

fn act(env: &mut CraftingEnv, a: Action) -> (f64, bool, bool) {
    let s = env.step(a.index()).expect("a running episode");
    (s.reward, s.terminated, s.truncated)
}

/// Three standard errors of the difference between our proportion and one measured on the
/// original.
fn proportion_tolerance(p: f64, n_ours: f64, n_theirs: f64) -> f64 {
    3.0 * (p * (1.0 - p) * (1.0 / n_ours + 1.0 / n_theirs)).sqrt()
}

// ---------------------------------------------------------------------------------------------
// Spawns (docs/crafting.md, "Episode generation")

#[test]
fn every_reset_has_one_wall_line_a_closed_door_and_the_gate_beside_the_agent() {
    for task in CraftingTask::ALL {
        let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
        let mut agent_on_named = 0;
        for seed in 0..2000 {
            let (obs, _) = env.reset(seed).unwrap();
            let wall = obs.wall();
            assert!((1..=3).contains(&wall.line), "{wall:?}");
            let blocks: Vec<Pos> = (0..25)
                .map(Pos::from_index)
                .filter(|&p| obs.cell(p).block)
                .collect();
            let doors: Vec<Pos> = (0..25)
                .map(Pos::from_index)
                .filter(|&p| obs.cell(p).door)
                .collect();
            assert_eq!(blocks.len(), 4);
            assert_eq!(doors, [wall.door()]);
            let line = |p: Pos| if wall.vertical { p.x } else { p.y };
            assert!(blocks.iter().chain(&doors).all(|&p| line(p) == wall.line));
            assert!(!obs.door_open());
            assert!(wall.on_agent_side(obs.agent()));
            let gate: Vec<Pos> = (0..25)
                .map(Pos::from_index)
                .filter(|&p| {
                    obs.cell(p).switch
                        || obs
                            .cell(p)
                            .object
                            .is_some_and(|o| o.kind == ObjectKind::Key)
                })
                .collect();
            assert_eq!(gate.len(), 1);
            assert!(wall.on_agent_side(gate[0]));
            // Every spawned object is on the map (no two shared a cell and overwrote each other).
            let named = obs.cells().iter().filter(|c| c.object.is_some()).count();
            let expected = obs.spawn().objects.len() + usize::from(obs.gate() == Gate::Key);
            assert_eq!(named, expected);
            for corner in [(0, 0), (0, 4), (4, 0), (4, 4)] {
                assert!(obs.cell(Pos::new(corner.0, corner.1)).corner);
            }
            if obs.cell(obs.agent()).object.is_some() {
                agent_on_named += 1;
            }
        }
        assert!(
            agent_on_named > 100,
            "a named object may share the agent's cell"
        );
    }
}

/// P(some object behind the door) and P(the agent starts on an object or the switch), exactly:
/// the agent's side has 5, 10 or 15 cells (1/3 each), the gate takes one of them, and k objects
/// go to distinct cells among the 19 left free.
fn exact_layout_probabilities(k: u32) -> (f64, f64) {
    fn choose(n: u32, k: u32) -> f64 {
        if k > n {
            return 0.0;
        }
        (0..k)
            .map(|i| f64::from(n - i) / f64::from(i + 1))
            .product()
    }
    let sides = [5u32, 10, 15];
    let door = sides
        .iter()
        .map(|&a| 1.0 - choose(a - 1, k) / choose(19, k))
        .sum::<f64>()
        / 3.0;
    let on_gate = sides.iter().map(|&a| 1.0 / f64::from(a)).sum::<f64>() / 3.0;
    (door, on_gate + (1.0 - on_gate) * f64::from(k) / 19.0)
}

#[test]
fn spawn_statistics_match_the_exact_distribution_and_the_measured_original() {
    // Measured on the original (4000 resets; docs/crafting.md, "Measured on the original"):
    // door needed 75% / 84% / 90%, agent on an object 21% / 26% / 31%.
    let measured = [(0.75, 0.21), (0.84, 0.26), (0.90, 0.31)];
    let n = 20_000u64;
    for (task, (door_original, on_original)) in CraftingTask::ALL.into_iter().zip(measured) {
        let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
        let (mut door, mut on, mut vertical, mut switch, mut lines) = (0, 0, 0, 0, [0u32; 3]);
        for seed in 0..n {
            let (obs, _) = env.reset(seed).unwrap();
            let wall = obs.wall();
            let behind = obs.cells().iter().enumerate().any(|(i, c)| {
                c.object.is_some_and(|o| o.kind != ObjectKind::Key)
                    && wall.on_far_side(Pos::from_index(i))
            });
            let here = obs.cell(obs.agent());
            door += u32::from(behind);
            on += u32::from(here.object.is_some() || here.switch);
            vertical += u32::from(wall.vertical);
            switch += u32::from(obs.gate() == Gate::Switch);
            lines[usize::from(wall.line - 1)] += 1;
        }
        let k = task.world().spawn(0).objects.len() as u32;
        let (door_exact, on_exact) = exact_layout_probabilities(k);
        let frac = |c: u32| f64::from(c) / n as f64;
        let sd = |p: f64| 4.0 * (p * (1.0 - p) / n as f64).sqrt();
        for (what, got, exact, original) in [
            ("door needed", frac(door), door_exact, door_original),
            ("agent on an object", frac(on), on_exact, on_original),
        ] {
            assert!(
                (got - exact).abs() < sd(exact),
                "{task:?} {what}: {got:.4} vs exact {exact:.4}"
            );
            assert!(
                (got - original).abs() < proportion_tolerance(original, n as f64, 4000.0) + 0.005,
                "{task:?} {what}: {got:.4} vs the original's {original}"
            );
        }
        for (what, got, p) in [
            ("vertical wall", frac(vertical), 0.5),
            ("switch gate", frac(switch), 0.5),
            ("line 1", frac(lines[0]), 1.0 / 3.0),
            ("line 3", frac(lines[2]), 1.0 / 3.0),
        ] {
            assert!((got - p).abs() < sd(p), "{task:?} {what}: {got:.4}");
        }
    }
}

#[test]
fn four_steps_draws_each_goal_half_the_time_and_places_only_its_station() {
    let mut env = CraftingEnv::new(CraftingTask::FourSteps.world(), CraftingConfig::default());
    let world = Arc::clone(env.world());
    let stairs = world.lookup("Wood stairs Station").unwrap();
    let door = world.lookup("Wooden Door Station").unwrap();
    let mut stairs_goal = 0;
    for seed in 0..4000 {
        let (obs, _) = env.reset(seed).unwrap();
        let goal = world.name(obs.goal());
        let (mine, other) = if goal == "Wood stairs" {
            stairs_goal += 1;
            (stairs, door)
        } else {
            assert_eq!(goal, "Wooden Door");
            (door, stairs)
        };
        assert!(obs.in_world(mine) && !obs.in_world(other));
    }
    assert!((stairs_goal as f64 / 4000.0 - 0.5).abs() < 4.0 * (0.25f64 / 4000.0).sqrt());
}

// ---------------------------------------------------------------------------------------------
// The rule engine (docs/crafting.md, "The game" to "A step")

#[test]
fn mining_needs_the_tool_keeps_it_and_stops_at_five() {
    let s = scenario(Gate::Switch, (0, 0), (1, 0));
    let mut env = env_at(
        CraftingTask::ThreeSteps,
        &with(s.clone(), &[("Gold Ore Vein", (1, 0))], &[]),
    );
    act(&mut env, Action::Mine);
    assert_eq!(entry(&env, "Gold Ore"), None, "no Pickaxe, no ore");
    let mut env = env_at(
        CraftingTask::ThreeSteps,
        &with(s, &[("Gold Ore Vein", (1, 0))], &[("Pickaxe", 1)]),
    );
    let counts: Vec<u32> = (0..7)
        .map(|_| {
            act(&mut env, Action::Mine);
            entry(&env, "Gold Ore").unwrap()
        })
        .collect();
    assert_eq!(counts, [1, 2, 3, 4, 5, 5, 5]);
    assert_eq!(entry(&env, "Pickaxe"), Some(1), "tools are never consumed");
    let vein = env.world().lookup("Gold Ore Vein").unwrap();
    assert!(env.observation().in_world(vein), "fonts are infinite");
}

#[test]
fn a_crafted_pickaxe_is_not_a_pickaxe() {
    let s = with(
        scenario(Gate::Switch, (0, 0), (1, 0)),
        &[("Gold Ore Vein", (1, 0))],
        &[("Stone Pickaxe", 1)],
    );
    let mut env = env_at(CraftingTask::ThreeSteps, &s);
    act(&mut env, Action::Mine);
    assert_eq!(entry(&env, "Gold Ore"), None);
}

#[test]
fn crafting_consumes_the_ingredient_and_the_exact_goal_count_finishes() {
    let s = scenario(Gate::Switch, (0, 0), (1, 0));
    let station = [("Diamond Boots Station", (1, 0))];
    let mut env = env_at(
        CraftingTask::ThreeSteps,
        &with(s.clone(), &station, &[("Diamond", 5)]),
    );
    let (reward, terminated, truncated) = act(&mut env, Action::Craft);
    assert_eq!((reward, terminated, truncated), (5.0, true, false));
    assert_eq!(entry(&env, "Diamond"), Some(4));
    assert_eq!(entry(&env, "Diamond Boots"), Some(1));
    assert!(matches!(
        env.step(Action::Up.index()),
        Err(EnvError::EpisodeFinished { steps: 1 })
    ));
    // In a world whose goal is Gold Ore, crafting with one Diamond leaves a zero entry.
    let mut env = env_at(
        CraftingTask::TwoSteps,
        &with(s.clone(), &station, &[("Diamond", 1)]),
    );
    let (reward, terminated, _) = act(&mut env, Action::Craft);
    assert_eq!((reward, terminated), (0.0, false));
    assert_eq!(entry(&env, "Diamond"), Some(0), "the zero entry stays");
    assert_eq!(entry(&env, "Diamond Boots"), Some(1));
    act(&mut env, Action::Craft);
    assert_eq!(
        entry(&env, "Diamond Boots"),
        Some(1),
        "no Diamond, no craft"
    );
    let names: Vec<&str> = env
        .observation()
        .inventory()
        .map(|(n, _)| env.world().name(n))
        .collect();
    assert_eq!(names, ["Diamond", "Diamond Boots"]);
    // Overshooting the goal count never finishes: Boots 1 -> 2 is not "Boots = 1".
    let mut env = env_at(
        CraftingTask::ThreeSteps,
        &with(s, &station, &[("Diamond", 2), ("Diamond Boots", 1)]),
    );
    let (_, terminated, _) = act(&mut env, Action::Craft);
    assert!(!terminated);
    assert_eq!(entry(&env, "Diamond Boots"), Some(2));
}

#[test]
fn the_inventory_caps_are_reproduced() {
    let s = scenario(Gate::Switch, (0, 0), (1, 0));
    let vein = [("Gold Ore Vein", (1, 0))];
    let station = [("Diamond Boots Station", (1, 0))];
    let t = CraftingTask::ThreeSteps;
    // Mining does nothing while some entry equals 5 ...
    let mut env = env_at(t, &with(s.clone(), &vein, &[("Pickaxe", 1), ("Coal", 5)]));
    act(&mut env, Action::Mine);
    assert_eq!(entry(&env, "Gold Ore"), None);
    // ... but does at 6 (the test is "== 5", not ">= 5").
    let mut env = env_at(t, &with(s.clone(), &vein, &[("Pickaxe", 1), ("Coal", 6)]));
    act(&mut env, Action::Mine);
    assert_eq!(entry(&env, "Gold Ore"), Some(1));
    // Mining and crafting do nothing while the total equals 10.
    let ten = [("Pickaxe", 1), ("Coal", 4), ("Iron Ore", 4), ("Diamond", 1)];
    let mut env = env_at(t, &with(s.clone(), &vein, &ten));
    act(&mut env, Action::Mine);
    assert_eq!(entry(&env, "Gold Ore"), None);
    let mut env = env_at(t, &with(s.clone(), &station, &ten));
    act(&mut env, Action::Craft);
    assert_eq!(entry(&env, "Diamond Boots"), None);
    // A created item at 5 or more does not grow, though the ingredient is still used up.
    let mut env = env_at(
        CraftingTask::TwoSteps,
        &with(s.clone(), &station, &[("Diamond", 1), ("Diamond Boots", 6)]),
    );
    act(&mut env, Action::Craft);
    assert_eq!(entry(&env, "Diamond"), Some(0));
    assert_eq!(entry(&env, "Diamond Boots"), Some(6));
    // Grabbing has no cap.
    let mut env = env_at(t, &with(s, &[("Pickaxe", (1, 0))], &[("Pickaxe", 9)]));
    act(&mut env, Action::Grab);
    assert_eq!(entry(&env, "Pickaxe"), Some(10));
    let pickaxe = env.world().lookup("Pickaxe").unwrap();
    assert!(!env.observation().in_world(pickaxe));
}

#[test]
fn grab_takes_ground_items_only_and_stepping_on_things_does_nothing() {
    let s = with(
        scenario(Gate::Key, (0, 1), (0, 0)),
        &[("Pickaxe", (1, 0)), ("Gold Ore Vein", (2, 0))],
        &[],
    );
    let mut env = env_at(CraftingTask::ThreeSteps, &s);
    act(&mut env, Action::Right); // onto the Pickaxe
    assert_eq!(entry(&env, "Pickaxe"), None);
    act(&mut env, Action::Right); // onto the vein
    act(&mut env, Action::Grab); // a font: no grab rule, nothing happens
    assert_eq!(env.observation().inventory().count(), 0);
    act(&mut env, Action::Left);
    act(&mut env, Action::Grab);
    assert_eq!(entry(&env, "Pickaxe"), Some(1));
    act(&mut env, Action::Left);
    act(&mut env, Action::Up); // onto the key
    act(&mut env, Action::Grab);
    assert_eq!(entry(&env, "key"), Some(1));
}

#[test]
fn moves_are_blocked_by_the_map_edge_blocks_and_the_closed_door() {
    let mut env = env_at(
        CraftingTask::TwoSteps,
        &scenario(Gate::Switch, (0, 0), (0, 1)),
    );
    act(&mut env, Action::Left);
    assert_eq!(env.observation().agent(), Pos::new(0, 1), "off the map");
    act(&mut env, Action::Up);
    assert_eq!(
        env.observation().agent(),
        Pos::new(0, 1),
        "a Block at (0, 2)"
    );
    act(&mut env, Action::Right);
    act(&mut env, Action::Right);
    assert_eq!(env.observation().agent(), Pos::new(2, 1));
    act(&mut env, Action::Up);
    assert_eq!(env.observation().agent(), Pos::new(2, 1), "the closed door");
    act(&mut env, Action::Down);
    assert_eq!(env.observation().agent(), Pos::new(2, 0), "down is y - 1");
}

#[test]
fn the_switch_opens_and_recloses_the_door() {
    let mut env = env_at(
        CraftingTask::TwoSteps,
        &scenario(Gate::Switch, (2, 1), (1, 1)),
    );
    act(&mut env, Action::Toggle);
    assert!(
        !env.observation().door_open(),
        "toggling off the switch does nothing"
    );
    act(&mut env, Action::Right);
    act(&mut env, Action::Toggle);
    assert!(env.observation().door_open());
    assert_eq!(env.observation().switch_state(), 1);
    act(&mut env, Action::Up);
    assert_eq!(
        env.observation().agent(),
        Pos::new(2, 2),
        "on the open door"
    );
    act(&mut env, Action::Down);
    act(&mut env, Action::Toggle);
    assert!(!env.observation().door_open(), "toggling again closes it");
}

#[test]
fn the_key_opens_the_door_for_good_from_a_4_adjacent_cell() {
    // Adjacent without the key: stays closed.
    let mut env = env_at(CraftingTask::TwoSteps, &scenario(Gate::Key, (0, 0), (2, 1)));
    act(&mut env, Action::Toggle);
    assert!(!env.observation().door_open());
    // Diagonal with the key: stays closed; 4-adjacent: opens, and toggling again keeps it open.
    let s = with(scenario(Gate::Key, (0, 0), (1, 1)), &[], &[("key", 1)]);
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    act(&mut env, Action::Toggle);
    assert!(!env.observation().door_open(), "diagonals don't count");
    act(&mut env, Action::Right);
    act(&mut env, Action::Toggle);
    assert!(env.observation().door_open());
    act(&mut env, Action::Toggle);
    act(&mut env, Action::Left);
    assert!(
        env.observation().door_open(),
        "a key opens the door for good"
    );
    // Even a zero key entry is "a key of the inventory", as in the original.
    let s = with(scenario(Gate::Key, (0, 0), (2, 1)), &[], &[("key", 0)]);
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    act(&mut env, Action::Toggle);
    assert!(env.observation().door_open());
}

#[test]
fn episodes_are_truncated_after_100_steps() {
    let mut env = env_at(
        CraftingTask::TwoSteps,
        &scenario(Gate::Switch, (0, 0), (1, 0)),
    );
    for i in 1..=100 {
        let (reward, terminated, truncated) = act(&mut env, Action::Down);
        assert_eq!(reward, 0.0);
        assert!(!terminated);
        assert_eq!(truncated, i == 100, "step {i}");
    }
    assert!(matches!(
        env.step(0),
        Err(EnvError::EpisodeFinished { steps: 100 })
    ));
}

#[test]
fn bad_calls_are_typed_errors() {
    let mut env = CraftingEnv::new(CraftingTask::TwoSteps.world(), CraftingConfig::default());
    assert!(matches!(env.step(0), Err(EnvError::NotReset)));
    env.reset(3).unwrap();
    let err = env.step(8).unwrap_err();
    assert!(matches!(
        err,
        EnvError::ActionOutOfRange {
            action: 8,
            num_actions: 8
        }
    ));
    assert!(err.to_string().contains("0..8"), "{err}");
    assert_eq!(env.steps(), 0, "a refused action takes no step");
    assert!(env.step(7).is_ok());
    assert!(env.step(usize::MAX).is_err());
}

/// A test of which error a case gives.
type IsError = fn(&ScenarioError) -> bool;

#[test]
fn bad_scenarios_are_typed_errors() {
    let world = CraftingTask::TwoSteps.world();
    let mut env = CraftingEnv::new(world, CraftingConfig::default());
    let base = scenario(Gate::Switch, (0, 0), (1, 0));
    let cases: Vec<(Scenario, IsError)> = vec![
        (
            Scenario {
                spawn: 1,
                ..base.clone()
            },
            |e| {
                matches!(
                    e,
                    ScenarioError::NoSuchSpawn {
                        spawn: 1,
                        spawns: 1
                    }
                )
            },
        ),
        (
            Scenario {
                wall: Wall { line: 4, ..WALL },
                ..base.clone()
            },
            |e| matches!(e, ScenarioError::BadWall { .. }),
        ),
        (
            Scenario {
                agent: Pos::new(5, 0),
                ..base.clone()
            },
            |e| matches!(e, ScenarioError::OffMap { .. }),
        ),
        (with(base.clone(), &[("Pickaxe", (3, 2))], &[]), |e| {
            matches!(e, ScenarioError::OnWall { .. })
        }),
        (with(base.clone(), &[("Pickaxe", (0, 0))], &[]), |e| {
            matches!(e, ScenarioError::Occupied { .. })
        }),
        (with(base.clone(), &[("Unicorn", (1, 1))], &[]), |e| {
            matches!(e, ScenarioError::BadName { .. })
        }),
        (with(base.clone(), &[], &[("Tree", 1)]), |e| {
            matches!(e, ScenarioError::BadName { .. })
        }),
    ];
    for (s, ok) in cases {
        let err = env.reset_to(&s).unwrap_err();
        assert!(ok(&err), "{err}");
    }
}

// ---------------------------------------------------------------------------------------------
// Recipe and world files

const GOLD_RULE: &str = r#"
[[rule]]
name = "mine_Gold Ore"
action = "mine"
location = "Gold Ore Vein"
requires = { Pickaxe = 1 }
creates = { "Gold Ore" = 1 }
"#;

const SPAWN: &str = r#"
[[spawn]]
goal = "Make Gold Ore (Gold Ore=1)"
count = 1
objects = ["Gold Ore Vein", "Pickaxe"]
"#;

/// The error of a recipe file made of the gold rule followed by `second`.
fn second_rule_error(second: &str) -> RecipeError {
    RecipeBook::from_toml(&format!("{GOLD_RULE}\n[[rule]]\n{second}"))
        .expect_err("the second rule is bad")
}

#[test]
fn bad_rules_name_the_rule_and_the_field() {
    let cases: [(&str, &str, &str); 12] = [
        (
            "name = \"craft_X\"\nlocation = \"X Station\"\ncreates = { X = 1 }",
            "action",
            "missing",
        ),
        (
            "name = \"craft_X\"\naction = \"smelt\"\nlocation = \"X Station\"\ncreates = { X = 1 }",
            "action",
            "unknown action \"smelt\"",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"X Station\"\nconsumes = { Coal = 0 }\ncreates = { X = 1 }",
            "consumes",
            "\"Coal\": counts are positive",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"X Station\"\nconsumes = \"Coal\"\ncreates = { X = 1 }",
            "consumes",
            "expected a table",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"X Station\"\ncreates = { X = 1, Y = 1 }",
            "creates",
            "exactly one",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"X Station\"",
            "creates",
            "missing",
        ),
        (
            "name = \"craft_X\"\nacton = \"craft\"\nlocation = \"X Station\"\ncreates = { X = 1 }",
            "acton",
            "unknown field",
        ),
        (
            "name = \"mine_Gold Ore\"\naction = \"craft\"\nlocation = \"X Station\"\ncreates = { X = 1 }",
            "name",
            "rule #1 already has this name",
        ),
        (
            "name = \"mine_Gold\"\naction = \"craft\"\nlocation = \"Gold Ore Vein\"\ncreates = { X = 1 }",
            "location",
            "is a font",
        ),
        (
            "name = \"craft_Vein\"\naction = \"craft\"\nlocation = \"Vein Station\"\ncreates = { \"Gold Ore Vein\" = 1 }",
            "creates",
            "cannot also be an item",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"X Station\"\nconsumes = { Coal = 1 }\nrequires = { Coal = 1 }\ncreates = { X = 1 }",
            "requires",
            "both",
        ),
        (
            "name = \"craft_X\"\naction = \"craft\"\nlocation = \"key\"\ncreates = { X = 1 }",
            "location",
            "reserved",
        ),
    ];
    for (rule, field, problem) in cases {
        let err = second_rule_error(rule);
        let msg = err.to_string();
        assert!(matches!(err, RecipeError::Rule { number: 2, .. }), "{msg}");
        assert_eq!(err.field(), Some(field), "{msg}");
        assert!(msg.contains(&format!("field `{field}`")), "{msg}");
        assert!(msg.contains(problem), "{msg}");
        let name = rule
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("name = "))
            .unwrap();
        assert!(msg.contains(&format!("rule #2 ({name})")), "{msg}");
    }
    // A station hosts exactly one rule.
    let twice = "name = \"craft_A\"\naction = \"craft\"\nlocation = \"S\"\ncreates = { A = 1 }\n\n[[rule]]\nname = \"craft_B\"\naction = \"craft\"\nlocation = \"S\"\ncreates = { B = 1 }";
    let err = second_rule_error(twice);
    assert!(
        err.to_string().contains(
            "rule #3 (\"craft_B\"), field `location`: the station \"S\" already hosts rule #2"
        ),
        "{err}"
    );
    // A name that is not a string: the rule is "(unnamed)".
    let err =
        second_rule_error("name = 3\naction = \"craft\"\nlocation = \"S\"\ncreates = { A = 1 }");
    assert!(
        err.to_string()
            .contains("rule #2 (\"(unnamed)\"), field `name`: expected a string, found an integer"),
        "{err}"
    );
}

#[test]
fn files_that_are_not_recipe_files_are_refused() {
    assert!(matches!(
        RecipeBook::from_toml("[[rule]\nname = 1"),
        Err(RecipeError::Toml(_))
    ));
    assert!(matches!(
        RecipeBook::from_toml(""),
        Err(RecipeError::NoRules)
    ));
    assert!(matches!(
        RecipeBook::from_toml("recipes = 3"),
        Err(RecipeError::Toml(_))
    ));
    assert!(matches!(
        World::from_toml(GOLD_RULE),
        Err(RecipeError::NoSpawns)
    ));
}

#[test]
fn bad_spawns_name_the_spawn_and_the_field() {
    let objects20: Vec<String> = (0..20).map(|i| format!("\"Thing {i}\"")).collect();
    let twenty = format!(
        "goal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = [{}]",
        objects20.join(", ")
    );
    let cases = [
        ("goal = \"Make Gold Ore\"\nobjects = []", "goal", "no \"(\""),
        (
            "goal = \"Make Unicorn (Unicorn=1)\"\nobjects = [\"Pickaxe\"]",
            "goal",
            "neither created",
        ),
        (
            "goal = \"Make Gold Ore Vein (Gold Ore Vein=1)\"\nobjects = []",
            "goal",
            "font or station",
        ),
        (twenty.as_str(), "objects", "do not fit"),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = [\"key\"]",
            "objects",
            "door key",
        ),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"\ncount = \"three\"\nobjects = []",
            "count",
            "expected an integer",
        ),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = \"Tree\"",
            "objects",
            "expected an array",
        ),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = [3]",
            "objects",
            "entry 1",
        ),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"\nobjets = []",
            "objets",
            "unknown field",
        ),
        (
            "goal = \"Make Gold Ore (Gold Ore=1)\"",
            "objects",
            "missing",
        ),
    ];
    for (spawn, field, problem) in cases {
        let text = format!("{GOLD_RULE}{SPAWN}\n[[spawn]]\n{spawn}");
        let err = World::from_toml(&text).expect_err("the second spawn is bad");
        let msg = err.to_string();
        assert!(matches!(err, RecipeError::Spawn { number: 2, .. }), "{msg}");
        assert_eq!(err.field(), Some(field), "{msg}");
        assert!(msg.contains("spawn #2"), "{msg}");
        assert!(msg.contains(problem), "{msg}");
    }
}

const GLASS_WORLD: &str = r#"
[[rule]]
name = "mine_Sand"
action = "mine"
location = "Beach"
requires = { Shovel = 1 }
creates = { Sand = 1 }

[[rule]]
name = "craft_Glass"
action = "craft"
location = "Furnace"
consumes = { Sand = 1 }
creates = { Glass = 1 }

[[rule]]
name = "craft_Lens"
action = "craft"
location = "Lens Bench"
consumes = { Glass = 1 }
requires = { Shovel = 1 }
creates = { Lens = 1 }

[[spawn]]
goal = "Make Lens (Lens=1)"
count = 3
objects = ["Lens Bench", "Furnace", "Beach", "Shovel"]
"#;

#[test]
fn a_world_of_ones_own_runs_end_to_end() {
    let world = Arc::new(World::from_toml(GLASS_WORLD).unwrap());
    let names: Vec<&str> = item_set(&world, &AbstractionConfig::default())
        .into_iter()
        .map(|n| world.name(n))
        .collect();
    assert_eq!(
        names,
        [
            "Shovel",
            "Beach",
            "Sand",
            "Furnace",
            "Glass",
            "Lens Bench",
            "Lens"
        ]
    );
    let plan: Vec<&str> = rollout::oracle_plan(&world, 0)
        .unwrap()
        .into_iter()
        .map(|n| world.name(n))
        .collect();
    assert_eq!(plan, ["Shovel", "Sand", "Glass", "Lens"]);
    let mut abmdp = make_world_abmdp(
        world,
        CraftingConfig::default(),
        &AbstractionConfig::default(),
        5,
        8,
    )
    .unwrap();
    let stats = rollout::oracle(&mut abmdp, 300, 11).unwrap();
    assert_eq!(stats.success_rate(), 1.0);
}

// ---------------------------------------------------------------------------------------------
// Determinism

fn trajectory(task: CraftingTask, seed: u64) -> Vec<(CraftingObs, f64, bool, bool)> {
    let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
    let mut rng = component_rng(seed, "actions");
    let mut out = Vec::new();
    for ep in 0..5 {
        let (obs, _) = env.reset(seed + ep).unwrap();
        out.push((obs.clone(), 0.0, false, false));
        loop {
            let s = env.step(below(&mut rng, 8) as usize).unwrap();
            out.push((s.obs.clone(), s.reward, s.terminated, s.truncated));
            if s.done() {
                break;
            }
        }
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_trajectory() {
    for task in CraftingTask::ALL {
        let a = trajectory(task, 42);
        assert!(a.len() >= 5 * 10, "{task:?}");
        assert!(
            a == trajectory(task, 42),
            "{task:?}: same seed, different runs"
        );
        assert!(
            a != trajectory(task, 43),
            "{task:?}: another seed, same run"
        );
    }
    let run = |seed: u64| {
        let mut abmdp = make_abmdp(CraftingTask::FourSteps, seed, 8).unwrap();
        let mut states = Vec::new();
        for ep in 0..20 {
            abmdp.reset(ep).unwrap();
            let mut rng = component_rng(ep, "choices");
            while !abmdp.is_done() {
                let c = abmdp.candidates();
                let b = c[below(&mut rng, c.len() as u32) as usize];
                let out = abmdp.step(&b).unwrap();
                states.push((out.next, out.frames));
            }
        }
        states
    };
    assert_eq!(run(1), run(1));
    assert_ne!(
        run(1),
        run(2),
        "the behaviour seed drives the random fallback"
    );
}

// ---------------------------------------------------------------------------------------------
// The abstraction (docs/crafting.md, "The abstraction")

fn names_of(world: &World, items: &[mead_envs::crafting::NameId]) -> Vec<String> {
    items.iter().map(|&n| world.name(n).to_owned()).collect()
}

#[test]
fn the_item_sets_are_the_documented_closures() {
    let expected: [&[&str]; 3] = [
        &["Pickaxe", "Gold Ore Vein", "Gold Ore"],
        &[
            "Pickaxe",
            "Diamond Ore Vein",
            "Diamond",
            "Diamond Boots Station",
            "Diamond Boots",
        ],
        &[
            "Axe",
            "Tree",
            "Wood",
            "Wood Plank Station",
            "Wood Plank",
            "Wood stairs Station",
            "Wood stairs",
            "Wooden Door Station",
            "Wooden Door",
        ],
    ];
    for (task, want) in CraftingTask::ALL.into_iter().zip(expected) {
        let world = task.world();
        let items = item_set(&world, &AbstractionConfig::default());
        assert_eq!(names_of(&world, &items), want, "{task:?}");
        let with_key = AbstractionConfig {
            include_key_item: true,
            ..Default::default()
        };
        let items = item_set(&world, &with_key);
        assert_eq!(items.last().map(|&n| world.name(n)), Some("key"));
        assert_eq!(items.len(), want.len() + 1);
    }
    let world = CraftingTask::TwoSteps.world();
    let all = item_set(
        &world,
        &AbstractionConfig {
            item_set: ItemSetKind::AllRules,
            ..Default::default()
        },
    );
    // Every name of the canonical rules: 8 fonts + 25 stations + 33 products + 3 tools.
    assert_eq!(all.len(), 8 + 25 + 33 + 3);
}

#[test]
fn the_initial_state_and_the_goal_match_the_documented_table() {
    let world = CraftingTask::FourSteps.world();
    let mut abmdp = make_abmdp(CraftingTask::FourSteps, 0, 8).unwrap();
    for seed in 0..40 {
        let x0 = abmdp.reset(seed).unwrap().clone();
        let goal = world.name(abmdp.env().observation().goal()).to_owned();
        let (iw_station, ab_station) = if goal == "Wood stairs" {
            ("Wood stairs Station", "Wooden Door Station")
        } else {
            ("Wooden Door Station", "Wood stairs Station")
        };
        let item = |n: &str, a: Attribute| Item::new(map::identity(world.lookup(n).unwrap()), a);
        let want = AbstractState::new([
            item("Axe", attr::IN_WORLD),
            item("Tree", attr::IN_WORLD),
            item("Wood", attr::ABSENT),
            item("Wood Plank Station", attr::IN_WORLD),
            item("Wood Plank", attr::ABSENT),
            item(iw_station, attr::IN_WORLD),
            item("Wood stairs", attr::ABSENT),
            item(ab_station, attr::ABSENT),
            item("Wooden Door", attr::ABSENT),
        ]);
        assert_eq!(x0, want, "seed {seed}");
        let goal_state = x0
            .apply(&Behaviour::new(
                item(&goal, attr::ABSENT),
                attr::IN_INVENTORY,
            ))
            .unwrap();
        assert!(CraftingTask::FourSteps.goal().is_reached(&goal_state));
        assert!(map::episode_goal(abmdp.env().observation()).is_reached(&goal_state));
        assert!(!CraftingTask::FourSteps.goal().is_reached(&x0));
    }
    let m = abmdp.map();
    assert_eq!(m.attributes(), ["in_world", "in_inventory", "absent"]);
    let tree = world.lookup("Tree").unwrap();
    assert_eq!(m.describe(map::identity(tree)), "Tree");
}

#[test]
fn a_zero_count_is_not_in_the_inventory() {
    let s = with(
        scenario(Gate::Switch, (0, 0), (1, 0)),
        &[("Diamond Boots Station", (1, 0))],
        &[("Diamond", 1)],
    );
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    let world = Arc::clone(env.world());
    let diamond = world.lookup("Diamond").unwrap();
    assert_eq!(
        map::attribute_of(env.observation(), diamond),
        attr::IN_INVENTORY
    );
    act(&mut env, Action::Craft);
    assert_eq!(env.observation().entry(diamond), Some(0));
    assert_eq!(map::attribute_of(env.observation(), diamond), attr::ABSENT);
    let station = world.lookup("Diamond Boots Station").unwrap();
    assert_eq!(
        map::attribute_of(env.observation(), station),
        attr::IN_WORLD
    );
}

// ---------------------------------------------------------------------------------------------
// Behaviours (docs/crafting.md, "Behaviours") and the numbers measured on the original

#[test]
fn navigation_fetches_the_key_and_opens_the_door_on_a_shortest_path() {
    // Key at (4, 1), agent at (0, 0), the Pickaxe behind the door at (0, 4): 5 moves and a
    // grab to the key, 2 moves to (2, 1) and a toggle, 5 moves and a grab to the Pickaxe.
    let s = with(
        scenario(Gate::Key, (4, 1), (0, 0)),
        &[("Pickaxe", (0, 4))],
        &[],
    );
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    let world = Arc::clone(env.world());
    let behaviours = CraftingBehaviours::new(Arc::clone(&world), 0);
    let pickaxe = map::identity(world.lookup("Pickaxe").unwrap());
    let b = Behaviour::new(Item::new(pickaxe, attr::IN_WORLD), attr::IN_INVENTORY);
    let mut actions = Vec::new();
    while entry(&env, "Pickaxe").is_none() && actions.len() < 40 {
        let a = behaviours.script(&b, env.observation()).expect("possible");
        actions.push(a);
        act(&mut env, a);
    }
    assert_eq!(actions.len(), 15, "{actions:?}");
    assert_eq!(
        actions[0],
        Action::Up,
        "up first: (0, 1) ties with (1, 0), and up wins"
    );
    assert_eq!(actions[5], Action::Grab);
    assert_eq!(actions[8], Action::Toggle);
    // In switch mode the script toggles only while the door is closed.
    let s = with(
        scenario(Gate::Switch, (0, 1), (0, 1)),
        &[("Pickaxe", (0, 4))],
        &[],
    );
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    assert_eq!(
        behaviours.script(&b, env.observation()),
        Some(Action::Toggle)
    );
    act(&mut env, Action::Toggle);
    assert_ne!(
        behaviours.script(&b, env.observation()),
        Some(Action::Toggle)
    );
}

#[test]
fn impossible_behaviours_act_at_random_and_time_out() {
    let mut abmdp = make_abmdp(CraftingTask::TwoSteps, 3, 8).unwrap();
    let world = CraftingTask::TwoSteps.world();
    let id = |n: &str| map::identity(world.lookup(n).unwrap());
    for seed in 0..50 {
        abmdp.reset(seed).unwrap();
        let obs = abmdp.env().observation();
        let impossible = [
            Behaviour::new(Item::new(id("Gold Ore Vein"), attr::IN_WORLD), attr::ABSENT),
            Behaviour::new(Item::new(id("Gold Ore"), attr::ABSENT), attr::IN_INVENTORY),
            Behaviour::new(Item::new(id("Pickaxe"), attr::IN_WORLD), attr::ABSENT),
            Behaviour::new(Item::new(id("Gold Ore"), attr::ABSENT), attr::IN_WORLD),
        ];
        for b in &impossible {
            assert_eq!(abmdp.behaviours().script(b, obs), None, "{b}");
        }
        let out = abmdp.step(&impossible[1]).unwrap();
        assert!(!out.success);
        assert!(out.frames <= 8);
    }
    // The fallback's actions are spread over all eight.
    let mut behaviours = CraftingBehaviours::new(Arc::clone(&world), 9);
    let mut env = CraftingEnv::new(Arc::clone(&world), CraftingConfig::default());
    let (obs, _) = env.reset(0).unwrap();
    let x = AbstractState::default();
    let mut seen = [0u32; 8];
    for _ in 0..800 {
        seen[behaviours.act(&impossible_b(&world), &x, obs)] += 1;
    }
    assert!(seen.iter().all(|&c| c > 50), "{seen:?}");
}

fn impossible_b(world: &World) -> Behaviour {
    let vein = map::identity(world.lookup("Gold Ore Vein").unwrap());
    Behaviour::new(Item::new(vein, attr::IN_WORLD), attr::IN_INVENTORY)
}

#[test]
fn absent_behaviours_craft_the_ingredient_away() {
    // (Wood Plank, in_inventory -> absent) in 4 Steps crafts the sampled furniture.
    let mut abmdp = make_abmdp(CraftingTask::FourSteps, 0, 16).unwrap();
    let world = CraftingTask::FourSteps.world();
    let id = |n: &str| map::identity(world.lookup(n).unwrap());
    let mut done = 0;
    for seed in 0..50 {
        abmdp.reset(seed).unwrap();
        for target in ["Axe", "Wood"] {
            while !abmdp
                .state()
                .contains(Item::new(id(target), attr::IN_INVENTORY))
            {
                let from = abmdp
                    .state()
                    .items()
                    .iter()
                    .find(|x| x.identity == id(target))
                    .unwrap()
                    .attribute;
                abmdp
                    .step(&Behaviour::new(
                        Item::new(id(target), from),
                        attr::IN_INVENTORY,
                    ))
                    .unwrap();
            }
        }
        // Wood -> absent crafts a plank.
        let mut out = abmdp
            .step(&Behaviour::new(
                Item::new(id("Wood"), attr::IN_INVENTORY),
                attr::ABSENT,
            ))
            .unwrap();
        while !out.success {
            out = abmdp
                .step(&Behaviour::new(
                    Item::new(id("Wood"), attr::IN_INVENTORY),
                    attr::ABSENT,
                ))
                .unwrap();
        }
        assert!(
            out.next
                .contains(Item::new(id("Wood Plank"), attr::IN_INVENTORY))
        );
        let plank = Behaviour::new(
            Item::new(id("Wood Plank"), attr::IN_INVENTORY),
            attr::ABSENT,
        );
        let mut out = abmdp.step(&plank).unwrap();
        while !out.done() && !out.success {
            out = abmdp.step(&plank).unwrap();
        }
        assert!(
            out.success && out.terminated && out.reward == 5.0,
            "seed {seed}"
        );
        done += 1;
    }
    assert_eq!(done, 50);
}

/// The original's mean (docs/crafting.md, "Measured on the original": 1000 episodes, rounded
/// to `rounding`): ours must lie within three standard errors of the difference of two means
/// of n episodes with our spread, plus half the rounding step.
fn assert_mean_close(what: &str, (mean, sd): (f64, f64), n: usize, original: f64, rounding: f64) {
    let se = sd / (n as f64).sqrt();
    let tolerance = 3.0 * std::f64::consts::SQRT_2 * se + rounding / 2.0;
    assert!(
        (mean - original).abs() <= tolerance,
        "{what}: {mean:.3} vs the original's {original} (tolerance {tolerance:.3})"
    );
}

#[test]
fn scripted_behaviours_with_the_oracle_plan_solve_every_task() {
    // Measured on the original: 100% success; mean low-level steps 13.0 / 18.7 / 24.0; mean
    // abstract steps 2.64 / 3.84 / 4.98 with k = 8 and 2.01 / 3.01 / 4.01 with k = 16.
    let original = [(13.0, 2.64, 2.01), (18.7, 3.84, 3.01), (24.0, 4.98, 4.01)];
    let n = 1000;
    for (task, (steps, abstract8, abstract16)) in CraftingTask::ALL.into_iter().zip(original) {
        let mut abmdp = make_abmdp(task, 1, 8).unwrap();
        let s8 = rollout::oracle(&mut abmdp, n, 0).unwrap();
        assert_eq!(s8.success_rate(), 1.0, "{task:?}");
        assert_mean_close(&format!("{task:?} steps"), s8.frames(), s8.n(), steps, 0.1);
        assert_mean_close(
            &format!("{task:?} abstract steps, k = 8"),
            s8.abstract_steps(),
            s8.n(),
            abstract8,
            0.01,
        );
        let mut abmdp = make_abmdp(task, 1, 16).unwrap();
        let s16 = rollout::oracle(&mut abmdp, n, 0).unwrap();
        assert_eq!(s16.success_rate(), 1.0, "{task:?}");
        assert_eq!(
            s16.frames(),
            s8.frames(),
            "stateless behaviours resume exactly"
        );
        assert_mean_close(
            &format!("{task:?} abstract steps, k = 16"),
            s16.abstract_steps(),
            s16.n(),
            abstract16,
            0.01,
        );
        assert!(s16.abstract_steps().0 >= f64::from(task.optimal_steps()));
    }
}

#[test]
fn random_policy_success_matches_the_original() {
    // Measured on the original: 3.9% (n = 3000), 0.2%, 0.0% within 100 steps.
    let original = [0.039, 0.002, 0.0];
    let n = 20_000;
    for (task, p) in CraftingTask::ALL.into_iter().zip(original) {
        let mut env = CraftingEnv::new(task.world(), CraftingConfig::default());
        let stats = rollout::random_policy(&mut env, n, 0).unwrap();
        let got = stats.success_rate();
        let pooled = got.max(p).max(1.0 / 3000.0);
        let tolerance = proportion_tolerance(pooled, n as f64, 3000.0);
        assert!(
            (got - p).abs() <= tolerance,
            "{task:?}: {got:.4} vs {p} (tolerance {tolerance:.4})"
        );
        assert!(
            stats.mean_steps() > 90.0,
            "{task:?}: random episodes mostly time out"
        );
    }
}

#[test]
fn depleting_fonts_vanish_and_their_absent_behaviour_is_scripted() {
    let config = CraftingConfig {
        deplete_fonts: true,
        ..Default::default()
    };
    let world = CraftingTask::FourSteps.world();
    let mut abmdp = make_world_abmdp(
        Arc::clone(&world),
        config,
        &AbstractionConfig::default(),
        0,
        16,
    )
    .unwrap();
    let id = |n: &str| map::identity(world.lookup(n).unwrap());
    let mut checked = 0;
    for seed in 0..30 {
        abmdp.reset(seed).unwrap();
        let axe = Behaviour::new(Item::new(id("Axe"), attr::IN_WORLD), attr::IN_INVENTORY);
        while !abmdp.state().contains(axe.target()) {
            abmdp.step(&axe).unwrap();
        }
        let tree = Behaviour::new(Item::new(id("Tree"), attr::IN_WORLD), attr::ABSENT);
        let mut out = abmdp.step(&tree).unwrap();
        while !out.success {
            out = abmdp.step(&tree).unwrap();
        }
        assert!(out.next.contains(Item::new(id("Wood"), attr::IN_INVENTORY)));
        assert!(
            !abmdp
                .env()
                .observation()
                .in_world(world.lookup("Tree").unwrap())
        );
        checked += 1;
    }
    assert_eq!(checked, 30);
}

#[test]
fn the_key_item_is_optional_and_its_pickup_ends_an_option() {
    let world = CraftingTask::TwoSteps.world();
    let config = AbstractionConfig {
        include_key_item: true,
        ..Default::default()
    };
    let mut map = CraftingMap::new(Arc::clone(&world), &config);
    let s = with(
        scenario(Gate::Key, (0, 1), (0, 0)),
        &[("Pickaxe", (0, 4))],
        &[],
    );
    let mut env = env_at(CraftingTask::TwoSteps, &s);
    let key = map::identity(world.key());
    assert!(
        map.reset(env.observation())
            .contains(Item::new(key, attr::IN_WORLD))
    );
    act(&mut env, Action::Up);
    act(&mut env, Action::Grab);
    assert!(
        map.update(5, env.observation(), false)
            .contains(Item::new(key, attr::IN_INVENTORY))
    );
}

// ---------------------------------------------------------------------------------------------
// Observations (docs/crafting.md, "Observations")

#[test]
fn the_flat_observation_has_the_ayh_layout() {
    let s = with(
        scenario(Gate::Key, (0, 1), (4, 0)),
        &[
            ("Wood stairs Station", (1, 0)),
            ("Wooden Door Station", (3, 4)),
            ("Axe", (4, 0)),
        ],
        &[("Wood", 0), ("Wood Plank", 2)],
    );
    let env = env_at(CraftingTask::FourSteps, &s);
    let obs = env.observation();
    let words = HashedWords::new(AYH_DIM);
    let enc = ObsEncoder::new(obs.world(), &words);
    assert_eq!(enc.flat_len(), 8276);
    let flat = enc.flat(obs);
    assert_eq!(flat[0], 3.0, "the depth of 4 Steps");
    let d = AYH_DIM;
    let grid = &flat[1..1 + 25 * d];
    let cell = |x: u8, y: u8| &grid[Pos::new(x, y).index() * d..][..d];
    assert_eq!(
        cell(1, 0),
        embed_phrase(&words, "Wood stairs Station").as_slice()
    );
    assert_eq!(cell(4, 0), embed_phrase(&words, "axe").as_slice());
    assert!(
        cell(0, 1).iter().all(|&v| v == 0.0),
        "the key is invisible here"
    );
    assert!(cell(2, 2).iter().all(|&v| v == 0.0), "so is the door");
    let hot = &flat[1 + 25 * d..][..25 * ONE_HOT_CHANNELS];
    let ch = |x: u8, y: u8, c: usize| hot[Pos::new(x, y).index() * ONE_HOT_CHANNELS + c];
    assert_eq!(ch(4, 0, CH_AGENT), 1.0);
    assert_eq!(ch(2, 2, CH_DOOR), 1.0);
    assert_eq!(ch(2, 2, CH_CLOSED), 1.0);
    assert_eq!(ch(0, 1, CH_KEY), 1.0);
    assert_eq!(ch(3, 4, CH_DOOR), 1.0, "the \"Door\" substring quirk");
    assert_eq!(ch(1, 0, CH_DOOR), 0.0);
    // 4 corners, the agent, 4 blocks, the door and its "closed", the key, the station's "Door".
    assert_eq!(
        hot.iter().filter(|&&v| v == 1.0).count(),
        4 + 1 + 4 + 2 + 1 + 1
    );
    let goal = &flat[1 + 25 * (d + ONE_HOT_CHANNELS)..][..d];
    let want = embed_phrase(&words, "wood stairs");
    assert_eq!(goal, want.as_slice());
    let inventory = &flat[1 + 25 * (d + ONE_HOT_CHANNELS) + d..];
    let want: Vec<f32> = embed_phrase(&words, "Wood")
        .iter()
        .zip(embed_phrase(&words, "Wood Plank"))
        .map(|(a, b)| a + b)
        .collect();
    assert_eq!(
        inventory,
        want.as_slice(),
        "zero entries count, counts don't"
    );
    // The switch channel, on another layout.
    let env = env_at(
        CraftingTask::FourSteps,
        &scenario(Gate::Switch, (0, 1), (4, 0)),
    );
    let hot = {
        let mut v = vec![0.0; 25 * ONE_HOT_CHANNELS];
        enc.encode_one_hot(env.observation(), &mut v);
        v
    };
    assert_eq!(
        hot[Pos::new(0, 1).index() * ONE_HOT_CHANNELS + CH_SWITCH],
        1.0
    );
}

#[test]
fn word_tables_are_pluggable_and_the_default_is_fixed_unit_vectors() {
    let words = HashedWords::new(16);
    let wood = embed_phrase(&words, "wood");
    assert_eq!(wood, embed_phrase(&words, "Wood"), "words are lower-cased");
    let norm: f32 = wood.iter().map(|x| x * x).sum::<f32>().sqrt();
    assert!((norm - 1.0).abs() < 1e-5);
    assert_ne!(wood, embed_phrase(&HashedWords::with_seed(16, 1), "wood"));
    let glove = GloveVectors::from_reader(&b"wood 1 0\nplank 0 2\n"[..], "tiny").unwrap();
    let world = CraftingTask::FourSteps.world();
    let enc = ObsEncoder::new(&world, &glove);
    assert_eq!(enc.dim(), 2);
    assert_eq!(
        enc.name_vector(world.lookup("Wood Plank").unwrap()),
        [1.0, 2.0]
    );
    assert_eq!(enc.name_vector(world.lookup("Axe").unwrap()), [0.0, 0.0]);
    assert_eq!(enc.flat_len(), 1 + 25 * 2 + 25 * 7 + 4);
}

#[test]
fn the_symbolic_encoding_shows_what_a_policy_needs() {
    let s = with(
        scenario(Gate::Switch, (0, 1), (4, 0)),
        &[("Axe", (1, 0)), ("Tree", (3, 4))],
        &[("Wood", 7)],
    );
    let mut env = env_at(CraftingTask::FourSteps, &s);
    let world = Arc::clone(env.world());
    let vocab = item_set(&world, &AbstractionConfig::default());
    let enc = SymbolicEncoder::new(&world, &vocab);
    assert_eq!(enc.channels(), 8 + 9);
    assert_eq!(enc.len(), 25 * 17 + 9 + 1 + 9);
    let v = enc.encode_vec(env.observation());
    let cell = |v: &[f32], p: Pos| v[p.index() * 17..][..17].to_vec();
    assert_eq!(cell(&v, Pos::new(4, 0))[0], 1.0, "agent");
    assert_eq!(cell(&v, Pos::new(2, 2))[2], 1.0, "closed door");
    assert_eq!(cell(&v, Pos::new(0, 1))[4], 1.0, "switch off");
    assert_eq!(
        cell(&v, Pos::new(1, 0))[8],
        1.0,
        "the Axe, vocabulary slot 0"
    );
    assert_eq!(cell(&v, Pos::new(3, 4))[9], 1.0, "the Tree, slot 1");
    let inventory = &v[25 * 17..][..10];
    assert_eq!(inventory[2], 1.0, "Wood 7, capped at 5 / 5");
    let goal = &v[25 * 17 + 10..];
    assert_eq!(goal.iter().filter(|&&x| x == 1.0).count(), 1);
    // Open the door with the switch: the door and switch channels follow.
    act(&mut env, Action::Left);
    act(&mut env, Action::Left);
    act(&mut env, Action::Left);
    act(&mut env, Action::Left);
    act(&mut env, Action::Up);
    act(&mut env, Action::Toggle);
    let v = enc.encode_vec(env.observation());
    assert_eq!(cell(&v, Pos::new(2, 2))[3], 1.0, "open door");
    assert_eq!(cell(&v, Pos::new(0, 1))[5], 1.0, "switch on");
}
