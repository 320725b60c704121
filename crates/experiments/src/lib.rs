//! Experiments for MEAD: configs, run folders, metrics and learning curves.
//!
//! An [`ExperimentConfig`] is `configs/defaults.toml` (every field documented, built into the
//! binary) overlaid with an experiment file and `--set key=value` overrides; unknown keys
//! and bad values are refused with the key named before any work starts. [`run_seed`] runs
//! one seed of MEAD into `runs/<name>/<seed>/`: the resolved `config.toml`, `metrics.jsonl`
//! (one deterministic line per round), `timing.jsonl` (wall-clock), `episodes.csv` (every
//! evaluation episode) and, at the end, the learned `world_graph.dot`. Rounds are appended
//! and flushed as they finish, so a killed run loses nothing written; an existing folder is
//! refused, resumed (the written rounds are replayed and must come out the same) or restarted,
//! never silently overwritten. [`write_learning_curve`] draws the seeds' evaluation success
//! with a 95% confidence band.
//!
//! ```no_run
//! use mead_experiments::{Existing, ExperimentConfig, RunOptions, run_experiment};
//!
//! let config = ExperimentConfig::load("configs/minihack/freeze-wand.toml".as_ref(), &[])?;
//! let opts = RunOptions { out: "runs".into(), existing: Existing::Refuse, progress: true };
//! let curve = run_experiment(&config, &opts)?;
//! println!("learning curve: {}", curve.display());
//! # Ok::<(), mead_experiments::ExperimentError>(())
//! ```

mod behaviours;
mod config;
mod error;
mod folder;
mod model;

pub use model::{attention_config, identity_embedder};
mod plot;
mod report;
mod run;

pub use behaviours::{
    BEHAVIOUR_CURVE_FILE, BEHAVIOUR_CURVE_HEADER, BEHAVIOUR_KINDS_FILE, BEHAVIOUR_POLICY_DIR,
    BEHAVIOUR_SVG_FILE, LearnedAbMdp, behaviour_policy, learned_abmdp, minihack_policy_input,
};
pub use config::{
    AgentKind, AgentSection, BehaviourKind, BehavioursSection, CountSection, DEFAULTS,
    DijkstraSection, ExperimentConfig, ExplorerChoice, IdentityChoice, MctsSection, ModelKind,
    ModelSection, OutputSection, PpoSection,
};
pub use error::ExperimentError;
pub use folder::{
    CONFIG_FILE, DONE_FILE, EPISODES_FILE, EPISODES_HEADER, Existing, Found, GRAPH_FILE,
    METRICS_FILE, RunFolder, TIMING_FILE,
};
pub use plot::{Curve, learning_curve_svg, mean_and_ci};
pub use report::{Summary, report_table, summarize};
pub use run::{
    CURVE_FILE, MetricsLine, PPO_DIR, RunOptions, learner, mead_config, read_curve, run_experiment,
    run_seed, write_learning_curve,
};
