//! Dreamer-v3's hyper-parameters: Hafner et al. (2023) where they give them, the seed paper's
//! table (learning rates, batch, train ratio, horizon) where it overrides them.

use mead_abstraction::ConfigError;
use mead_abstraction::config::{check_count, check_number, check_positive, check_probability};
use serde::{Deserialize, Serialize};

use crate::SetAttentionConfig;

/// A model size of Hafner et al. (2023, "Model sizes"): the GRU's units, the dense layers'
/// units and the MLPs' depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DreamerSize {
    /// 64 GRU units, 64 dense units, 1 layer: ours, for tests and probes.
    Tiny,
    /// 256 GRU units, 256 dense units, 1 layer.
    Xs,
    /// 512, 512, 2: the default here, the size a CPU trains.
    #[default]
    S,
    /// 1024, 640, 3.
    M,
    /// 2048, 768, 4.
    L,
    /// 4096, 1024, 5: the seed paper's.
    Xl,
}

impl DreamerSize {
    /// (GRU units, dense units, MLP layers).
    pub fn units(self) -> (usize, usize, usize) {
        match self {
            Self::Tiny => (64, 64, 1),
            Self::Xs => (256, 256, 1),
            Self::S => (512, 512, 2),
            Self::M => (1024, 640, 3),
            Self::L => (2048, 768, 4),
            Self::Xl => (4096, 1024, 5),
        }
    }
}

/// Dreamer-v3's settings (`[dreamer]` of an experiment through the agent builder).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DreamerConfig {
    /// The model size ("s").
    pub size: DreamerSize,
    /// Categorical latents of the stochastic state (32).
    pub stoch: usize,
    /// Classes per latent (32).
    pub classes: usize,
    /// Share of the uniform distribution mixed into every categorical: latents, actor (0.01).
    pub unimix: f64,
    /// Free nats: each KL term is clipped below at this value (1).
    pub free_nats: f64,
    /// Weight of the dynamics KL, KL(sg(posterior) ‖ prior) (0.5).
    pub dyn_scale: f64,
    /// Weight of the representation KL, KL(posterior ‖ sg(prior)) (0.1).
    pub rep_scale: f64,
    /// Bins of the two-hot reward and critic heads, spread evenly over symlog space
    /// [−20, 20] (255).
    pub bins: usize,
    /// The world model's learning rate (seed paper: 1e-4).
    pub model_lr: f64,
    /// The actor's learning rate (seed paper: 3e-5).
    pub actor_lr: f64,
    /// The critic's learning rate (seed paper: 3e-5).
    pub critic_lr: f64,
    /// Adam's ε for the world model (1e-8).
    pub model_eps: f64,
    /// Adam's ε for the actor and critic (1e-5).
    pub actor_critic_eps: f64,
    /// Global gradient-norm clip of the world model (1000).
    pub model_grad_clip: f64,
    /// Global gradient-norm clip of the actor and of the critic (100).
    pub actor_critic_grad_clip: f64,
    /// Replayed sequences per training step (seed paper: 32).
    pub batch_size: usize,
    /// Length of a replayed sequence (seed paper: 64).
    pub batch_length: usize,
    /// Replayed steps per policy step: a training step replays `batch_size × batch_length`
    /// steps, so there is one per `batch_size × batch_length / train_ratio` policy steps
    /// (seed paper: 1024).
    pub train_ratio: f64,
    /// Policy steps the replay holds, oldest dropped first (seed paper: 10⁶).
    pub replay_capacity: usize,
    /// Policy steps taken with uniformly random legal actions before the first training step
    /// (2500, as the PyTorch implementation the seed paper ran).
    pub prefill: usize,
    /// Imagined steps from each start state (15).
    pub horizon: usize,
    /// Discount γ (0.997 = 1 − 1/333).
    pub gamma: f64,
    /// λ of the λ-returns (0.95).
    pub lambda: f64,
    /// The actor's entropy bonus η (3e-4).
    pub entropy: f64,
    /// Decay of the return percentiles' moving average (0.99).
    pub return_decay: f64,
    /// Weight of the critic's pull toward the slow critic's values (1).
    pub slow_reg: f64,
    /// Share of the critic mixed into the slow critic after every training step (0.02).
    pub slow_fraction: f64,
    /// Start states of imagination per training step; `None` starts from every replayed step
    /// (Dreamer-v3's), a number takes the first that many (ours, to make CPU steps cheaper).
    pub imagination_starts: Option<usize>,
    /// The encoder over the observation's item slots (the PPO baseline's set attention); its
    /// `slots` are the observation's.
    pub encoder: SetAttentionConfig,
}

impl Default for DreamerConfig {
    fn default() -> Self {
        Self {
            size: DreamerSize::S,
            stoch: 32,
            classes: 32,
            unimix: 0.01,
            free_nats: 1.0,
            dyn_scale: 0.5,
            rep_scale: 0.1,
            bins: 255,
            model_lr: 1e-4,
            actor_lr: 3e-5,
            critic_lr: 3e-5,
            model_eps: 1e-8,
            actor_critic_eps: 1e-5,
            model_grad_clip: 1000.0,
            actor_critic_grad_clip: 100.0,
            batch_size: 32,
            batch_length: 64,
            train_ratio: 1024.0,
            replay_capacity: 1_000_000,
            prefill: 2500,
            horizon: 15,
            gamma: 1.0 - 1.0 / 333.0,
            lambda: 0.95,
            entropy: 3e-4,
            return_decay: 0.99,
            slow_reg: 1.0,
            slow_fraction: 0.02,
            imagination_starts: None,
            encoder: SetAttentionConfig::default(),
        }
    }
}

impl DreamerConfig {
    /// Checks every field's range; the error names the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_count("stoch", self.stoch as u64, 1, 1024)?;
        check_count("classes", self.classes as u64, 2, 1024)?;
        check_number("unimix", self.unimix, 0.0, 0.5)?;
        check_number("free_nats", self.free_nats, 0.0, 1e6)?;
        check_number("dyn_scale", self.dyn_scale, 0.0, 1e6)?;
        check_number("rep_scale", self.rep_scale, 0.0, 1e6)?;
        check_count("bins", self.bins as u64, 3, 4096)?;
        check_positive("model_lr", self.model_lr, 1.0)?;
        check_positive("actor_lr", self.actor_lr, 1.0)?;
        check_positive("critic_lr", self.critic_lr, 1.0)?;
        check_positive("model_eps", self.model_eps, 1.0)?;
        check_positive("actor_critic_eps", self.actor_critic_eps, 1.0)?;
        check_positive("model_grad_clip", self.model_grad_clip, 1e12)?;
        check_positive("actor_critic_grad_clip", self.actor_critic_grad_clip, 1e12)?;
        check_count("batch_size", self.batch_size as u64, 1, 4096)?;
        check_count("batch_length", self.batch_length as u64, 1, 4096)?;
        check_positive("train_ratio", self.train_ratio, 1e9)?;
        check_count(
            "replay_capacity",
            self.replay_capacity as u64,
            self.batch_length as u64,
            1 << 32,
        )?;
        check_count("prefill", self.prefill as u64, 0, 1 << 32)?;
        check_count("horizon", self.horizon as u64, 1, 1024)?;
        check_probability("gamma", self.gamma)?;
        check_probability("lambda", self.lambda)?;
        check_number("entropy", self.entropy, 0.0, 1e3)?;
        check_probability("return_decay", self.return_decay)?;
        check_number("slow_reg", self.slow_reg, 0.0, 1e6)?;
        check_probability("slow_fraction", self.slow_fraction)?;
        if let Some(starts) = self.imagination_starts {
            check_count("imagination_starts", starts as u64, 1, 1 << 24)?;
        }
        self.encoder.validate().map_err(|e| e.within("encoder"))
    }
}
