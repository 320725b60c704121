//! Experiment configs: the defaults file, an experiment file over it, `--set` overrides over
//! both; unknown keys and bad values are refused with the key named, before any work starts.

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Value;

use crate::ExperimentError;

/// The defaults, every field documented: `configs/defaults.toml`, built into the binary.
pub const DEFAULTS: &str = include_str!("../../../configs/defaults.toml");

/// A resolved experiment config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The run's name (results in `runs/<name>/<seed>/`).
    pub name: String,
    /// The task id.
    pub task: String,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The agent's schedule and components.
    pub agent: AgentSection,
    /// MCTS exploration.
    pub mcts: MctsSection,
    /// Dijkstra evaluation.
    pub dijkstra: DijkstraSection,
    /// The attention model.
    pub model: ModelSection,
    /// The count model.
    pub count: CountSection,
    /// What is written besides the metrics.
    pub output: OutputSection,
    /// The real game's bridge (the `minihack-real/...` tasks).
    pub env: EnvSection,
    /// The PPO baseline (`agent.kind = "ppo"`).
    pub ppo: PpoSection,
    /// The behaviours' low-level policies: scripted, or learned first.
    pub behaviours: BehavioursSection,
}

/// Where the behaviours' policies π_b come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviourKind {
    /// The hand-written policies of each environment family.
    Scripted,
    /// One goal-conditioned policy π(s, b), trained by PPO on the ±1 reward of the abstract
    /// transition before MEAD starts (paper §4.4).
    Learned,
}

/// `[behaviours]`: behaviour learning (paper App. "Learning Low Level Policies").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehavioursSection {
    /// "scripted" or "learned".
    pub kind: BehaviourKind,
    /// Primitive steps of behaviour learning, before MEAD starts.
    pub frames: u64,
    /// Environment copies trained on together.
    pub num_envs: usize,
    /// Primitive steps per copy per rollout.
    pub n_steps: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// Minibatches per pass.
    pub n_minibatches: usize,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Entropy bonus weight.
    pub ent_coef: f64,
    /// Discount per primitive step within an attempt.
    pub gamma: f64,
    /// Normalise advantages per minibatch.
    pub normalize_advantages: bool,
    /// Hidden widths of the actor and critic MLPs.
    pub hidden: Vec<usize>,
    /// Probability that the next attempt continues with the item the last success changed.
    pub follow_through: f64,
    /// Share of proposals uniform over the candidates; the rest are weighted by their kind's
    /// success so far (1 is all uniform).
    pub uniform_proposals: f64,
    /// The success rate at which a kind is proposed at full weight; rarer kinds are
    /// proposed in proportion.
    pub possible_rate: f64,
    /// Extra penalty of a failed attempt that ended the low-level episode with the task's
    /// reward (0 is the paper's ±1).
    pub ending_penalty: f64,
    /// Share of the behaviour-learning frames trained on the paper's ±1 before the ending
    /// penalty applies.
    pub ending_penalty_from: f64,
    /// Radius of the glyph crop around the hero (MiniHack).
    pub radius: u32,
    /// Act with the most probable action (true) or a sampled one.
    pub greedy: bool,
}

impl BehavioursSection {
    /// The behaviour learner's PPO config.
    pub fn ppo_config(&self) -> mead_low_level::PpoConfig {
        mead_low_level::PpoConfig {
            n_steps: self.n_steps,
            n_epochs: self.n_epochs,
            n_minibatches: self.n_minibatches,
            learning_rate: self.learning_rate,
            ent_coef: self.ent_coef,
            gamma: self.gamma,
            normalize_advantages: self.normalize_advantages,
            hidden_sizes: self.hidden.clone(),
            activation: mead_low_level::Activation::Relu,
            ..mead_low_level::PpoConfig::default()
        }
    }

    /// Checks the section; the error names the key.
    fn validate(&self) -> Result<(), (String, String)> {
        let key = |k: &str| format!("behaviours.{k}");
        if self.frames == 0 {
            return Err((key("frames"), "must be positive".into()));
        }
        if !(0.0..=1.0).contains(&self.follow_through) {
            return Err((key("follow_through"), "must be in [0, 1]".into()));
        }
        if !(0.0..=1.0).contains(&self.uniform_proposals) {
            return Err((key("uniform_proposals"), "must be in [0, 1]".into()));
        }
        if !(self.possible_rate > 0.0 && self.possible_rate <= 1.0) {
            return Err((key("possible_rate"), "must be in (0, 1]".into()));
        }
        if !(self.ending_penalty >= 0.0 && self.ending_penalty.is_finite()) {
            return Err((
                key("ending_penalty"),
                "must be finite and at least 0".into(),
            ));
        }
        if !(0.0..=1.0).contains(&self.ending_penalty_from) {
            return Err((key("ending_penalty_from"), "must be in [0, 1]".into()));
        }
        if self.radius > 20 {
            return Err((key("radius"), "must be at most 20".into()));
        }
        match self.ppo_config().validate_for(self.num_envs) {
            Ok(()) => Ok(()),
            Err(mead_low_level::PpoError::InvalidConfig { field, reason }) => {
                let field = if field == "hidden_sizes" {
                    "hidden"
                } else {
                    field
                };
                Err((key(field), reason))
            }
            Err(e) => Err((key("num_envs"), e.to_string())),
        }
    }
}

/// `[agent]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSection {
    /// "mead" or "ppo".
    pub kind: AgentKind,
    /// Exploration frames in all.
    pub total_frames: u64,
    /// Frames between two fits.
    pub frames_per_round: u64,
    /// Evaluation episodes per round.
    pub eval_episodes: usize,
    /// The max-k Ab-MDP's k.
    pub k: u32,
    /// "attention" or "count".
    pub model: ModelKind,
    /// "mcts" or "random".
    pub explorer: ExplorerChoice,
    /// Weight of the model against the evaluation episode's own outcomes (0: off).
    pub episode_memory: f64,
}

/// Which agent runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentKind {
    /// MEAD (`[mcts]`, `[dijkstra]`, `[model]` or `[count]` apply).
    Mead,
    /// The model-free PPO baseline on the Ab-MDP (`[ppo]` applies).
    Ppo,
}

/// `[ppo]`: the PPO baseline's learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoSection {
    /// Environment copies trained on together.
    pub num_envs: usize,
    /// Abstract steps per copy per rollout.
    pub n_steps: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// Minibatches per pass.
    pub n_minibatches: usize,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Adam's epsilon.
    pub adam_eps: f64,
    /// Discount γ per abstract step.
    pub gamma: f64,
    /// GAE's λ.
    pub gae_lambda: f64,
    /// Clip range of the surrogate (and value) objective.
    pub clip_coef: f64,
    /// Entropy bonus weight.
    pub ent_coef: f64,
    /// Value loss weight.
    pub vf_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Item slots of the observation.
    pub max_items: usize,
    /// Identity embedding width.
    pub identity_dim: usize,
    /// Encoder width.
    pub d_model: usize,
    /// Attention heads.
    pub heads: usize,
    /// Encoder layers.
    pub layers: usize,
    /// Feed-forward width.
    pub ff_dim: usize,
    /// Evaluate greedily (true) or by sampling the policy (false).
    pub eval_greedy: bool,
}

impl PpoSection {
    /// The learner's config.
    pub fn ppo_config(&self) -> mead_low_level::PpoConfig {
        mead_low_level::PpoConfig {
            n_steps: self.n_steps,
            gamma: self.gamma,
            gae_lambda: self.gae_lambda,
            n_epochs: self.n_epochs,
            n_minibatches: self.n_minibatches,
            clip_coef: self.clip_coef,
            vf_coef: self.vf_coef,
            ent_coef: self.ent_coef,
            learning_rate: self.learning_rate,
            adam_eps: self.adam_eps as f32,
            max_grad_norm: Some(self.max_grad_norm),
            network: mead_low_level::Network::SetAttention(mead_low_level::SetAttentionConfig {
                slots: self.max_items,
                d_model: self.d_model,
                heads: self.heads,
                layers: self.layers,
                ff_dim: self.ff_dim,
            }),
            ..mead_low_level::PpoConfig::default()
        }
    }

    /// Checks the section; the error names the key.
    fn validate(&self) -> Result<(), (String, String)> {
        for (key, v) in [
            ("num_envs", self.num_envs),
            ("max_items", self.max_items),
            ("identity_dim", self.identity_dim),
        ] {
            if v == 0 {
                return Err((format!("ppo.{key}"), "must be positive".into()));
            }
        }
        match self.ppo_config().validate_for(self.num_envs) {
            Ok(()) => Ok(()),
            Err(mead_low_level::PpoError::InvalidConfig { field, reason }) => {
                let key = match field {
                    "network.slots" => "max_items",
                    other => other.strip_prefix("network.").unwrap_or(other),
                };
                Err((format!("ppo.{key}"), reason))
            }
            Err(e) => Err(("ppo".into(), e.to_string())),
        }
    }
}

/// The success model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The discriminative attention model.
    Attention,
    /// The non-parametric count model.
    Count,
}

/// The exploration strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExplorerChoice {
    /// Count-based MCTS.
    Mcts,
    /// Uniformly random behaviours.
    Random,
}

/// `[mcts]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MctsSection {
    /// Simulations per decision.
    pub simulations: usize,
    /// Search depth.
    pub depth: usize,
    /// Valid-edge threshold.
    pub valid_edge: f64,
    /// Random-behaviour probability.
    pub random_behaviour: f64,
    /// ε of the intrinsic reward.
    pub epsilon: f64,
    /// UCT constant.
    pub exploration: f64,
}

/// `[dijkstra]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DijkstraSection {
    /// The probability cut-off.
    pub min_prob: f64,
    /// Expansions per plan.
    pub max_expansions: usize,
}

/// `[model]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// MLP hidden width.
    pub hidden: usize,
    /// Key/query/value width.
    pub key_dim: usize,
    /// Adam's learning rate.
    pub learning_rate: f64,
    /// Adam's epsilon.
    pub adam_eps: f64,
    /// Batch size at most.
    pub max_batch: usize,
    /// Steps per fit at least.
    pub min_steps: u64,
    /// Steps per fit at most.
    pub max_steps: u64,
    /// Target running accuracy.
    pub target_accuracy: f64,
    /// "text" or "random".
    pub identity: IdentityChoice,
    /// Identity embedding width.
    pub identity_dim: usize,
    /// Weight of a description's last word in the text embedding (1: a plain mean).
    pub identity_head_weight: f64,
    /// ε of the soft targets.
    pub rho_epsilon: f64,
}

/// How identities are embedded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IdentityChoice {
    /// Frozen, text-derived.
    Text,
    /// Random and trainable.
    Random,
}

/// `[count]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountSection {
    /// ε of ρ.
    pub rho_epsilon: f64,
    /// f of an (X, b) pair never seen.
    pub unseen: f64,
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// World-graph edge threshold.
    pub graph_threshold: f64,
    /// World-graph size limit.
    pub graph_max_nodes: usize,
}

/// `[env]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSection {
    /// The Python with `nle` and `minihack`; empty finds one.
    pub python: String,
    /// Seconds the bridge may take to start the game.
    pub start_timeout_s: f64,
    /// Seconds one reset or step may take before the episode counts as lost.
    pub step_timeout_s: f64,
    /// Items one behaviour changes: 1 (the paper's default) or 2 (paper App. "Multi-Item
    /// Behaviours"; scripted for the crafting tasks only).
    pub behaviour_items: u8,
}

impl EnvSection {
    /// The bridge settings.
    pub fn bridge(&self) -> mead_envs::minihack::nle::NleConfig {
        mead_envs::minihack::nle::NleConfig {
            python: (!self.python.is_empty()).then(|| self.python.clone().into()),
            start_timeout: std::time::Duration::from_secs_f64(self.start_timeout_s),
            step_timeout: std::time::Duration::from_secs_f64(self.step_timeout_s),
            ..Default::default()
        }
    }
}

/// Overlays `top` on `base`, table by table; a key of `top` that `base` lacks is an error
/// naming its path.
fn overlay(base: &mut Value, top: Value, path: &str, source: &str) -> Result<(), ExperimentError> {
    match (base, top) {
        (Value::Table(base), Value::Table(top)) => {
            for (key, value) in top {
                let key_path = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                match base.get_mut(&key) {
                    Some(slot) => overlay(slot, value, &key_path, source)?,
                    None => {
                        return Err(ExperimentError::Config(format!(
                            "{source}: unknown key `{key_path}` (see configs/defaults.toml for every key)"
                        )));
                    }
                }
            }
            Ok(())
        }
        (slot, value) => {
            if std::mem::discriminant(slot) != std::mem::discriminant(&value)
                && !matches!((&*slot, &value), (Value::Float(_), Value::Integer(_)))
            {
                return Err(ExperimentError::Config(format!(
                    "{source}: `{path}` must be {}, not {}",
                    slot.type_str(),
                    value.type_str()
                )));
            }
            *slot = match (&*slot, value) {
                (Value::Float(_), Value::Integer(i)) => Value::Float(i as f64),
                (_, v) => v,
            };
            Ok(())
        }
    }
}

/// Parses one `--set key=value` (the value in TOML syntax; bare words are strings).
fn parse_set(set: &str) -> Result<Value, ExperimentError> {
    let (key, raw) = set.split_once('=').ok_or_else(|| {
        ExperimentError::Config(format!(
            "--set {set:?}: expected key=value, e.g. agent.k=16"
        ))
    })?;
    let key = key.trim();
    let value: Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(t) => t["v"].clone(),
        Err(_) => Value::String(raw.trim().to_owned()),
    };
    let mut out = value;
    for part in key.split('.').rev() {
        if part.is_empty() {
            return Err(ExperimentError::Config(format!(
                "--set {set:?}: empty key part"
            )));
        }
        let mut t = toml::Table::new();
        t.insert(part.to_owned(), out);
        out = Value::Table(t);
    }
    Ok(out)
}

impl ExperimentConfig {
    /// The defaults, the experiment file at `path`, then the `--set` overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ExperimentError::Config(format!("cannot read config {}: {e}", path.display()))
        })?;
        Self::from_str_with(&text, &path.display().to_string(), sets)
    }

    /// The defaults, an experiment config given as text (named `source` in errors), then the
    /// `--set` overrides.
    pub fn from_str_with(
        text: &str,
        source: &str,
        sets: &[String],
    ) -> Result<Self, ExperimentError> {
        let mut merged: Value = toml::from_str::<toml::Table>(DEFAULTS)
            .map(Value::Table)
            .map_err(|e| ExperimentError::Config(format!("configs/defaults.toml: {e}")))?;
        let file: toml::Table =
            toml::from_str(text).map_err(|e| ExperimentError::Config(format!("{source}: {e}")))?;
        overlay(&mut merged, Value::Table(file), "", source)?;
        for set in sets {
            overlay(&mut merged, parse_set(set)?, "", &format!("--set {set}"))?;
        }
        let config: ExperimentConfig = merged
            .try_into()
            .map_err(|e| ExperimentError::Config(format!("{source}: {e}")))?;
        config.validate(source)?;
        Ok(config)
    }

    /// Checks every value's range.
    pub fn validate(&self, source: &str) -> Result<(), ExperimentError> {
        let bad =
            |key: &str, why: &str| Err(ExperimentError::Config(format!("{source}: `{key}` {why}")));
        let prob = |x: f64| (0.0..=1.0).contains(&x);
        if self.name.trim().is_empty()
            || self.name.contains(['/', '\\'])
            || self.name.starts_with('.')
        {
            return bad("name", "must be a non-empty folder name (no slashes)");
        }
        if mead_envs::lookup(&self.task).is_err() {
            let known: Vec<String> = mead_envs::tasks().into_iter().map(|t| t.id).collect();
            return bad(
                "task",
                &format!("{:?} is not a task; known: {}", self.task, known.join(", ")),
            );
        }
        if self.seeds.is_empty() {
            return bad("seeds", "must name at least one seed");
        }
        let mut sorted = self.seeds.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != self.seeds.len() {
            return bad("seeds", "must not repeat a seed");
        }
        let a = &self.agent;
        if a.total_frames == 0 {
            return bad("agent.total_frames", "must be positive");
        }
        if a.frames_per_round == 0 {
            return bad("agent.frames_per_round", "must be positive");
        }
        if a.k == 0 {
            return bad("agent.k", "must be at least 1");
        }
        let m = &self.mcts;
        if m.simulations == 0 {
            return bad("mcts.simulations", "must be positive");
        }
        if m.depth == 0 {
            return bad("mcts.depth", "must be positive");
        }
        for (key, v) in [
            ("mcts.valid_edge", m.valid_edge),
            ("mcts.random_behaviour", m.random_behaviour),
            ("dijkstra.min_prob", self.dijkstra.min_prob),
            ("model.target_accuracy", self.model.target_accuracy),
            ("output.graph_threshold", self.output.graph_threshold),
            ("count.unseen", self.count.unseen),
        ] {
            if !prob(v) {
                return bad(key, "must be in [0, 1]");
            }
        }
        for (key, v) in [
            ("mcts.epsilon", m.epsilon),
            ("model.learning_rate", self.model.learning_rate),
            ("model.adam_eps", self.model.adam_eps),
            ("model.rho_epsilon", self.model.rho_epsilon),
            ("count.rho_epsilon", self.count.rho_epsilon),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(key, "must be a positive number");
            }
        }
        if !(a.episode_memory >= 0.0 && a.episode_memory.is_finite()) {
            return bad("agent.episode_memory", "must be a non-negative number");
        }
        if !(self.model.identity_head_weight > 0.0 && self.model.identity_head_weight.is_finite()) {
            return bad("model.identity_head_weight", "must be a positive number");
        }
        for (key, v) in [
            ("env.start_timeout_s", self.env.start_timeout_s),
            ("env.step_timeout_s", self.env.step_timeout_s),
        ] {
            if !(v > 0.0 && v <= 86_400.0) {
                return bad(key, "must be a number of seconds in (0, 86400]");
            }
        }
        if !(1..=2).contains(&self.env.behaviour_items) {
            return bad("env.behaviour_items", "must be 1 or 2");
        }
        if self.env.behaviour_items == 2 && self.agent.kind == AgentKind::Ppo {
            return bad(
                "env.behaviour_items",
                "is 2, but the PPO baseline acts through single-item behaviours",
            );
        }
        if self.env.behaviour_items == 2 && !self.task.starts_with("crafting/") {
            return bad(
                "env.behaviour_items",
                "is 2, but two-item behaviours are scripted only for the crafting tasks",
            );
        }
        if !self.env.python.is_empty() && !Path::new(&self.env.python).exists() {
            return bad(
                "env.python",
                &format!("names {:?}, which does not exist", self.env.python),
            );
        }
        if !(m.exploration >= 0.0 && m.exploration.is_finite()) {
            return bad("mcts.exploration", "must be a non-negative number");
        }
        let md = &self.model;
        for (key, v) in [
            ("model.hidden", md.hidden),
            ("model.key_dim", md.key_dim),
            ("model.max_batch", md.max_batch),
            ("model.identity_dim", md.identity_dim),
            ("dijkstra.max_expansions", self.dijkstra.max_expansions),
            ("output.graph_max_nodes", self.output.graph_max_nodes),
        ] {
            if v == 0 {
                return bad(key, "must be positive");
            }
        }
        if md.max_steps < md.min_steps {
            return bad("model.max_steps", "must be at least model.min_steps");
        }
        if let Err((key, why)) = self.ppo.validate() {
            return bad(&key, &why);
        }
        if let Err((key, why)) = self.behaviours.validate() {
            return bad(&key, &why);
        }
        if self.behaviours.kind == BehaviourKind::Learned {
            if !self.task.starts_with("minihack/") {
                return bad(
                    "behaviours.kind",
                    "is \"learned\", but behaviours are learned for the MiniHack-lite tasks (minihack/...) only",
                );
            }
            if self.agent.kind != AgentKind::Mead {
                return bad(
                    "behaviours.kind",
                    "is \"learned\", but only MEAD (agent.kind = \"mead\") runs on learned behaviours",
                );
            }
        }
        Ok(())
    }

    /// The resolved config as TOML (saved next to the results).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a config serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str, sets: &[&str]) -> Result<ExperimentConfig, ExperimentError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        ExperimentConfig::from_str_with(text, "test.toml", &sets)
    }

    const MINIMAL: &str = "name = \"fw\"\ntask = \"minihack/freeze-wand\"\n";

    #[test]
    fn the_defaults_are_the_papers_values() {
        let c = load(MINIMAL, &[]).unwrap();
        assert_eq!(
            (c.agent.frames_per_round, c.agent.k, c.agent.eval_episodes),
            (2500, 8, 100)
        );
        assert_eq!((c.mcts.simulations, c.mcts.depth), (16, 4));
        assert_eq!((c.mcts.valid_edge, c.mcts.random_behaviour), (0.5, 0.2));
        assert_eq!((c.dijkstra.min_prob, c.dijkstra.max_expansions), (0.1, 100));
        assert_eq!(
            (c.model.learning_rate, c.model.adam_eps, c.model.max_batch),
            (1e-4, 1e-8, 2048)
        );
        assert_eq!(c.model.min_steps, 2500);
    }

    #[test]
    fn overrides_apply_in_order() {
        let c = load(
            &format!("{MINIMAL}[agent]\nk = 16\n"),
            &["agent.k=4", "model.identity=random"],
        )
        .unwrap();
        assert_eq!(c.agent.k, 4);
        assert_eq!(c.model.identity, IdentityChoice::Random);
        let c = load(MINIMAL, &["mcts.exploration=2"]).unwrap();
        assert_eq!(c.mcts.exploration, 2.0);
    }

    #[test]
    fn unknown_keys_are_refused_with_their_path() {
        let err = load(&format!("{MINIMAL}[agent]\nframes = 5\n"), &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("`agent.frames`"), "{err}");
        let err = load(MINIMAL, &["mcts.sims=3"]).unwrap_err().to_string();
        assert!(err.contains("`mcts.sims`"), "{err}");
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let cases = [
            ("agent.k=0", "`agent.k`"),
            ("mcts.valid_edge=1.5", "`mcts.valid_edge`"),
            ("agent.model=\"transformer\"", "agent"),
            ("agent.total_frames=\"many\"", "`agent.total_frames`"),
            ("task=\"minihack/nope\"", "`task`"),
            ("seeds=[1, 1]", "`seeds`"),
            ("model.max_steps=10", "`model.max_steps`"),
            ("env.step_timeout_s=0", "`env.step_timeout_s`"),
            ("env.behaviour_items=3", "`env.behaviour_items`"),
            (
                "env.behaviour_items=2",
                "scripted only for the crafting tasks",
            ),
            ("env.python=\"/no/such/python\"", "`env.python`"),
            ("agent.kind=\"dreamer\"", "agent"),
            ("ppo.num_envs=0", "`ppo.num_envs`"),
            ("ppo.gamma=1.5", "`ppo.gamma`"),
            ("ppo.learning_rate=0", "`ppo.learning_rate`"),
            ("ppo.heads=3", "`ppo.heads`"),
            ("ppo.n_minibatches=7", "`ppo.n_minibatches`"),
            ("ppo.max_items=0", "`ppo.max_items`"),
            ("behaviours.kind=\"random\"", "behaviours"),
            ("behaviours.frames=0", "`behaviours.frames`"),
            ("behaviours.follow_through=2", "`behaviours.follow_through`"),
            (
                "behaviours.uniform_proposals=-1",
                "`behaviours.uniform_proposals`",
            ),
            ("behaviours.possible_rate=0", "`behaviours.possible_rate`"),
            (
                "behaviours.ending_penalty=-1",
                "`behaviours.ending_penalty`",
            ),
            (
                "behaviours.ending_penalty_from=2",
                "`behaviours.ending_penalty_from`",
            ),
            ("behaviours.n_minibatches=7", "`behaviours.n_minibatches`"),
            ("behaviours.hidden=[0]", "`behaviours.hidden`"),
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
        let crafting = "name = \"c\"\ntask = \"crafting/2-steps\"\n";
        let err = load(crafting, &["behaviours.kind=learned"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`behaviours.kind`") && err.contains("MiniHack-lite"),
            "{err}"
        );
        let err = load(MINIMAL, &["behaviours.kind=learned", "agent.kind=ppo"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("only MEAD"), "{err}");
    }

    #[test]
    fn the_resolved_config_round_trips() {
        let c = load(MINIMAL, &["agent.total_frames=1000"]).unwrap();
        let again = ExperimentConfig::from_str_with(&c.to_toml(), "resolved", &[]).unwrap();
        assert_eq!(c, again);
    }
}
