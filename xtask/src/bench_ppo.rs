//! `cargo xtask bench ppo`: PPO's training speed (environment frames/s and updates/s) on a
//! probe environment with the default hyper-parameters, against stepping the same vectorised
//! environment with uniformly random legal actions in the same process.

use std::time::Instant;

use anyhow::{Result, bail};
use mead_abstraction::rng::{below, component_rng};
use mead_low_level::probes::ObsActionReward;
use mead_low_level::{Ppo, PpoConfig, SyncVecEnv, VecEnv, VecStep};

/// Options of `bench ppo`.
#[derive(Debug)]
pub struct Options {
    /// Environment frames of the timed training run.
    pub steps: u64,
    /// Environment copies stepped together.
    pub envs: usize,
}

impl Options {
    /// Parses `--steps N --envs N`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut o = Self {
            steps: 262_144,
            envs: 8,
        };
        let mut it = args.iter();
        while let Some(flag) = it.next() {
            let mut value = |name: &str| crate::args::number(&mut it, name);
            match flag.as_str() {
                "--steps" => o.steps = value("--steps")?.max(1),
                "--envs" => o.envs = value("--envs")?.max(1) as usize,
                other => bail!("unknown option {other:?} for `bench ppo` (known: --steps, --envs)"),
            }
        }
        Ok(o)
    }
}

fn probe(envs: usize) -> SyncVecEnv<ObsActionReward> {
    SyncVecEnv::from_fn(envs, 1, |_| ObsActionReward::default())
}

/// Frames per second of the vectorised probe under uniformly random legal actions.
fn random_frames_per_s(o: &Options) -> Result<f64> {
    let mut env = probe(o.envs);
    let mut out = VecStep::for_env(&env);
    env.reset(&mut out)?;
    let (n, k) = (env.num_envs(), env.num_actions());
    let mut rng = component_rng(0, "bench-ppo");
    let mut actions = vec![0usize; n];
    let batches = o.steps.div_ceil(n as u64);
    let t = Instant::now();
    for _ in 0..batches {
        for (i, a) in actions.iter_mut().enumerate() {
            let legal: Vec<usize> = (0..k).filter(|&j| out.masks[i * k + j]).collect();
            *a = legal[below(&mut rng, legal.len() as u32) as usize];
        }
        env.step(&actions, &mut out)?;
    }
    Ok((batches * n as u64) as f64 / t.elapsed().as_secs_f64())
}

/// Runs the benchmark and prints the table.
pub fn run(o: &Options) -> Result<()> {
    let config = PpoConfig::default();
    println!(
        "bench ppo: probe ObsActionReward, {} copies, {} frames, default PPO ({} steps per copy per update, {} epochs x {} minibatches, hidden {:?})",
        o.envs, o.steps, config.n_steps, config.n_epochs, config.n_minibatches, config.hidden_sizes
    );
    let reference = random_frames_per_s(o)?;
    let mut env = probe(o.envs);
    let mut ppo = Ppo::new(config, env.obs_dim(), env.num_actions(), 0)?;
    let t = Instant::now();
    let stats = ppo.train(&mut env, o.steps, |_| {})?;
    let secs = t.elapsed().as_secs_f64();
    let frames = ppo.env_steps() as f64;
    println!("{:34} {:>14}", "", "frames/s");
    println!(
        "{:34} {:>14.0}",
        "random legal actions (reference)", reference
    );
    println!(
        "{:34} {:>14.0}   ({:.1}x slower than the reference)",
        "PPO training",
        frames / secs,
        reference / (frames / secs)
    );
    println!(
        "PPO: {} updates in {secs:.2} s = {:.1} updates/s; last mean episode return {}",
        stats.len(),
        stats.len() as f64 / secs,
        stats
            .iter()
            .rev()
            .find_map(|s| s.mean_episode_return)
            .map_or("-".to_owned(), |r| format!("{r:.3}"))
    );
    Ok(())
}
