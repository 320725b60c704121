//! What the behaviour examples share: a MiniHack-lite task's Ab-MDP on its scripted
//! behaviours or on a trained behaviour policy.

use std::sync::Arc;

use mead_abstraction::{AbMdp, Behaviours, ObjectMap};
use mead_envs::minihack::{
    LiteEnv, MiniHackBehaviours, MiniHackEnv, MiniHackMap, MiniHackPolicyInput, NleObs, Task,
};
use mead_low_level::{LearnedBehaviours, Ppo};

/// The Ab-MDP of a MiniHack-lite task on behaviours chosen at run time.
pub type LiteAbMdp = AbMdp<MiniHackEnv, MiniHackMap, Box<dyn Behaviours<NleObs>>>;

/// `task`'s Ab-MDP (k = 8) on its scripted behaviours when `source` is "scripted", else on the
/// policy saved in the directory `source`, acting greedily or by sampling (`greedy`).
pub fn lite_abmdp(
    task: Task,
    source: &str,
    greedy: bool,
) -> Result<LiteAbMdp, Box<dyn std::error::Error>> {
    let map = MiniHackMap::new(task);
    let behaviours: Box<dyn Behaviours<NleObs>> = if source == "scripted" {
        Box::new(MiniHackBehaviours::new(task, 1))
    } else {
        let policy = Arc::new(Ppo::load(source, 1)?);
        let input = Arc::new(MiniHackPolicyInput::new(task));
        let attributes = map.attributes().len();
        Box::new(LearnedBehaviours::new::<NleObs>(
            policy,
            input,
            task.actions().len(),
            attributes,
            greedy,
            1,
        )?)
    };
    let env = MiniHackEnv::Lite(Box::new(LiteEnv::new(task)));
    Ok(AbMdp::new(env, map, behaviours, 8)?)
}
