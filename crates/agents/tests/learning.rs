//! MEAD learns: after exploring without reward, planning to the goal solves the task, as
//! measured by the environment's own reward over 100 fresh evaluation episodes.
//! (The uniformly random policy succeeds in 35% of Levitate-Potion episodes.)

use mead_agents::{AttentionLearner, CountLearner, ExplorerKind, Learner, MeadAgent, MeadConfig};
use mead_planners::{DijkstraConfig, MctsConfig};
use mead_world_model::AttentionConfig;

fn learn(learner: impl Learner, frames: u64) -> Vec<f64> {
    let task = mead_envs::lookup("minihack/levitate-potion").unwrap();
    let config = MeadConfig {
        total_frames: frames,
        frames_per_round: 2500,
        eval_episodes: 100,
        explorer: ExplorerKind::Mcts(MctsConfig::default()),
        dijkstra: DijkstraConfig::default(),
        episode_memory: 2.0,
    };
    let mut agent = MeadAgent::new(
        task.build(&mead_envs::TaskOptions::new(11, 8)).unwrap(),
        task.build(&mead_envs::TaskOptions::new(12, 8)).unwrap(),
        learner,
        config,
        task.goal.clone(),
        3,
    )
    .unwrap();
    let mut curve = Vec::new();
    while !agent.finished() {
        curve.push(agent.run_round().unwrap().metrics.eval_success);
    }
    curve
}

#[test]
fn mead_with_the_count_model_solves_levitate_potion() {
    let curve = learn(CountLearner::new(1e-3), 15_000);
    let last = *curve.last().unwrap();
    assert!(last >= 0.8, "success by round: {curve:?}");
}

#[test]
fn mead_with_a_small_attention_model_solves_levitate_potion() {
    let config = AttentionConfig {
        identity_dim: 64,
        d_hidden: 128,
        d_k: 128,
        learning_rate: 1e-3,
        min_steps: 1000,
        max_steps: 3000,
        ..AttentionConfig::default()
    };
    let learner = AttentionLearner::new(config, 6, 5).unwrap();
    let curve = learn(learner, 15_000);
    let last = *curve.last().unwrap();
    assert!(last >= 0.8, "success by round: {curve:?}");
}
