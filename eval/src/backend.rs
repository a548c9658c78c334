//! Who steps the episodes. Evaluation drives the SDC from Rust and leaves the stepping
//! (dynamics, sim agents, per-step metrics) to a [`StepBackend`], which names itself and
//! starts a [`Session`] over a batch of scenes: the native simulator ([`NativeBackend`],
//! sim's [`NativeSession`]) or another implementation of the same Waymax semantics, such
//! as the real Waymax driven through embedded Python (`py_eval`). [`rollout_batch`] runs
//! sim's one rollout loop over either, so both take the same converted [`Scene`]s, call
//! the same [`BatchPolicy`] once per step for the whole batch and return [`Episode`]s of
//! the same shape; everything downstream (protocols, tables, logs, parity) is
//! backend-agnostic.

use std::sync::Arc;

use sim::agents::BatchPolicy;
use sim::dynamics::Action;
use sim::metrics::StepMetrics;
use sim::rollout::{run, Episode, NativeSession, RolloutConfig, Session};
use sim::state::{Scene, SimState};

/// The error a backend may return; anything `Send + Sync` converts into it with `?`.
pub type BackendError = Box<dyn std::error::Error + Send + Sync>;

/// A session started by a [`StepBackend`], its errors boxed (still typed underneath:
/// `downcast_ref` recovers a `sim::SimError`).
pub type BackendSession<'a> = Box<dyn Session<Error = BackendError> + 'a>;

/// A simulator that starts batches of episodes for the rollout loop.
pub trait StepBackend {
    /// The name written in outputs (`native`, `waymax`).
    fn name(&self) -> &str;

    /// Starts a session over `scenes` that simulates `cfg.sim_agents` and records
    /// `cfg.metrics`; `controls_sdc` says whether the SDC will be driven by actions (a
    /// JIT backend compiles a different program for a logged SDC).
    fn start<'a>(
        &'a mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
        controls_sdc: bool,
    ) -> std::result::Result<BackendSession<'a>, BackendError>;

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

    /// Seconds the last session spent compiling (a JIT backend's first call per batch
    /// shape); excluded from its measured speed.
    fn compile_seconds(&self) -> f64 {
        0.0
    }

    /// Facts recorded beside the outputs (for an embedded interpreter: its version,
    /// packages and their paths).
    fn describe(&self) -> serde_json::Value {
        serde_json::json!({ "backend": self.name() })
    }
}

/// Rolls out one episode per scene on `backend`: reset at step 10, then `cfg.num_steps`
/// steps, `policy` called once per step with every episode's state (unless it does not
/// control the SDC), `cfg.metrics` recorded at the reset step and after each step. Each
/// [`Episode::state`] holds the whole simulated trajectory.
pub fn rollout_batch(
    backend: &mut dyn StepBackend,
    scenes: &[Arc<Scene>],
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> std::result::Result<Vec<Episode>, BackendError> {
    let mut session = backend.start(scenes, cfg, policy.controls_sdc())?;
    run(&mut *session, policy, cfg.num_steps)
}

/// A session whose errors are boxed into [`BackendError`].
struct Boxed<S>(S);

impl<S> Session for Boxed<S>
where
    S: Session,
    S::Error: std::error::Error + Send + Sync + 'static,
{
    type Error = BackendError;

    fn reset(&mut self) -> std::result::Result<Vec<StepMetrics>, BackendError> {
        Ok(self.0.reset()?)
    }

    fn states(&self) -> &[SimState] {
        self.0.states()
    }

    fn step(
        &mut self,
        actions: &[Option<Action>],
    ) -> std::result::Result<Vec<StepMetrics>, BackendError> {
        Ok(self.0.step(actions)?)
    }

    fn finish(&mut self) -> Vec<SimState> {
        self.0.finish()
    }
}

/// `session` as a [`BackendSession`].
pub fn boxed<'a, S>(session: S) -> BackendSession<'a>
where
    S: Session + 'a,
    S::Error: std::error::Error + Send + Sync + 'static,
{
    Box::new(Boxed(session))
}

/// The native simulator: sim's rayon-parallel [`NativeSession`].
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

    fn start<'a>(
        &'a mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
        _controls_sdc: bool,
    ) -> std::result::Result<BackendSession<'a>, BackendError> {
        Ok(boxed(NativeSession::new(scenes, cfg)))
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
