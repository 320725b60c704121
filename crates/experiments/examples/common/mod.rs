//! What the trace examples share: their command line.

use mead_experiments::ExperimentConfig;

/// `<config.toml> <seed> <rounds> [episodes] [k=v ...]`, read from the process arguments.
pub struct TraceArgs {
    /// The config with the `k=v` overrides applied.
    pub config: ExperimentConfig,
    /// The experiment seed.
    pub seed: u64,
    /// Rounds to train before tracing.
    pub rounds: u32,
    /// Evaluation episodes to trace (default 3).
    pub episodes: usize,
}

impl TraceArgs {
    /// Parses the process arguments.
    pub fn parse() -> Result<Self, Box<dyn std::error::Error>> {
        let args: Vec<String> = std::env::args().collect();
        let sets: Vec<String> = args
            .iter()
            .skip(5)
            .filter(|a| a.contains('='))
            .cloned()
            .collect();
        Ok(Self {
            config: ExperimentConfig::load(args[1].as_ref(), &sets)?,
            seed: args[2].parse()?,
            rounds: args[3].parse()?,
            episodes: args.get(4).map_or(Ok(3), |a| a.parse())?,
        })
    }
}
