//! Closed-loop rollouts: the workspace's one rollout loop ([`run`]) over a [`Session`],
//! a batch of episodes in flight on some simulator that is reset once and then stepped,
//! as Waymax's `reset`/`step`. Each step the [`BatchPolicy`] is called once for the
//! whole batch; metrics are recorded at the reset step and after every step.
//!
//! [`NativeSession`] is the project's simulator: it steps the episodes and computes
//! their metrics in parallel (rayon), or on the calling thread
//! ([`NativeSession::sequential`]). Other simulators (the real Waymax in `py_eval`)
//! implement [`Session`] and share the same loop.

use std::sync::Arc;

use rayon::prelude::*;

use crate::agents::{BatchPolicy, SimAgents};
use crate::dynamics::Action;
use crate::env::{reset, step, EPISODE_STEPS};
use crate::error::{Result, SimError};
use crate::metrics::{compute_metrics, MetricSet, StepMetrics};
use crate::state::{Scene, SimState};

/// What a rollout simulates and records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutConfig {
    /// Steps after reset (80 for WOMD).
    pub num_steps: usize,
    /// Who drives the non-SDC objects.
    pub sim_agents: SimAgents,
    /// Which metrics to compute at the reset step and after each step.
    pub metrics: MetricSet,
}

impl Default for RolloutConfig {
    fn default() -> Self {
        Self {
            num_steps: EPISODE_STEPS,
            sim_agents: SimAgents::LogReplay,
            metrics: MetricSet::ALL,
        }
    }
}

/// One finished episode.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The scenario the episode ran on.
    pub scenario_id: String,
    /// Metrics at the reset step (timestep 10).
    pub initial: StepMetrics,
    /// Metrics after each step (timesteps 11..).
    pub steps: Vec<StepMetrics>,
    /// SDC actions applied, one per step (`None` when the SDC replayed its log).
    pub sdc_actions: Vec<Option<Action>>,
    /// The final state; `state.sim` holds the whole simulated trajectory.
    pub state: SimState,
}

/// A batch of episodes on one simulator, driven by [`run`]: [`Session::reset`] once,
/// then [`Session::step`] per step, then [`Session::finish`].
pub trait Session {
    /// What stepping can fail with; the loop's own errors ([`SimError::PolicyActions`])
    /// convert into it.
    type Error: From<SimError>;

    /// Resets every episode to the last initial step and returns the metrics there, one
    /// per episode in batch order.
    fn reset(&mut self) -> std::result::Result<Vec<StepMetrics>, Self::Error>;

    /// The current state of every episode (empty before [`Session::reset`]).
    fn states(&self) -> &[SimState];

    /// Advances every episode by one step, `actions[b]` driving episode `b`'s SDC (`None`:
    /// it replays its log), and returns the metrics after the step.
    fn step(
        &mut self,
        actions: &[Option<Action>],
    ) -> std::result::Result<Vec<StepMetrics>, Self::Error>;

    /// Hands over the final states; the session is spent.
    fn finish(&mut self) -> Vec<SimState>;
}

/// The rollout loop: resets `session`, then `num_steps` times asks `policy` for the SDC
/// actions (unless it does not control the SDC) and steps the batch, recording the
/// actions and metrics of every episode.
pub fn run<S: Session + ?Sized>(
    session: &mut S,
    policy: &mut dyn BatchPolicy,
    num_steps: usize,
) -> std::result::Result<Vec<Episode>, S::Error> {
    let initial = session.reset()?;
    let batch = initial.len();
    let controls_sdc = policy.controls_sdc();
    let mut steps: Vec<Vec<StepMetrics>> =
        (0..batch).map(|_| Vec::with_capacity(num_steps)).collect();
    let mut sdc_actions: Vec<Vec<Option<Action>>> =
        (0..batch).map(|_| Vec::with_capacity(num_steps)).collect();
    for _ in 0..num_steps {
        let actions: Vec<Option<Action>> = if controls_sdc {
            let refs: Vec<&SimState> = session.states().iter().collect();
            let actions = policy.act(&refs);
            if actions.len() != refs.len() {
                return Err(SimError::PolicyActions {
                    expected: refs.len(),
                    got: actions.len(),
                    timestep: refs.first().map_or(0, |s| s.timestep),
                }
                .into());
            }
            actions.into_iter().map(Some).collect()
        } else {
            vec![None; batch]
        };
        let metrics = session.step(&actions)?;
        for (b, (m, a)) in metrics.into_iter().zip(actions).enumerate() {
            steps[b].push(m);
            sdc_actions[b].push(a);
        }
    }
    Ok(session
        .finish()
        .into_iter()
        .zip(initial)
        .zip(steps.into_iter().zip(sdc_actions))
        .map(|((state, initial), (steps, sdc_actions))| Episode {
            scenario_id: state.scene.scenario_id.clone(),
            initial,
            steps,
            sdc_actions,
            state,
        })
        .collect())
}

/// The project's simulator as a [`Session`].
#[derive(Debug, Clone)]
pub struct NativeSession {
    scenes: Vec<Arc<Scene>>,
    states: Vec<SimState>,
    sim_agents: SimAgents,
    metrics: MetricSet,
    parallel: bool,
}

impl NativeSession {
    /// A batch stepped in parallel (rayon).
    pub fn new(scenes: &[Arc<Scene>], cfg: &RolloutConfig) -> Self {
        Self {
            scenes: scenes.to_vec(),
            states: Vec::new(),
            sim_agents: cfg.sim_agents,
            metrics: cfg.metrics,
            parallel: true,
        }
    }

    /// A batch stepped on the calling thread, for single-thread measurements and
    /// callers that parallelise themselves.
    pub fn sequential(scenes: &[Arc<Scene>], cfg: &RolloutConfig) -> Self {
        Self {
            parallel: false,
            ..Self::new(scenes, cfg)
        }
    }
}

impl Session for NativeSession {
    type Error = SimError;

    fn reset(&mut self) -> Result<Vec<StepMetrics>> {
        let metrics = self.metrics;
        let start = |scene: &Arc<Scene>| {
            let state = reset(Arc::clone(scene));
            let m = compute_metrics(&state, metrics);
            (state, m)
        };
        let started: Vec<(SimState, StepMetrics)> = if self.parallel {
            self.scenes.par_iter().map(start).collect()
        } else {
            self.scenes.iter().map(start).collect()
        };
        let (states, initial) = started.into_iter().unzip();
        self.states = states;
        Ok(initial)
    }

    fn states(&self) -> &[SimState] {
        &self.states
    }

    fn step(&mut self, actions: &[Option<Action>]) -> Result<Vec<StepMetrics>> {
        let (agents, metrics) = (&self.sim_agents, self.metrics);
        let advance = |(state, a): (&mut SimState, &Option<Action>)| -> Result<StepMetrics> {
            step(state, *a, agents)?;
            Ok(compute_metrics(state, metrics))
        };
        if self.parallel {
            self.states
                .par_iter_mut()
                .zip(actions)
                .map(advance)
                .collect()
        } else {
            self.states.iter_mut().zip(actions).map(advance).collect()
        }
    }

    fn finish(&mut self) -> Vec<SimState> {
        std::mem::take(&mut self.states)
    }
}

/// Rolls out one episode per scene with `policy` driving the SDCs (in parallel).
pub fn rollout_batch(
    scenes: &[Arc<Scene>],
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> Result<Vec<Episode>> {
    run(&mut NativeSession::new(scenes, cfg), policy, cfg.num_steps)
}

/// Steps one episode to the end on the calling thread (no rayon).
pub fn rollout_sequential(
    scene: Arc<Scene>,
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> Result<Episode> {
    let scenario_id = scene.scenario_id.clone();
    let mut session = NativeSession::sequential(&[scene], cfg);
    run(&mut session, policy, cfg.num_steps)?
        .pop()
        .ok_or_else(|| SimError::Scenario {
            scenario_id,
            reason: "rollout produced no episode".to_string(),
        })
}
