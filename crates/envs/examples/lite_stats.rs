//! Prints the random-policy and expert statistics of every lite task (the columns of the
//! parity table in `docs/minihack-lite.md`).
//!
//! `cargo run --release -p mead-envs --example lite_stats -- [episodes]`

use mead_envs::minihack::expert::DirRule;
use mead_envs::minihack::{LiteEnv, Task, rollout};

fn main() {
    let episodes: usize = std::env::args()
        .nth(1)
        .map_or(2000, |a| a.parse().expect("episodes"));
    for task in Task::ALL {
        let mut env = LiteEnv::new(task);
        let r = rollout::random_policy(&mut env, task, 10_000, episodes, 1).expect("runs");
        println!(
            "{:16} random: success {:.3} death {:.3} time_limit {:.3} no_reward {:.3} len {:6.1} return {:+.3} penalty {:.3} flint {:4.1}",
            task.slug(),
            r.success(),
            r.death(),
            r.time_limit(),
            r.ended_no_reward(),
            r.mean_len(),
            r.mean_return(),
            r.penalty_step_fraction(),
            r.mean_flint_thrown()
        );
        let e = rollout::expert(&mut env, task, DirRule::Best, 200_000, episodes, 1).expect("runs");
        let (mean, sd) = e.steps_to_success();
        println!(
            "{:16} expert: success {:.3} death {:.3} timeout {:.3} steps {mean:.2} (sd {sd:.2})",
            task.slug(),
            e.success(),
            e.death(),
            e.time_limit()
        );
    }
}
