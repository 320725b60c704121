//! PPO's hyper-parameters, with CleanRL's `ppo.py` values as defaults.

use mead_abstraction::ConfigError;
use mead_abstraction::config::{check_count, check_number, check_positive, check_probability};
use serde::{Deserialize, Serialize};

use crate::PpoError;

/// The nonlinearity between hidden layers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// tanh, the usual choice for PPO's small MLPs (the default).
    #[default]
    Tanh,
    /// max(0, x).
    Relu,
}

/// The actor-critic network.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Network {
    /// Two MLPs over the flat observation, of widths [`PpoConfig::hidden_sizes`] with
    /// [`PpoConfig::activation`] (the default).
    #[default]
    Mlp,
    /// A masked self-attention encoder over the observation read as a padded set of items
    /// (see [`SetAttentionConfig`]).
    SetAttention(SetAttentionConfig),
}

/// The set-attention actor-critic: the observation is `slots` item vectors of equal width
/// `obs_dim / slots`, each ending in a presence flag (1 for an item, 0 for a padding slot),
/// and the actions are the `(slot, choice)` pairs, action `slot × (num_actions / slots) +
/// choice`.
///
/// Each item vector goes through a linear embedding plus a learned slot (positional)
/// embedding, then `layers` pre-norm transformer encoder layers (multi-head self-attention
/// in which padding slots are masked out as keys, and a ReLU feed-forward block, each with a
/// residual connection), then a final layer norm. The actor gives each slot's
/// `num_actions / slots` logits from its encoding with one shared linear layer; the critic
/// reads the mean of the encodings of the present items through a ReLU MLP of width
/// `d_model`. [`PpoConfig::hidden_sizes`] and [`PpoConfig::activation`] do not apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SetAttentionConfig {
    /// The number of item slots N (default 16).
    pub slots: usize,
    /// The width of the item encodings (default 64).
    pub d_model: usize,
    /// Attention heads; must divide `d_model` (default 4).
    pub heads: usize,
    /// Encoder layers (default 2).
    pub layers: usize,
    /// The hidden width of each layer's feed-forward block (default 128).
    pub ff_dim: usize,
}

impl Default for SetAttentionConfig {
    fn default() -> Self {
        Self {
            slots: 16,
            d_model: 64,
            heads: 4,
            layers: 2,
            ff_dim: 128,
        }
    }
}

impl SetAttentionConfig {
    /// Checks every field's range, and that `heads` divides `d_model`; the error names the
    /// field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let width = Network::MAX_WIDTH as u64;
        for (key, value, max) in [
            ("slots", self.slots, 1024),
            ("d_model", self.d_model, width),
            ("heads", self.heads, 256),
            ("layers", self.layers, 64),
            ("ff_dim", self.ff_dim, width),
        ] {
            check_count(key, value as u64, 1, max)?;
        }
        if !self.d_model.is_multiple_of(self.heads) {
            return Err(ConfigError::new(
                "heads",
                format!("({}) must divide d_model ({})", self.heads, self.d_model),
            ));
        }
        Ok(())
    }
}

impl Network {
    /// The widest encoder or hidden layer a config may ask for.
    pub const MAX_WIDTH: usize = 8192;

    /// Checks the network's own fields.
    fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Network::SetAttention(set) => set
                .validate()
                .map_err(|e| e.within("network.set_attention")),
            Network::Mlp => Ok(()),
        }
    }

    /// Checks that observations of `obs_dim` floats and `num_actions` actions fit the
    /// network: for the set encoder, both split evenly over the slots, and each item vector
    /// has a feature besides its presence flag.
    pub fn validate_shape(&self, obs_dim: usize, num_actions: usize) -> Result<(), PpoError> {
        let Network::SetAttention(set) = self else {
            return Ok(());
        };
        if !obs_dim.is_multiple_of(set.slots) || obs_dim / set.slots < 2 {
            return Err(bad(
                "network.set_attention.slots",
                format!(
                    "({}) must divide obs_dim ({obs_dim}) into item vectors of at least 2 values",
                    set.slots
                ),
            ));
        }
        if !num_actions.is_multiple_of(set.slots) {
            return Err(bad(
                "network.set_attention.slots",
                format!(
                    "({}) must divide num_actions ({num_actions}) into per-slot choices",
                    set.slots
                ),
            ));
        }
        Ok(())
    }
}

/// Hyper-parameters of PPO (Schulman et al., 2017) for discrete, masked actions.
///
/// `Default` gives CleanRL's `ppo.py` values (Huang et al., "The 37 implementation details of
/// PPO") except where marked. A config read from TOML or JSON refuses unknown keys, and
/// [`validate`](Self::validate) names the first out-of-range field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Steps per environment copy in each rollout (default 128); a rollout holds
    /// `n_steps × num_envs` transitions.
    pub n_steps: usize,
    /// Discount γ (default 0.99).
    pub gamma: f64,
    /// GAE's λ (default 0.95).
    pub gae_lambda: f64,
    /// Passes over each rollout (default 4).
    pub n_epochs: usize,
    /// Minibatches per pass; the rollout size must be a multiple (default 4).
    pub n_minibatches: usize,
    /// Clip range ε of the surrogate objective, and of the value if `clip_value_loss`
    /// (default 0.2).
    pub clip_coef: f64,
    /// Clip the value loss around the rollout's values, as CleanRL does (default true).
    pub clip_value_loss: bool,
    /// Weight of the value loss (default 0.5).
    pub vf_coef: f64,
    /// Weight of the entropy bonus (default 0.01).
    pub ent_coef: f64,
    /// Normalise the advantages within each minibatch (default true).
    pub normalize_advantages: bool,
    /// Adam learning rate (default 2.5e-4).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over each [`train`](crate::Ppo::train) call
    /// (default false; CleanRL anneals, but behaviour learning trains in many short calls).
    pub anneal_lr: bool,
    /// Adam ε (default 1e-5, which is also burn's default).
    pub adam_eps: f64,
    /// Clip the global L2 norm of the gradient to this value; `None` turns clipping off
    /// (default 0.5).
    pub max_grad_norm: Option<f64>,
    /// Stop an update's epochs early once the approximate KL of a minibatch exceeds this;
    /// `None` never stops early (default `None`).
    pub target_kl: Option<f64>,
    /// Widths of the hidden layers of both the actor and the critic MLP (default [64, 64]).
    pub hidden_sizes: Vec<usize>,
    /// The hidden nonlinearity of the MLP (default tanh).
    pub activation: Activation,
    /// The network (default [`Network::Mlp`]).
    pub network: Network,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            n_steps: 128,
            gamma: 0.99,
            gae_lambda: 0.95,
            n_epochs: 4,
            n_minibatches: 4,
            clip_coef: 0.2,
            clip_value_loss: true,
            vf_coef: 0.5,
            ent_coef: 0.01,
            normalize_advantages: true,
            learning_rate: 2.5e-4,
            anneal_lr: false,
            adam_eps: 1e-5,
            max_grad_norm: Some(0.5),
            target_kl: None,
            hidden_sizes: vec![64, 64],
            activation: Activation::Tanh,
            network: Network::Mlp,
        }
    }
}

fn bad(key: &str, reason: impl Into<String>) -> PpoError {
    PpoError::InvalidConfig(ConfigError::new(key, reason))
}

impl PpoConfig {
    /// The most steps per rollout, passes or minibatches a config may ask for.
    pub const MAX_COUNT: usize = 1 << 20;

    /// Checks every field's range; the error names the first offending field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, value) in [
            ("n_steps", self.n_steps),
            ("n_epochs", self.n_epochs),
            ("n_minibatches", self.n_minibatches),
        ] {
            check_count(key, value as u64, 1, Self::MAX_COUNT as u64)?;
        }
        check_probability("gamma", self.gamma)?;
        check_probability("gae_lambda", self.gae_lambda)?;
        check_positive("clip_coef", self.clip_coef, 1e6)?;
        check_number("vf_coef", self.vf_coef, 0.0, 1e6)?;
        check_number("ent_coef", self.ent_coef, 0.0, 1e6)?;
        check_positive("learning_rate", self.learning_rate, 1.0)?;
        check_positive("adam_eps", self.adam_eps, 1.0)?;
        if let Some(norm) = self.max_grad_norm {
            check_positive("max_grad_norm", norm, 1e6)?;
        }
        if let Some(kl) = self.target_kl {
            check_positive("target_kl", kl, 1e6)?;
        }
        self.network.validate()?;
        if self.hidden_sizes.is_empty()
            || self
                .hidden_sizes
                .iter()
                .any(|&w| w == 0 || w > Network::MAX_WIDTH)
        {
            return Err(ConfigError::new(
                "hidden_sizes",
                format!(
                    "every width must be in [1, {}], got {:?}",
                    Network::MAX_WIDTH,
                    self.hidden_sizes
                ),
            ));
        }
        Ok(())
    }

    /// Checks that a rollout of `num_envs` copies splits into `n_minibatches` equal
    /// minibatches.
    pub fn validate_for(&self, num_envs: usize) -> Result<(), PpoError> {
        self.validate()?;
        if num_envs == 0 {
            return Err(PpoError::NoEnvs);
        }
        let batch = self.n_steps * num_envs;
        if !batch.is_multiple_of(self.n_minibatches) || batch < self.n_minibatches {
            return Err(bad(
                "n_minibatches",
                format!(
                    "({}) must divide the rollout size n_steps × num_envs = {} × {num_envs} = {batch}",
                    self.n_minibatches, self.n_steps
                ),
            ));
        }
        Ok(())
    }

    /// Transitions per rollout for `num_envs` copies.
    pub fn batch_size(&self, num_envs: usize) -> usize {
        self.n_steps * num_envs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(config: &PpoConfig) -> String {
        match config.validate_for(4) {
            Err(PpoError::InvalidConfig(e)) => e.key,
            other => panic!("expected an invalid config, got {other:?}"),
        }
    }

    #[test]
    fn the_defaults_are_valid() {
        PpoConfig::default().validate_for(8).unwrap();
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let d = PpoConfig::default;
        let cases = [
            (PpoConfig { n_steps: 0, ..d() }, "n_steps"),
            (PpoConfig { gamma: 1.5, ..d() }, "gamma"),
            (
                PpoConfig {
                    gae_lambda: -0.1,
                    ..d()
                },
                "gae_lambda",
            ),
            (
                PpoConfig {
                    clip_coef: 0.0,
                    ..d()
                },
                "clip_coef",
            ),
            (
                PpoConfig {
                    ent_coef: f64::NAN,
                    ..d()
                },
                "ent_coef",
            ),
            (
                PpoConfig {
                    learning_rate: -1.0,
                    ..d()
                },
                "learning_rate",
            ),
            (
                PpoConfig {
                    adam_eps: 0.0,
                    ..d()
                },
                "adam_eps",
            ),
            (
                PpoConfig {
                    max_grad_norm: Some(0.0),
                    ..d()
                },
                "max_grad_norm",
            ),
            (
                PpoConfig {
                    hidden_sizes: vec![64, 0],
                    ..d()
                },
                "hidden_sizes",
            ),
            (
                PpoConfig {
                    n_steps: 3,
                    n_minibatches: 5,
                    ..d()
                },
                "n_minibatches",
            ),
        ];
        for (config, field) in cases {
            assert_eq!(field_of(&config), field);
        }
        let set = |s: SetAttentionConfig| PpoConfig {
            network: Network::SetAttention(s),
            ..d()
        };
        let s = SetAttentionConfig::default;
        for (config, field) in [
            (
                set(SetAttentionConfig { slots: 0, ..s() }),
                "network.set_attention.slots",
            ),
            (
                set(SetAttentionConfig { heads: 3, ..s() }),
                "network.set_attention.heads",
            ),
            (
                set(SetAttentionConfig { layers: 0, ..s() }),
                "network.set_attention.layers",
            ),
        ] {
            assert_eq!(field_of(&config), field);
        }
        let net = Network::SetAttention(SetAttentionConfig { slots: 4, ..s() });
        assert!(net.validate_shape(4 * 5, 4 * 3).is_ok());
        for (obs_dim, num_actions) in [(4 * 5 + 1, 12), (4, 12), (20, 13)] {
            assert!(matches!(
                net.validate_shape(obs_dim, num_actions),
                Err(PpoError::InvalidConfig(e)) if e.key == "network.set_attention.slots"
            ));
        }
    }

    #[test]
    fn an_unknown_key_is_refused() {
        let err = serde_json::from_str::<PpoConfig>(r#"{"gama": 0.9}"#).unwrap_err();
        assert!(err.to_string().contains("gama"), "{err}");
        let ok: PpoConfig =
            serde_json::from_str(r#"{"gamma": 0.9, "activation": "relu"}"#).unwrap();
        assert_eq!((ok.gamma, ok.activation), (0.9, Activation::Relu));
        assert_eq!(ok.n_steps, PpoConfig::default().n_steps);
        let set: PpoConfig =
            serde_json::from_str(r#"{"network": {"set_attention": {"slots": 8}}}"#).unwrap();
        assert_eq!(
            set.network,
            Network::SetAttention(SetAttentionConfig {
                slots: 8,
                ..SetAttentionConfig::default()
            })
        );
    }
}
