//! An environment that loses episodes now and then (as the real game does when its process
//! crashes): the agent discards each lost episode — its transitions, discoveries and frames —
//! counts it, starts another, and still learns the task from the rest.

use std::cell::Cell;
use std::rc::Rc;

use mead_abstraction::{AbMdp, Env, EnvError, Step};
use mead_agents::{AgentError, CountLearner, ExplorerKind, MeadAgent, MeadConfig, PlannerKind};
use mead_envs::minihack::behaviours::MiniHackBehaviours;
use mead_envs::minihack::lite::LiteEnv;
use mead_envs::minihack::map::MiniHackMap;
use mead_envs::minihack::obs::{NleInfo, NleObs};
use mead_envs::minihack::task::Task;
use mead_planners::{DijkstraConfig, MctsConfig};

/// What a [`Flaky`] environment delivered.
#[derive(Default)]
struct Tally {
    resets: Cell<u64>,
    frames: Cell<u64>,
    lost_frames: Cell<u64>,
    lost_episodes: Cell<u64>,
}

/// Lite Levitate-Potion that loses every `every`-th episode at its `at`-th step.
struct Flaky {
    inner: LiteEnv,
    every: u64,
    at: u32,
    steps: u32,
    tally: Rc<Tally>,
}

impl Flaky {
    fn new(every: u64, at: u32, tally: Rc<Tally>) -> Self {
        Self {
            inner: LiteEnv::new(Task::LevitatePotion),
            every,
            at,
            steps: 0,
            tally,
        }
    }
}

impl Env for Flaky {
    type Obs = NleObs;
    type Info = NleInfo;

    fn num_actions(&self) -> usize {
        self.inner.num_actions()
    }

    fn reset(&mut self, seed: u64) -> Result<(&NleObs, NleInfo), EnvError> {
        self.tally.resets.set(self.tally.resets.get() + 1);
        self.steps = 0;
        self.inner.reset(seed)
    }

    fn step(&mut self, action: usize) -> Result<Step<'_, NleObs, NleInfo>, EnvError> {
        if self.tally.resets.get().is_multiple_of(self.every) && self.steps == self.at {
            let t = &self.tally;
            t.lost_frames
                .set(t.lost_frames.get() + u64::from(self.steps));
            t.lost_episodes.set(t.lost_episodes.get() + 1);
            return Err(EnvError::Interrupted {
                reason: "the test pulled the plug".into(),
            });
        }
        self.steps += 1;
        self.tally.frames.set(self.tally.frames.get() + 1);
        self.inner.step(action)
    }

    fn observation(&self) -> &NleObs {
        self.inner.observation()
    }
}

type FlakyAbMdp = AbMdp<Flaky, MiniHackMap, MiniHackBehaviours>;

fn abmdp(env: Flaky, seed: u64) -> FlakyAbMdp {
    let task = Task::LevitatePotion;
    AbMdp::new(
        env,
        MiniHackMap::new(task),
        MiniHackBehaviours::new(task, seed),
        8,
    )
    .unwrap()
}

fn agent(explore: Flaky, eval: Flaky, frames: u64) -> MeadAgent<FlakyAbMdp, CountLearner> {
    let config = MeadConfig {
        total_frames: frames,
        frames_per_round: 2500,
        eval_episodes: 100,
        explorer: ExplorerKind::Mcts(MctsConfig::default()),
        dijkstra: DijkstraConfig::default(),
        planner: PlannerKind::Dijkstra,
        episode_memory: 2.0,
    };
    let goal = mead_envs::lookup("minihack/levitate-potion")
        .unwrap()
        .goal
        .clone();
    MeadAgent::new(
        abmdp(explore, 11),
        abmdp(eval, 12),
        CountLearner::new(1e-3),
        config,
        goal,
        3,
    )
    .unwrap()
}

#[test]
fn lost_episodes_are_discarded_counted_and_learning_goes_on() {
    let (explore, eval) = (Rc::new(Tally::default()), Rc::new(Tally::default()));
    let mut agent = agent(
        Flaky::new(3, 4, explore.clone()),
        Flaky::new(4, 2, eval.clone()),
        15_000,
    );
    let mut last = None;
    while !agent.finished() {
        last = Some(agent.run_round().unwrap());
    }
    let last = last.unwrap();
    let lost = explore.lost_episodes.get() + eval.lost_episodes.get();
    assert!(explore.lost_episodes.get() > 10 && eval.lost_episodes.get() > 10);
    assert_eq!(last.metrics.interrupted_episodes, lost);
    // Every frame of a lost episode is taken back; every other frame counts.
    assert_eq!(
        agent.frames(),
        explore.frames.get() - explore.lost_frames.get()
    );
    assert_eq!(
        last.metrics.explore_episodes,
        explore.resets.get() - explore.lost_episodes.get()
    );
    // Evaluation replaces each lost episode: 100 whole episodes every round.
    assert_eq!(last.episodes.len(), 100);
    assert!(last.episodes.iter().all(|e| e.frames > 0));
    assert!(
        last.metrics.eval_success >= 0.8,
        "final success {}",
        last.metrics.eval_success
    );
}

#[test]
fn an_environment_that_always_fails_stops_the_agent_with_the_reason() {
    let tally = Rc::new(Tally::default());
    let mut agent = agent(
        Flaky::new(1, 0, tally.clone()),
        Flaky::new(1, 0, tally),
        2500,
    );
    let err = agent.run_round().unwrap_err();
    assert!(
        matches!(err, AgentError::Interrupted { episodes: 5, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("pulled the plug"), "{err}");
}
