//! What the behaviour examples share: a MiniHack-lite task's Ab-MDP on its scripted
//! behaviours or on a trained behaviour policy, through the task builder.

use std::sync::Arc;

use mead_abstraction::AbstractEnv;
use mead_envs::minihack::{MiniHackPolicyInput, Task};
use mead_envs::{BehaviourSource, TaskOptions};
use mead_low_level::Ppo;

/// The Ab-MDP of a MiniHack-lite task on behaviours chosen at run time.
pub type LiteAbMdp = Box<dyn AbstractEnv>;

/// `task`'s Ab-MDP (k = 8) on its scripted behaviours when `source` is "scripted", else on the
/// policy saved in the directory `source`, acting greedily or by sampling (`greedy`).
pub fn lite_abmdp(
    task: Task,
    source: &str,
    greedy: bool,
) -> Result<LiteAbMdp, Box<dyn std::error::Error>> {
    let spec = mead_envs::lookup(&format!("minihack/{}", task.slug()))?;
    let behaviours = if source == "scripted" {
        BehaviourSource::Scripted
    } else {
        BehaviourSource::Learned {
            policy: Arc::new(Ppo::load(source, 1)?),
            greedy,
            radius: MiniHackPolicyInput::DEFAULT_RADIUS as u32,
        }
    };
    Ok(spec.build(&TaskOptions::new(1, 8).with_behaviours(behaviours))?)
}
