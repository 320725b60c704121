//! `cargo xtask bench dreamer`: Dreamer-v3's training speed on the Ab-MDP of MiniHack-lite
//! Freeze-Wand at a model size: training steps/s (world model, imagination, actor-critic
//! apart), replayed steps/s, and the environment frames/s that the train ratio allows,
//! against stepping the same Ab-MDP with uniformly random legal actions in the same process.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Result, bail};
use mead_abstraction::embedding::HashedTextEmbedder;
use mead_abstraction::rng::{below, component_rng};
use mead_agents::AbMdpLearningEnv;
use mead_envs::TaskOptions;
use mead_low_level::{Dreamer, DreamerConfig, DreamerSize, SyncVecEnv, VecEnv, VecStep};

/// The task timed.
const TASK: &str = "minihack/freeze-wand";

/// Options of `bench dreamer`.
#[derive(Debug)]
pub struct Options {
    /// The model size.
    pub size: DreamerSize,
    /// Training steps timed.
    pub steps: u64,
    /// Imagination start states per step (`None`: every replayed step, Dreamer-v3's).
    pub starts: Option<usize>,
}

impl Options {
    /// Parses `--size xs|s|m|l|xl|tiny --steps N --starts N`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut o = Self {
            size: DreamerSize::S,
            steps: 5,
            starts: None,
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            match flag.as_str() {
                "--steps" => o.steps = crate::args::number(&mut it, "--steps")?.max(1),
                "--starts" => {
                    o.starts = Some(crate::args::number(&mut it, "--starts")?.max(1) as usize);
                }
                "--size" => {
                    let Some(v) = it.next() else {
                        bail!("--size needs one of tiny, xs, s, m, l, xl")
                    };
                    o.size = match v.as_str() {
                        "tiny" => DreamerSize::Tiny,
                        "xs" => DreamerSize::Xs,
                        "s" => DreamerSize::S,
                        "m" => DreamerSize::M,
                        "l" => DreamerSize::L,
                        "xl" => DreamerSize::Xl,
                        other => bail!("--size {other:?}: not one of tiny, xs, s, m, l, xl"),
                    };
                }
                other => {
                    bail!(
                        "unknown option {other:?} for `bench dreamer` (known: --size, --steps, --starts)"
                    )
                }
            }
        }
        Ok(o)
    }
}

/// One copy of the task's Ab-MDP, as the Dreamer baseline observes it.
fn env() -> Result<SyncVecEnv<AbMdpLearningEnv<Box<dyn mead_abstraction::AbstractEnv>>>> {
    let spec = mead_envs::lookup(TASK)?;
    let abmdp = spec.build(&TaskOptions::new(0, mead_abstraction::DEFAULT_K))?;
    let embedder = Arc::new(HashedTextEmbedder::new(32).with_head_weight(3.0));
    let env = AbMdpLearningEnv::new(abmdp, embedder, 16, "slots")?;
    Ok(SyncVecEnv::new(vec![env], 0))
}

/// (policy steps/s, frames per policy step) of the Ab-MDP under random legal actions.
fn random_policy(steps: usize) -> Result<(f64, f64)> {
    let mut env = env()?;
    let mut out = VecStep::for_env(&env);
    env.reset(&mut out)?;
    let a = env.num_actions();
    let mut rng = component_rng(0, "bench-dreamer");
    let t = Instant::now();
    for _ in 0..steps {
        let legal: Vec<usize> = (0..a).filter(|&j| out.masks[j]).collect();
        env.step(
            &[legal[below(&mut rng, legal.len() as u32) as usize]],
            &mut out,
        )?;
    }
    let secs = t.elapsed().as_secs_f64();
    let frames = env.envs()[0].frames() as f64;
    Ok((steps as f64 / secs, frames / steps as f64))
}

/// Runs the benchmark and prints the table.
pub fn run(o: &Options) -> Result<()> {
    let mut config = DreamerConfig {
        size: o.size,
        imagination_starts: o.starts,
        ..DreamerConfig::default()
    };
    let (deter, units, layers) = o.size.units();
    let fill = config.batch_size * config.batch_length;
    println!(
        "bench dreamer: {TASK} (lite) Ab-MDP, size {:?} (GRU {deter}, dense {units} x {layers}), batch {} x {}, horizon {}, {} imagination starts, train ratio {}",
        o.size,
        config.batch_size,
        config.batch_length,
        config.horizon,
        o.starts.map_or("all".into(), |s| s.to_string()),
        config.train_ratio
    );
    let (steps_per_s, frames_per_step) = random_policy(20_000)?;
    // Fill the replay with random steps, then time training steps on it alone.
    let ratio = config.train_ratio;
    config.prefill = 1 << 32;
    let mut env = env()?;
    let mut dreamer = Dreamer::new(config.clone(), env.obs_dim(), env.num_actions(), 0)?;
    let mut session = dreamer.start(&mut env)?;
    dreamer.run(&mut env, &mut session, fill)?;
    let (mut wm, mut imagine, mut ac) = (0.0, 0.0, 0.0);
    let t = Instant::now();
    for _ in 0..o.steps {
        let step = dreamer
            .train(&session)
            .expect("the replay holds a sequence");
        wm += step.world_model_seconds;
        imagine += step.imagination_seconds;
        ac += step.actor_critic_seconds;
    }
    let per_step = t.elapsed().as_secs_f64() / o.steps as f64;
    let n = o.steps as f64;
    println!(
        "  training step: {:.1} ms (world model {:.1}, imagination {:.1}, actor-critic {:.1}), {:.2} steps/s, {:.0} replayed steps/s",
        per_step * 1e3,
        wm / n * 1e3,
        imagine / n * 1e3,
        ac / n * 1e3,
        1.0 / per_step,
        fill as f64 / per_step
    );
    // At the train ratio a policy step costs fill / ratio of a training step.
    let policy_seconds = per_step * ratio / fill as f64 + 1.0 / steps_per_s;
    let frames = frames_per_step / policy_seconds;
    println!(
        "  environment under random actions: {steps_per_s:.0} policy steps/s, {:.1} frames a policy step, {:.0} frames/s",
        frames_per_step,
        steps_per_s * frames_per_step
    );
    println!(
        "  Dreamer at train ratio {ratio}: {frames:.1} frames/s ({:.4}x the random policy's); 500k frames take {:.1} h",
        frames / (steps_per_s * frames_per_step),
        500_000.0 / frames / 3600.0
    );
    Ok(())
}
