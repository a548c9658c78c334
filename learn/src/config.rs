//! Network and training configuration, with the study's presets (method.md §8).

use serde::{Deserialize, Serialize};

use crate::error::{LearnError, Result};

/// Shapes of the observation, as the featurizer writes it (method.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObsShape {
    /// Agent token slots NA (16 nearest other objects).
    pub num_agents: i64,
    /// Features per agent token (10).
    pub agent_dim: i64,
    /// Lane token slots NL (64 nearest lanes).
    pub num_lanes: i64,
    /// Features per lane token (20: 10 resampled points, (x, y) flattened).
    pub lane_dim: i64,
    /// Goal points NG (5: the SDC's logged positions at t+10 … t+50).
    pub num_goals: i64,
}

impl Default for ObsShape {
    fn default() -> Self {
        Self {
            num_agents: 16,
            agent_dim: 10,
            num_lanes: 64,
            lane_dim: 20,
            num_goals: 5,
        }
    }
}

impl ObsShape {
    /// Width of the ego key (1: the SDC speed).
    pub fn ego_dim(&self) -> i64 {
        1
    }
    /// Width of the traffic-light key (2: is_red, ego-frame x of the stop point).
    pub fn tl_dim(&self) -> i64 {
        2
    }
    /// Width of one goal point (2: x, y in the SDC frame).
    pub fn goal_dim(&self) -> i64 {
        2
    }
}

/// Encoder and head sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetConfig {
    /// Embedding width D; the encoding is 4·D wide.
    pub embed_dim: i64,
    /// Heads of the encoder's cross-attention; must divide `embed_dim`.
    pub heads: i64,
    /// Hidden widths of the actor and of each Q head.
    pub hidden: Vec<i64>,
    /// One encoder for actor and critic, trained through the critic loss only (method.md §8).
    pub share_encoder: bool,
}

/// The CQL update's hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CqlConfig {
    /// Encoder and head sizes of actor and critic.
    pub net: NetConfig,
    /// Updates in a run.
    pub steps: u64,
    /// Transitions per update.
    pub batch_size: usize,
    /// AdamW learning rate of the actor.
    pub actor_lr: f64,
    /// AdamW learning rate of the critic.
    pub critic_lr: f64,
    /// AdamW decoupled weight decay of both optimizers.
    pub weight_decay: f64,
    /// Discount γ of the TD target, in [0, 1).
    pub gamma: f64,
    /// Polyak rate τ of the target critic, in [0, 1]: target ← (1 − τ)·target + τ·critic after
    /// every update.
    pub tau: f64,
    /// Weight α of the conservative (logsumexp) term of the critic loss.
    pub alpha: f64,
    /// Sampled actions per kind (uniform and policy-centred) in the conservative term.
    pub num_sampled_actions: i64,
    /// Std of the policy-centred noise as a fraction of the action half-width.
    pub policy_noise: f64,
    /// Global gradient-norm clip of each optimizer step.
    pub grad_clip_norm: f64,
    /// Behaviour-cloning auxiliary: λ rises linearly from `bc_lambda_start` to 1 over `bc_ramp_steps`.
    pub bc: bool,
    /// λ at update 0.
    pub bc_lambda_start: f64,
    /// Updates over which λ reaches 1 (0: λ = 1 from the start).
    pub bc_ramp_steps: u64,
    /// Float16 autocast with dynamic loss scaling when training on CUDA (ignored on the CPU).
    #[serde(default = "mixed_precision_default")]
    pub mixed_precision: bool,
}

fn mixed_precision_default() -> bool {
    true
}

impl CqlConfig {
    /// The study's appendix values (method.md §8, `paper`).
    pub fn paper() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 64,
                heads: 4,
                hidden: vec![128, 128],
                share_encoder: false,
            },
            steps: 510_000,
            batch_size: 512,
            actor_lr: 1e-5,
            critic_lr: 3e-5,
            weight_decay: 0.0,
            gamma: 0.90,
            tau: 0.005,
            alpha: 2.0,
            num_sampled_actions: 10,
            policy_noise: 0.1,
            grad_clip_norm: 1.0,
            bc: true,
            bc_lambda_start: 0.01,
            bc_ramp_steps: 200_000,
            mixed_precision: true,
        }
    }
    /// The study body's values (`paper-text`).
    pub fn paper_text() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 96,
                ..Self::paper().net
            },
            steps: 1_000_000,
            actor_lr: 1e-4,
            critic_lr: 3e-4,
            alpha: 5.0,
            ..Self::paper()
        }
    }
    /// A CPU schedule: the paper's network and learning rates scaled for minutes, not days.
    pub fn cpu_small() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 32,
                heads: 4,
                hidden: vec![128, 128],
                share_encoder: false,
            },
            steps: 4_000,
            batch_size: 256,
            actor_lr: 1e-4,
            critic_lr: 3e-4,
            bc_ramp_steps: 2_000,
            ..Self::paper()
        }
    }
    /// The tiniest schedule, for smoke runs and tests.
    pub fn smoke() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 16,
                heads: 4,
                hidden: vec![64, 64],
                share_encoder: false,
            },
            steps: 200,
            batch_size: 128,
            bc_ramp_steps: 100,
            ..Self::cpu_small()
        }
    }
    /// The preset called `name` (`paper`, `paper-text`, `cpu-small`, `smoke`); any other name is a
    /// [`LearnError::Config`].
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "paper-text" => Ok(Self::paper_text()),
            "cpu-small" => Ok(Self::cpu_small()),
            "smoke" => Ok(Self::smoke()),
            other => Err(LearnError::Config(format!(
                "unknown learner preset `{other}` (paper, paper-text, cpu-small, smoke)"
            ))),
        }
    }
    /// λ of the BC auxiliary at an update step (1 = pure Q maximisation).
    pub fn bc_lambda(&self, step: u64) -> f64 {
        if !self.bc {
            return 1.0;
        }
        if self.bc_ramp_steps == 0 {
            return 1.0;
        }
        let frac = (step as f64 / self.bc_ramp_steps as f64).min(1.0);
        self.bc_lambda_start + (1.0 - self.bc_lambda_start) * frac
    }
    /// Checks that the config can train: `embed_dim` a positive multiple of `heads`, non-empty
    /// positive hidden widths, γ in [0, 1), τ in [0, 1], and positive batch size, sampled actions,
    /// learning rates and clip norm; [`LearnError::Config`] names the first violation.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(LearnError::Config(m.to_string()));
        if self.net.embed_dim <= 0
            || self.net.heads <= 0
            || self.net.embed_dim % self.net.heads != 0
        {
            return bad("embed_dim must be a positive multiple of heads");
        }
        if self.net.hidden.is_empty() || self.net.hidden.iter().any(|&h| h <= 0) {
            return bad("hidden widths must be positive and non-empty");
        }
        if !(0.0..1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.tau) {
            return bad("gamma must lie in [0, 1) and tau in [0, 1]");
        }
        if self.batch_size == 0 || self.num_sampled_actions <= 0 {
            return bad("batch_size and num_sampled_actions must be positive");
        }
        if self.actor_lr <= 0.0 || self.critic_lr <= 0.0 || self.grad_clip_norm <= 0.0 {
            return bad("learning rates and grad_clip_norm must be positive");
        }
        Ok(())
    }
}

/// Scout behaviour-cloning models for the ensemble scores (method.md §6.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoutConfig {
    /// Encoder and MLP sizes of each scout.
    pub net: NetConfig,
    /// AdamW learning rate.
    pub lr: f64,
    /// AdamW decoupled weight decay.
    pub weight_decay: f64,
    /// Transitions per optimizer step.
    pub batch_size: usize,
    /// Training epochs; the weights of the epoch with the lowest validation MSE are kept.
    pub epochs: usize,
    /// Random transitions drawn per training scenario per epoch.
    pub samples_per_scenario: usize,
}

impl ScoutConfig {
    /// The study's appendix: embedding 128, 4 heads, MLP [256, 128], AdamW 1e-4 / 1e-5, batch 256, 20 epochs of 2 samples per scenario.
    pub fn paper() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 128,
                heads: 4,
                hidden: vec![256, 128],
                share_encoder: false,
            },
            lr: 1e-4,
            weight_decay: 1e-5,
            batch_size: 256,
            epochs: 20,
            samples_per_scenario: 2,
        }
    }
    /// The tiniest schedule, for smoke runs and tests.
    pub fn smoke() -> Self {
        Self {
            net: NetConfig {
                embed_dim: 16,
                heads: 4,
                hidden: vec![64, 32],
                share_encoder: false,
            },
            lr: 1e-3,
            epochs: 4,
            samples_per_scenario: 8,
            batch_size: 128,
            ..Self::paper()
        }
    }
}

/// Half-widths of the action box [-6, 6] m/s² × [-0.3, 0.3] 1/m (method.md §3).
pub const ACTION_HALF_WIDTH: [f64; 2] = [6.0, 0.3];
