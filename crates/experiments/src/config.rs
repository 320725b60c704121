//! Experiment configs: an experiment file, then `--set` overrides, over the crates' own
//! defaults. Each section is the config type of the crate that owns it, refusing unknown keys
//! and checked by its own `validate`; a bad key or value is refused with the key named,
//! before any work starts.

use std::path::{Path, PathBuf};

use mead_abstraction::ConfigError;
use mead_abstraction::config::{check_count, check_probability};
use mead_agents::AgentsConfig;
use mead_envs::{EnvConfig, RegistryError};
use mead_low_level::{BehaviourKind, BehavioursConfig, MapConfig, MapKind};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::ExperimentError;

/// Every setting with its meaning: `configs/defaults.toml`, which a test checks equals the
/// crates' defaults ([`ExperimentConfig::default`]).
pub const DEFAULTS: &str = include_str!("../../../configs/defaults.toml");

/// A resolved experiment config: each section is the config type of the crate that owns
/// it.
///
/// The agent's sections (`[agent]`, `[mcts]`, `[dijkstra]`, `[model]`, `[count]`, `[ppo]`)
/// are [`AgentsConfig`]'s, written at the top level of the file beside this type's own keys:
/// read a config with [`load`](Self::load) or [`from_str_with`](Self::from_str_with) and
/// write it with [`to_toml`](Self::to_toml), which place them. (serde alone sees this type's
/// own keys only: `agents` is skipped.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The run's name (results in `runs/<name>/<seed>/`).
    pub name: String,
    /// The task id (`mead_envs::tasks()`, or `crafting/custom` with `[env] spawn_file`).
    pub task: String,
    /// The seeds, one process each.
    pub seeds: Vec<u64>,
    /// What is written besides the metrics.
    pub output: OutputSection,
    /// The environment: the real game's bridge, behaviour items, a world of your own.
    pub env: EnvConfig,
    /// The behaviours' low-level policies: scripted, or learned first.
    pub behaviours: BehavioursConfig,
    /// The object map: hand-crafted, or learned first.
    #[serde(skip_serializing_if = "MapConfig::is_default")]
    pub map: MapConfig,
    /// Transfer: the pre-training stage this run fine-tunes from (none: from scratch).
    #[serde(skip_serializing_if = "TransferSection::is_empty")]
    pub transfer: TransferSection,
    /// The agent: which one, its schedule and its components.
    #[serde(skip)]
    pub agents: AgentsConfig,
}

impl Default for ExperimentConfig {
    /// No name or task yet, seeds 0, 1 and 2, and every section's own defaults.
    fn default() -> Self {
        Self {
            name: String::new(),
            task: String::new(),
            seeds: vec![0, 1, 2],
            output: OutputSection::default(),
            env: EnvConfig::default(),
            behaviours: BehavioursConfig::default(),
            map: MapConfig::default(),
            transfer: TransferSection::default(),
            agents: AgentsConfig::default(),
        }
    }
}

/// `[transfer]`: fine-tune from a pre-training stage.
///
/// The stage is an experiment file of its own (its task, frames and agent); it is run once
/// per seed into its own run folder (`runs/<its name>/<seed>/`), which every run naming the
/// same file shares, and is never recomputed: a finished stage is reused, a stopped one
/// continued, one with another config refused. This run then starts from the stage's last
/// checkpoint (its transitions and model), evaluates it before any new data (round 0, the
/// zero-shot point) and goes on learning on its own task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransferSection {
    /// The pre-training experiment file (relative to this file).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pretrain: Option<PathBuf>,
}

impl TransferSection {
    /// Whether it names no stage (a run from scratch).
    pub fn is_empty(&self) -> bool {
        self.pretrain.is_none()
    }
}

/// `[output]`: what a run writes besides its metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSection {
    /// The world graph keeps edges with f(X, b) above this (0.5).
    pub graph_threshold: f64,
    /// The world graph stops growing at this many states (200).
    pub graph_max_nodes: usize,
    /// The world graph starts from the first two states of this many fresh evaluation
    /// episodes (4).
    pub graph_episodes: usize,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            graph_threshold: 0.5,
            graph_max_nodes: 200,
            graph_episodes: 4,
        }
    }
}

impl OutputSection {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_probability("graph_threshold", self.graph_threshold)?;
        check_count("graph_max_nodes", self.graph_max_nodes as u64, 1, 1_000_000)?;
        check_count("graph_episodes", self.graph_episodes as u64, 1, 1000)
    }
}

/// Merges `top` into `base`, table by table; any other value of `top` replaces `base`'s.
fn merge(base: &mut Table, top: Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(slot)), Value::Table(inner)) => merge(slot, inner),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Parses one `--set key=value` (the value in TOML syntax; bare words are strings).
fn parse_set(set: &str) -> Result<Table, ExperimentError> {
    let bad = |message: &str| ExperimentError::Parse {
        origin: format!("--set {set}"),
        message: message.to_owned(),
    };
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| bad("expected key=value, e.g. agent.k=16"))?;
    let value: Value = match toml::from_str::<Table>(&format!("v = {raw}")) {
        Ok(t) => t["v"].clone(),
        Err(_) => Value::String(raw.trim().to_owned()),
    };
    let mut out = value;
    for part in key.trim().split('.').rev() {
        if part.is_empty() {
            return Err(bad("empty key part"));
        }
        let mut t = Table::new();
        t.insert(part.to_owned(), out);
        out = Value::Table(t);
    }
    match out {
        Value::Table(t) => Ok(t),
        _ => Err(bad("empty key")),
    }
}

/// The value a table describes; a key it does not have, or a value of the wrong type, is
/// refused with the key's path.
fn read<T: serde::de::DeserializeOwned>(table: Table, origin: &str) -> Result<T, ExperimentError> {
    serde_path_to_error::deserialize(table).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = inner.message().to_owned();
        ExperimentError::Parse {
            origin: origin.to_owned(),
            message: if path == "." || path.is_empty() {
                message
            } else {
                format!("`{path}`: {message}")
            },
        }
    })
}

/// A value's serialization as a table.
fn table_of(value: &impl Serialize) -> Table {
    match Value::try_from(value) {
        Ok(Value::Table(t)) => t,
        _ => unreachable!("a config serializes to a table"),
    }
}

/// The config a table describes: the agent's sections (the keys of [`AgentsConfig`]) go to
/// it, the rest to the experiment's own keys.
fn deserialize(table: &Table, origin: &str) -> Result<ExperimentConfig, ExperimentError> {
    let (agents, own): (Table, Table) = table
        .clone()
        .into_iter()
        .partition(|(key, _)| AgentsConfig::SECTIONS.contains(&key.as_str()));
    let mut config: ExperimentConfig = read(own, origin)?;
    config.agents = read(agents, origin)?;
    Ok(config)
}

impl ExperimentConfig {
    /// The experiment file at `path`, then the `--set` overrides. Relative paths the file
    /// names (`env.spawn_file`, `env.recipes_file`) are relative to the file.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Io {
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new(""));
        Self::parse(&text, &path.display().to_string(), sets, base)
    }

    /// An experiment config given as text (named `origin` in errors), then the `--set`
    /// overrides; relative paths are relative to the current folder.
    pub fn from_str_with(
        text: &str,
        origin: &str,
        sets: &[String],
    ) -> Result<Self, ExperimentError> {
        Self::parse(text, origin, sets, Path::new(""))
    }

    /// Reads `text` over the defaults, then each override over that. Every layer is merged
    /// onto the whole defaults table, so a section written in part (`[ppo.learner]` with one
    /// key) keeps the defaults of the section that embeds it for the keys it leaves out.
    fn parse(
        text: &str,
        origin: &str,
        sets: &[String],
        base: &Path,
    ) -> Result<Self, ExperimentError> {
        let file: Table = toml::from_str(text).map_err(|e| ExperimentError::Parse {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let mut table = Self::default().to_table();
        merge(&mut table, file);
        let mut config = deserialize(&table, origin)?;
        for set in sets {
            merge(&mut table, parse_set(set)?);
            config = deserialize(&table, &format!("--set {set}"))?;
        }
        for file in [
            &mut config.env.spawn_file,
            &mut config.env.recipes_file,
            &mut config.transfer.pretrain,
        ]
        .into_iter()
        .flatten()
        {
            if file.is_relative() {
                *file = base.join(&*file);
            }
        }
        config.validate().map_err(|error| ExperimentError::Config {
            origin: if sets.is_empty() {
                origin.to_owned()
            } else {
                format!("{origin} with {}", sets.join(" "))
            },
            error,
        })?;
        Ok(config)
    }

    /// Checks every section with its own `validate`, then what they ask of each other and of
    /// the task; the error names the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.trim().is_empty()
            || self.name.contains(['/', '\\'])
            || self.name.starts_with('.')
        {
            return Err(ConfigError::new(
                "name",
                "must be a non-empty folder name (no slashes)",
            ));
        }
        if self.seeds.is_empty() {
            return Err(ConfigError::new("seeds", "must name at least one seed"));
        }
        let mut sorted = self.seeds.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != self.seeds.len() {
            return Err(ConfigError::new("seeds", "must not repeat a seed"));
        }
        self.agents.validate()?;
        self.output.validate().map_err(|e| e.within("output"))?;
        self.env.validate().map_err(|e| e.within("env"))?;
        self.behaviours
            .validate()
            .map_err(|e| e.within("behaviours"))?;
        let spec = mead_envs::resolve(&self.task, &self.env).map_err(task_error)?;
        let learned = self.behaviours.kind == BehaviourKind::Learned;
        spec.check(self.env.behaviour_items, learned).map_err(|e| {
            let key = if matches!(e, RegistryError::LearnedBehaviours { .. }) {
                "behaviours.kind"
            } else {
                "env.behaviour_items"
            };
            ConfigError::new(key, e.to_string())
        })?;
        if let Some(path) = &self.behaviours.path
            && !path.join(mead_low_level::PPO_FILE).is_file()
        {
            return Err(ConfigError::new(
                "behaviours.path",
                format!(
                    "{} holds no saved behaviour policy ({})",
                    path.display(),
                    mead_low_level::PPO_FILE
                ),
            ));
        }
        self.map.validate().map_err(|e| e.within("map"))?;
        if self.map.kind == MapKind::Learned {
            spec.check_learned_map()
                .map_err(|e| ConfigError::new("map.kind", e.to_string()))?;
            if let Some(id) = &self.map.data_task {
                mead_envs::lookup(id)
                    .and_then(|data| data.map_data_task())
                    .map_err(|e| ConfigError::new("map.data_task", e.to_string()))?;
            } else if self.map.path.is_none() {
                spec.map_data_task()
                    .map_err(|e| ConfigError::new("map.kind", e.to_string()))?;
            }
            if let Some(path) = &self.map.path
                && !path.join(mead_low_level::map_learning::MAP_FILE).is_file()
            {
                return Err(ConfigError::new(
                    "map.path",
                    format!(
                        "{} holds no saved object map ({})",
                        path.display(),
                        mead_low_level::map_learning::MAP_FILE
                    ),
                ));
            }
        }
        if let Some(file) = &self.transfer.pretrain
            && !file.is_file()
        {
            return Err(ConfigError::new(
                "transfer.pretrain",
                format!("{} is not a file", file.display()),
            ));
        }
        if self.env.behaviour_items == 2 && self.agents.agent.kind == "ppo" {
            return Err(ConfigError::new(
                "env.behaviour_items",
                "is 2, but the PPO baseline acts through single-item behaviours",
            ));
        }
        Ok(())
    }

    /// The whole config as one table: its own keys and the agent's sections.
    pub fn to_table(&self) -> Table {
        let mut table = table_of(self);
        table.extend(table_of(&self.agents));
        table
    }

    /// The resolved config as TOML (saved next to the results).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).expect("a config serializes")
    }

    /// Where the run folder of `seed` is under `out`: `<out>/<name>/<seed>`.
    pub fn seed_dir(&self, out: &Path, seed: u64) -> PathBuf {
        out.join(&self.name).join(seed.to_string())
    }
}

/// A task that does not resolve, as the key at fault.
fn task_error(e: RegistryError) -> ConfigError {
    let key = match e {
        RegistryError::TaskFile(_) => "env.spawn_file",
        RegistryError::SpawnFile { .. } => "env.spawn_file",
        _ => "task",
    };
    ConfigError::new(key, e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str, sets: &[&str]) -> Result<ExperimentConfig, ExperimentError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        ExperimentConfig::from_str_with(text, "test.toml", &sets)
    }

    const MINIMAL: &str = "name = \"fw\"\ntask = \"minihack/freeze-wand\"\nseeds = [0]\n";

    #[test]
    fn the_defaults_file_is_the_crates_defaults_key_for_key() {
        let file: Table = toml::from_str(DEFAULTS).unwrap();
        let parsed = deserialize(&file, "configs/defaults.toml").unwrap();
        let defaults = ExperimentConfig::default();
        assert_eq!(
            parsed, defaults,
            "configs/defaults.toml differs from the crates' defaults"
        );
        // Every key the defaults have is written in the file (Option fields left out).
        let all = defaults.to_table();
        fn missing(all: &Table, file: &Table, path: &str, out: &mut Vec<String>) {
            for (key, value) in all {
                let here = format!("{path}{key}");
                match (value, file.get(key)) {
                    (Value::Table(inner), Some(Value::Table(f))) => {
                        missing(inner, f, &format!("{here}."), out)
                    }
                    (_, None) => out.push(here),
                    _ => {}
                }
            }
        }
        let mut absent = Vec::new();
        missing(&all, &file, "", &mut absent);
        assert!(
            absent.is_empty(),
            "keys missing from configs/defaults.toml: {absent:?}"
        );
    }

    #[test]
    fn the_defaults_are_the_papers_values() {
        let a = load(MINIMAL, &[]).unwrap().agents;
        assert_eq!(
            (a.agent.frames_per_round, a.agent.k, a.agent.eval_episodes),
            (2500, 8, 100)
        );
        assert_eq!((a.mcts.simulations, a.mcts.depth), (16, 4));
        assert_eq!((a.mcts.valid_edge, a.mcts.random_behaviour), (0.5, 0.2));
        assert_eq!((a.dijkstra.min_prob, a.dijkstra.max_expansions), (0.1, 100));
        assert_eq!(
            (a.model.learning_rate, a.model.adam_eps, a.model.max_batch),
            (1e-4, 1e-8, 2048)
        );
        assert_eq!(a.model.min_steps, 2500);
    }

    #[test]
    fn overrides_apply_in_order() {
        let c = load(
            &format!("{MINIMAL}[agent]\nk = 16\n"),
            &["agent.k=4", "model.identity_embedding=trainable_random"],
        )
        .unwrap();
        assert_eq!(c.agents.agent.k, 4);
        assert_eq!(
            c.agents.model.identity_embedding,
            mead_world_model::IdentityEmbeddingKind::TrainableRandom
        );
        let c = load(MINIMAL, &["mcts.exploration=2"]).unwrap();
        assert_eq!(c.agents.mcts.exploration, 2.0);
    }

    #[test]
    fn unknown_keys_are_refused_with_their_path() {
        let err = load(&format!("{MINIMAL}[agent]\nframes = 5\n"), &[])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("agent.frames") || err.contains("`frames`"),
            "{err}"
        );
        assert!(err.starts_with("test.toml"), "{err}");
        let err = load(MINIMAL, &["mcts.sims=3"]).unwrap_err().to_string();
        assert!(
            err.contains("sims") && err.contains("--set mcts.sims=3"),
            "{err}"
        );
        let err = load(&format!("{MINIMAL}nmae = \"x\"\n"), &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("nmae"), "{err}");
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let cases = [
            ("agent.k=0", "agent.k"),
            ("mcts.valid_edge=1.5", "mcts.valid_edge"),
            ("mcts.epsilon=5", "mcts.epsilon"),
            ("agent.eval_episodes=0", "agent.eval_episodes"),
            ("agent.model=\"transformer\"", "agent.model"),
            ("agent.total_frames=\"many\"", "agent.total_frames"),
            ("task=\"minihack/nope\"", "task"),
            ("seeds=[1, 1]", "seeds"),
            ("model.max_steps=10", "model.min_steps"),
            ("env.step_timeout_s=0", "env.step_timeout_s"),
            ("env.behaviour_items=3", "env.behaviour_items"),
            ("env.behaviour_items=2", "crafting tasks only"),
            ("env.python=\"/no/such/python\"", "env.python"),
            ("env.spawn_file=\"x.toml\"", "env.spawn_file"),
            ("agent.kind=\"muzero\"", "agent.kind"),
            ("agent.reward=\"count\"", "agent.reward"),
            ("agent.reward=\"bonus\"", "agent.reward"),
            ("dreamer.learner.horizon=0", "dreamer.learner.horizon"),
            (
                "dreamer.learner.encoder.heads=3",
                "dreamer.learner.encoder.heads",
            ),
            ("ppo.num_envs=0", "ppo.num_envs"),
            ("ppo.learner.gamma=1.5", "ppo.learner.gamma"),
            ("ppo.learner.learning_rate=0", "ppo.learner.learning_rate"),
            (
                "ppo.learner.network.set_attention.heads=3",
                "ppo.learner.network.set_attention.heads",
            ),
            ("ppo.learner.n_minibatches=7", "ppo.learner.n_minibatches"),
            ("behaviours.kind=\"random\"", "behaviours.kind"),
            ("behaviours.frames=0", "behaviours.frames"),
            ("behaviours.follow_through=2", "behaviours.follow_through"),
            ("behaviours.possible_rate=0", "behaviours.possible_rate"),
            (
                "behaviours.ppo.n_minibatches=7",
                "behaviours.ppo.n_minibatches",
            ),
            (
                "behaviours.ppo.hidden_sizes=[0]",
                "behaviours.ppo.hidden_sizes",
            ),
            ("output.graph_max_nodes=0", "output.graph_max_nodes"),
        ];
        for (set, key) in cases {
            let err = load(MINIMAL, &[set]).unwrap_err().to_string();
            assert!(err.contains(key), "{set}: {err}");
        }
        let err = load("task = \"minihack/freeze-wand\"\n", &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("`name`"), "{err}");
    }

    #[test]
    fn learned_behaviours_are_refused_where_they_are_not_built() {
        assert!(load(MINIMAL, &["behaviours.kind=learned"]).is_ok());
        let crafting = "name = \"c\"\ntask = \"crafting/2-steps\"\nseeds = [0]\n";
        assert!(load(crafting, &["behaviours.kind=learned"]).is_ok());
        let err = load(
            crafting,
            &["behaviours.kind=learned", "env.behaviour_items=2"],
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("`behaviours.kind`"), "{err}");
        let real = "name = \"r\"\ntask = \"minihack-real/freeze-wand\"\nseeds = [0]\n";
        let err = load(real, &["behaviours.kind=learned"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("`behaviours.kind`"), "{err}");
    }

    #[test]
    fn the_resolved_config_round_trips() {
        let c = load(MINIMAL, &["agent.total_frames=1000"]).unwrap();
        let again = ExperimentConfig::from_str_with(&c.to_toml(), "resolved", &[]).unwrap();
        assert_eq!(c, again);
    }
}
