//! Who steps the episodes. Evaluation drives the SDC from Rust and leaves the stepping
//! (dynamics, sim agents, per-step metrics) to a [`StepBackend`]: the native simulator
//! ([`NativeBackend`], sim's batched rollout) or another implementation of the same
//! Waymax semantics, such as the real Waymax driven through embedded Python (`py_eval`).
//! Both take the same converted [`Scene`]s, call the same [`BatchPolicy`] once per step
//! for the whole batch and return [`Episode`]s of the same shape, so everything
//! downstream (protocols, tables, logs, parity) is backend-agnostic.

use std::sync::Arc;

use sim::agents::BatchPolicy;
use sim::rollout::{rollout_batch, Episode, RolloutConfig};
use sim::state::Scene;

/// The error a backend may return; anything `Send + Sync` converts into it with `?`.
pub type BackendError = Box<dyn std::error::Error + Send + Sync>;

/// A simulator that rolls out batches of episodes with the SDC driven by a Rust policy.
pub trait StepBackend {
    /// The name written in outputs (`native`, `waymax`).
    fn name(&self) -> &str;

    /// Rolls out one episode per scene: reset at step 10, then `cfg.num_steps` steps,
    /// calling `policy` once per step with every episode's state (unless it does not
    /// control the SDC) and recording `cfg.metrics` at the reset step and after each step.
    /// Each [`Episode::state`] holds the whole simulated trajectory.
    fn rollout_batch(
        &mut self,
        scenes: &[Arc<Scene>],
        policy: &mut dyn BatchPolicy,
        cfg: &RolloutConfig,
    ) -> std::result::Result<Vec<Episode>, BackendError>;

    /// The objects (`[scene][object]`) that `cfg.sim_agents` control in each of `scenes`,
    /// as this backend decides it; `None` when the backend does not say. Parity compares
    /// it between backends.
    fn controlled_objects(
        &mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
    ) -> std::result::Result<Option<Vec<Vec<bool>>>, BackendError> {
        let _ = (scenes, cfg);
        Ok(None)
    }

    /// Seconds the last [`StepBackend::rollout_batch`] spent compiling (a JIT backend's
    /// first call per batch shape); excluded from its measured speed.
    fn compile_seconds(&self) -> f64 {
        0.0
    }

    /// Facts recorded beside the outputs (for an embedded interpreter: its version,
    /// packages and their paths).
    fn describe(&self) -> serde_json::Value {
        serde_json::json!({ "backend": self.name() })
    }
}

/// The native simulator: sim's rayon-parallel batched rollout.
#[derive(Debug, Clone, Copy, Default)]
pub struct NativeBackend;

/// Who steps the episodes (config `eval.backend`, `--backend`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// The project's simulator (sim).
    #[default]
    Native,
    /// The real Waymax through embedded Python (py_eval).
    Waymax,
}

impl BackendKind {
    /// The name written in configs and outputs.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Native => "native",
            Self::Waymax => "waymax",
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Name of the native backend.
pub const NATIVE: &str = BackendKind::Native.name();

impl StepBackend for NativeBackend {
    fn name(&self) -> &str {
        NATIVE
    }

    fn rollout_batch(
        &mut self,
        scenes: &[Arc<Scene>],
        policy: &mut dyn BatchPolicy,
        cfg: &RolloutConfig,
    ) -> std::result::Result<Vec<Episode>, BackendError> {
        Ok(rollout_batch(scenes, policy, cfg)?)
    }

    fn controlled_objects(
        &mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
    ) -> std::result::Result<Option<Vec<Vec<bool>>>, BackendError> {
        Ok(Some(
            scenes
                .iter()
                .map(|s| cfg.sim_agents.controlled_objects(s))
                .collect(),
        ))
    }
}
