//! Batched closed-loop rollouts. Each step the [`BatchPolicy`] is called once for the
//! whole batch; the episodes are then stepped and their metrics computed in parallel
//! (rayon) before the next policy call. Metrics are recorded at the reset step and
//! after every step.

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
    pub sim_agents: SimAgents,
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

/// Rolls out one episode per scene with `policy` driving the SDCs.
pub fn rollout_batch(
    scenes: &[Arc<Scene>],
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> Result<Vec<Episode>> {
    let mut episodes: Vec<Episode> = scenes
        .par_iter()
        .map(|scene| {
            let state = reset(Arc::clone(scene));
            Episode {
                scenario_id: scene.scenario_id.clone(),
                initial: compute_metrics(&state, cfg.metrics),
                steps: Vec::with_capacity(cfg.num_steps),
                sdc_actions: Vec::with_capacity(cfg.num_steps),
                state,
            }
        })
        .collect();
    let controls_sdc = policy.controls_sdc();
    for _ in 0..cfg.num_steps {
        let actions: Vec<Option<Action>> = if controls_sdc {
            let refs: Vec<&SimState> = episodes.iter().map(|e| &e.state).collect();
            let actions = policy.act(&refs);
            if actions.len() != refs.len() {
                return Err(SimError::PolicyActions {
                    expected: refs.len(),
                    got: actions.len(),
                    timestep: refs.first().map_or(0, |s| s.timestep),
                });
            }
            actions.into_iter().map(Some).collect()
        } else {
            vec![None; episodes.len()]
        };
        episodes
            .par_iter_mut()
            .zip(actions)
            .try_for_each(|(e, a)| -> Result<()> {
                step(&mut e.state, a, &cfg.sim_agents)?;
                e.sdc_actions.push(a);
                e.steps.push(compute_metrics(&e.state, cfg.metrics));
                Ok(())
            })?;
    }
    Ok(episodes)
}

/// Rolls out a single scene (a batch of one).
pub fn rollout(
    scene: Arc<Scene>,
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> Result<Episode> {
    let mut v = rollout_batch(&[scene], policy, cfg)?;
    v.pop().ok_or_else(|| SimError::Scenario {
        scenario_id: String::new(),
        reason: "rollout produced no episode".to_string(),
    })
}

/// Steps one episode to the end on the calling thread (no rayon), for single-thread
/// measurements and callers that parallelise themselves.
pub fn rollout_sequential(
    scene: Arc<Scene>,
    policy: &mut dyn BatchPolicy,
    cfg: &RolloutConfig,
) -> Result<Episode> {
    let mut state = reset(scene);
    let mut ep = Episode {
        scenario_id: state.scene.scenario_id.clone(),
        initial: compute_metrics(&state, cfg.metrics),
        steps: Vec::with_capacity(cfg.num_steps),
        sdc_actions: Vec::with_capacity(cfg.num_steps),
        state: state.clone(),
    };
    let controls_sdc = policy.controls_sdc();
    for _ in 0..cfg.num_steps {
        let a = if controls_sdc {
            let actions = policy.act(&[&state]);
            let got = actions.len();
            match actions.into_iter().next() {
                Some(a) if got == 1 => Some(a),
                _ => {
                    return Err(SimError::PolicyActions {
                        expected: 1,
                        got,
                        timestep: state.timestep,
                    })
                }
            }
        } else {
            None
        };
        step(&mut state, a, &cfg.sim_agents)?;
        ep.sdc_actions.push(a);
        ep.steps.push(compute_metrics(&state, cfg.metrics));
    }
    ep.state = state;
    Ok(ep)
}
