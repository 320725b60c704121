//! mead's planners on a world of one's own: a locked chest behind a locked door, a key on the
//! floor. The project depends only on `mead-abstraction` (items, attributes, behaviours,
//! abstract states, transition statistics, seeded random streams) and `mead-planners` (MCTS,
//! Dijkstra); it brings its own environment and its own success model.
//!
//! It explores with count-based MCTS, estimates each behaviour's success from the counts, then
//! plans to "the chest is open" with Dijkstra, replanning after every step, and reports the
//! success rate of its evaluation episodes. It exits with an error when that rate is below 0.9
//! (a working planner opens the chest in nearly every episode within the step limit), so a
//! broken planner fails CI.
//!
//! `cargo run --release --manifest-path examples/downstream/Cargo.toml`

use std::process::ExitCode;

use mead_abstraction::rng::{ComponentRng, component_rng, unit};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Goal, Identity, Item, SuccessModel, TransitionStats,
};
use mead_planners::{
    Candidates, DijkstraConfig, Mcts, MctsConfig, SingleItemBehaviours, plan_to_goal,
};

const KEY: Identity = Identity(1);
const DOOR: Identity = Identity(2);
const CHEST: Identity = Identity(3);

const ON_FLOOR: Attribute = Attribute(0);
const HELD: Attribute = Attribute(1);
const LOCKED: Attribute = Attribute(2);
const OPEN: Attribute = Attribute(3);
const ATTRIBUTES: usize = 4;

/// Abstract steps an episode may take.
const STEP_LIMIT: usize = 12;

/// The world: each behaviour tries to give one item a new attribute, and succeeds with a
/// probability that depends on the rest of the state. Nothing else is random.
struct ChestWorld {
    state: AbstractState,
    rng: ComponentRng,
}

impl ChestWorld {
    fn new(seed: u64) -> Self {
        Self {
            state: Self::start(),
            rng: component_rng(seed, "chest-world"),
        }
    }

    fn start() -> AbstractState {
        AbstractState::new([
            Item::new(KEY, ON_FLOOR),
            Item::new(DOOR, LOCKED),
            Item::new(CHEST, LOCKED),
        ])
    }

    fn reset(&mut self) -> &AbstractState {
        self.state = Self::start();
        &self.state
    }

    fn has(&self, identity: Identity, attribute: Attribute) -> bool {
        self.state.items().contains(&Item::new(identity, attribute))
    }

    /// The true success probability of `b` from the current state.
    fn success_prob(&self, b: &Behaviour) -> f64 {
        match (b.item.identity, b.item.attribute, b.to) {
            (KEY, ON_FLOOR, HELD) => 0.9,
            (DOOR, LOCKED, OPEN) if self.has(KEY, HELD) => 0.8,
            (CHEST, LOCKED, OPEN) if self.has(DOOR, OPEN) => 0.7,
            _ => 0.0,
        }
    }

    /// Runs `b`; returns whether it succeeded.
    fn step(&mut self, b: &Behaviour) -> bool {
        let success = unit(&mut self.rng) < self.success_prob(b);
        if success {
            self.state = self
                .state
                .apply(b)
                .expect("the behaviour's item is in the state");
        }
        success
    }
}

/// The success model: the observed success rate of (X, b), 0 for a pair never tried.
struct CountModel<'a>(&'a TransitionStats);

impl SuccessModel for CountModel<'_> {
    fn success_probs(&self, x: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
        out.clear();
        out.extend(bs.iter().map(|b| {
            let counts = self.0.counts(x, b);
            if counts.total == 0 {
                0.0
            } else {
                counts.rho(0.0)
            }
        }));
    }
}

fn main() -> ExitCode {
    let candidates = SingleItemBehaviours {
        num_attributes: ATTRIBUTES,
    };
    let goal = Goal::item(Item::new(CHEST, OPEN));
    let mut world = ChestWorld::new(0);
    let mut stats = TransitionStats::new();

    // Exploration: MCTS on the count-based intrinsic reward, 60 episodes.
    let mut mcts = Mcts::new(MctsConfig::default(), 0);
    for _ in 0..60 {
        world.reset();
        for _ in 0..STEP_LIMIT {
            let x = world.state.clone();
            let Some(b) = mcts.choose(&CountModel(&stats), &candidates, &stats, &x) else {
                break;
            };
            let success = world.step(&b);
            stats.record(&x, &b, success);
        }
    }
    println!(
        "explored: {} transitions, {} distinct (X, b) pairs",
        stats.transitions(),
        stats.len()
    );

    // Evaluation: Dijkstra on -log f to the goal, replanning after every step.
    let episodes = 200;
    let mut reached = 0;
    for _ in 0..episodes {
        world.reset();
        for _ in 0..STEP_LIMIT {
            if goal.is_reached(&world.state) {
                break;
            }
            let x = world.state.clone();
            let plan = plan_to_goal(
                &CountModel(&stats),
                &candidates,
                &x,
                &goal,
                &DijkstraConfig::default(),
            );
            let Some(b) = plan.and_then(|p| p.first_behaviour()) else {
                break;
            };
            assert!(candidates.candidates(&x).contains(&b));
            world.step(&b);
        }
        reached += usize::from(goal.is_reached(&world.state));
    }
    let success = reached as f64 / episodes as f64;
    println!("evaluation: the chest opened in {reached} of {episodes} episodes ({success:.2})");
    if success < 0.9 {
        eprintln!("error: success {success:.2} is below 0.9");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
