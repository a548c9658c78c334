//! Waymax's per-step metrics on a simulated state, one file per metric family. Each
//! returns a value and a valid flag per object at the state's current step; time
//! aggregation belongs to the rollout.

pub mod kinematics;
pub mod log_divergence;
pub mod overlap;
pub mod roadgraph;

use crate::dynamics::Action;
use crate::state::SimState;

/// A metric's value and validity per object `[N]` at one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MetricResult {
    pub value: Vec<f32>,
    pub valid: Vec<bool>,
}

/// Which metrics to compute at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricSet {
    pub log_divergence: bool,
    pub overlap: bool,
    pub offroad: bool,
    pub kinematic_infeasibility: bool,
}

impl MetricSet {
    /// All four Waymax metrics.
    pub const ALL: Self = Self {
        log_divergence: true,
        overlap: true,
        offroad: true,
        kinematic_infeasibility: true,
    };
    /// No metrics.
    pub const NONE: Self = Self {
        log_divergence: false,
        overlap: false,
        offroad: false,
        kinematic_infeasibility: false,
    };
}

/// The metrics of every object at one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepMetrics {
    pub timestep: usize,
    pub log_divergence: Option<MetricResult>,
    pub overlap: Option<MetricResult>,
    pub offroad: Option<MetricResult>,
    pub kinematic_infeasibility: Option<MetricResult>,
    /// The unclipped inverse actions kinematic_infeasibility tested, `[N]`.
    pub kinematic_action: Option<Vec<Action>>,
}

/// Computes the chosen metrics at `state.timestep` on `state.sim` (Waymax `run_metrics`).
pub fn compute_metrics(state: &SimState, set: MetricSet) -> StepMetrics {
    let (kin, kin_action) = if set.kinematic_infeasibility {
        let (r, a) = kinematics::kinematic_infeasibility(&state.sim, state.timestep);
        (Some(r), Some(a))
    } else {
        (None, None)
    };
    StepMetrics {
        timestep: state.timestep,
        log_divergence: set
            .log_divergence
            .then(|| log_divergence::log_divergence(&state.sim, &state.scene.log, state.timestep)),
        overlap: set
            .overlap
            .then(|| overlap::overlap(&state.sim, state.timestep)),
        offroad: set.offroad.then(|| {
            roadgraph::offroad(
                &state.sim,
                state.timestep,
                &state.scene.roadgraph,
                &state.scene.road_edges,
            )
        }),
        kinematic_infeasibility: kin,
        kinematic_action: kin_action,
    }
}
