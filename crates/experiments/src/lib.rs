//! Experiments for MEAD: configs, run folders, metrics and learning curves.
//!
//! An [`ExperimentConfig`] is an experiment file and `--set key=value` overrides over the crates'
//! own defaults (every key documented in `configs/defaults.toml`, which a test keeps equal to
//! them): each section is the config type of the crate that owns it, and unknown keys and bad
//! values are refused with the key named before any work starts. [`run_seed`] resolves the task,
//! builds its Ab-MDPs and the agent the config names (MEAD, its ablations, the PPO baseline)
//! through the two front doors, `mead_envs::TaskSpec::build` and `mead_agents::build_agent`, and
//! runs one seed into `runs/<name>/<seed>/`: the resolved `config.toml`, `metrics.jsonl` (one
//! deterministic line per round), `timing.jsonl` (wall-clock), `episodes.csv` (every evaluation
//! episode), `events.out.tfevents.mead` (the same rounds for TensorBoard) and, at the end, the
//! learned `world_graph.dot`. Rounds are appended and flushed as they finish, so a killed run
//! loses nothing written, and after each the agent is checkpointed into `checkpoint/`
//! ([`CheckpointHeader`]); an existing folder is refused, resumed (from its checkpoint where the
//! agent can continue from one, otherwise by replaying the written rounds, which must come out the
//! same) or restarted, never silently overwritten. A config's `[transfer] pretrain`
//! ([`TransferSection`]) names a pre-training experiment: it runs once per seed into its own
//! folder, shared by every run naming it, and the run fine-tunes from its last checkpoint, its
//! round 0 the zero-shot evaluation ([`summarize_transfer`] compares it with a run from scratch). [`write_learning_curve`]
//! draws the seeds' evaluation success with a 95% confidence band. A [`Matrix`] (a base experiment
//! × named axes of `--set` overrides) expands into cells, each an experiment of its own in
//! `runs/<matrix>/<cell>/`, and [`write_matrix_report`] tables and charts them side by side.
//!
//! ```no_run
//! use mead_experiments::{ExperimentConfig, RunOptions, run_experiment};
//!
//! let config = ExperimentConfig::load("configs/minihack/freeze-wand.toml".as_ref(), &[])?;
//! let opts = RunOptions::new("runs");
//! let curve = run_experiment(&config, &opts)?;
//! println!("learning curve: {}", curve.display());
//! # Ok::<(), mead_experiments::ExperimentError>(())
//! ```

mod behaviours;
mod checkpoint;
mod config;
mod error;
mod folder;
mod graph;
mod lock;
mod matrix;
mod matrix_report;
mod object_map;
mod plot;
mod provenance;
mod report;
mod run;
mod tensorboard;
mod timing;
mod transfer_report;

pub use behaviours::{
    BEHAVIOUR_CURVE_FILE, BEHAVIOUR_CURVE_HEADER, BEHAVIOUR_EVENTS_FILE, BEHAVIOUR_KINDS_FILE,
    BEHAVIOUR_POLICY_DIR, BEHAVIOUR_SVG_FILE, learned_behaviours,
};
pub use checkpoint::{
    CHECKPOINT_DIR, CHECKPOINT_FILE, CheckpointHeader, config_hash, find_checkpoint, read_header,
};
pub use config::{DEFAULTS, ExperimentConfig, OutputSection, TransferSection};
pub use error::ExperimentError;
pub use folder::{
    CONFIG_FILE, DONE_FILE, EPISODES_FILE, EPISODES_HEADER, Existing, Found, GRAPH_FILE,
    GRAPH_SVG_FILE, METRICS_FILE, RunFolder, TIMING_FILE,
};
pub use lock::LOCK_FILE;
pub use matrix::{Axis, AxisValue, Cell, MATRIX_REPORT_FILE, Matrix, SlurmSection};
pub use matrix_report::{
    CellSummary, matrix_report_markdown, summarize_matrix, write_matrix_report,
};
pub use mead_agents::{DREAMER_DIR, MODEL_DIR, PPO_DIR};
pub use object_map::{MAP_ACCURACY_FILE, MAP_CURVE_FILE, MapReport, OBJECT_MAP_DIR, learned_map};
pub use plot::{Curve, comparison_svg, learning_curve_svg, mean_and_ci, transfer_svg};
pub use provenance::{PROVENANCE_FILE, Provenance, read_provenance};
pub use report::{Summary, report_markdown, report_table, summarize};
pub use run::{
    CURVE_FILE, MetricsLine, RunOptions, read_curve, run_experiment, run_seed, write_learning_curve,
};
pub use tensorboard::{EventFile, TENSORBOARD_FILE, write_event_file};
pub use timing::{TimingLine, read_timing};
pub use transfer_report::{
    TRANSFER_SVG_FILE, TransferSummary, summarize_transfer, transfer_table, write_transfer_svg,
};
