//! What the behaviour examples share: a task's Ab-MDP on its scripted behaviours or on a
//! trained behaviour policy, through the task builder.

use std::sync::Arc;

use mead_abstraction::AbstractEnv;
use mead_envs::minihack::MiniHackPolicyInput;
use mead_envs::{BehaviourSource, TaskOptions};
use mead_low_level::Ppo;

/// The Ab-MDP of a task on behaviours chosen at run time.
pub type LiteAbMdp = Box<dyn AbstractEnv>;

/// A task's Ab-MDP (k = 8) on its scripted behaviours when `source` is "scripted", else on
/// the policy saved in the directory `source`, acting greedily or by sampling (`greedy`): any
/// registered task id with learned behaviours (`minihack/levitate-potion`, `crafting/2-steps`).
pub fn task_abmdp(
    id: &str,
    source: &str,
    greedy: bool,
) -> Result<LiteAbMdp, Box<dyn std::error::Error>> {
    let spec = mead_envs::lookup(id)?;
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
