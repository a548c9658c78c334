//! The [`WorldView`] of a simulator state, so closed-loop evaluation featurizes with the
//! very extractor training used.

use sim::state::{ObjectMetadata, Trajectory};
use sim::SimState;
use womd::ObjectType;

use crate::context::SceneContext;
use crate::error::{FeaturesError, Result};
use crate::extract::extract;
use crate::layout::Observation;
use crate::view::{ObjectState, WorldView};

/// A simulated trajectory `[N, T]` (−1 at invalid steps) with its object metadata.
#[derive(Debug, Clone, Copy)]
pub struct SimView<'a> {
    traj: &'a Trajectory,
    meta: &'a ObjectMetadata,
}

impl<'a> SimView<'a> {
    /// The view of a simulator state's simulated trajectory.
    pub fn new(state: &'a SimState) -> Self {
        Self {
            traj: &state.sim,
            meta: &state.scene.metadata,
        }
    }
    /// A view over any trajectory with matching metadata (e.g. the scene's log).
    pub fn from_parts(
        traj: &'a Trajectory,
        meta: &'a ObjectMetadata,
        scenario: &str,
    ) -> Result<Self> {
        let n = traj.num_objects * traj.num_steps;
        let lens_ok = [
            traj.x.len(),
            traj.y.len(),
            traj.yaw.len(),
            traj.vel_x.len(),
            traj.vel_y.len(),
        ]
        .iter()
        .chain([traj.length.len(), traj.width.len(), traj.valid.len()].iter())
        .all(|&l| l == n);
        if !lens_ok
            || meta.object_type.len() != traj.num_objects
            || meta.sdc_index >= traj.num_objects
        {
            return Err(FeaturesError::SimStateMismatch {
                scenario: scenario.to_string(),
                reason: format!(
                    "trajectory arrays do not match {} objects x {} steps, or metadata ({} types, sdc {})",
                    traj.num_objects,
                    traj.num_steps,
                    meta.object_type.len(),
                    meta.sdc_index
                ),
            });
        }
        Ok(Self { traj, meta })
    }
}

impl WorldView for SimView<'_> {
    fn num_objects(&self) -> usize {
        self.traj.num_objects
    }
    fn num_steps(&self) -> usize {
        self.traj.num_steps
    }
    fn sdc_index(&self) -> usize {
        self.meta.sdc_index
    }
    fn object_type(&self, object: usize) -> ObjectType {
        ObjectType::from_i32(self.meta.object_type[object])
    }
    fn state(&self, object: usize, step: usize) -> Option<ObjectState> {
        if object >= self.traj.num_objects || step >= self.traj.num_steps {
            return None;
        }
        let i = self.traj.idx(object, step);
        self.traj.valid[i].then(|| ObjectState {
            x: self.traj.x[i] as f64,
            y: self.traj.y[i] as f64,
            yaw: self.traj.yaw[i] as f64,
            vel_x: self.traj.vel_x[i] as f64,
            vel_y: self.traj.vel_y[i] as f64,
            length: self.traj.length[i] as f64,
            width: self.traj.width[i] as f64,
        })
    }
}

/// The features of a simulator state at its current step. `ctx` must be the context of
/// the scenario the state was built from (checked by id).
pub fn extract_sim(ctx: &SceneContext, state: &SimState) -> Result<Observation> {
    if state.scene.scenario_id != ctx.scenario_id {
        return Err(FeaturesError::SimStateMismatch {
            scenario: ctx.scenario_id.clone(),
            reason: format!("state is of scenario {}", state.scene.scenario_id),
        });
    }
    let view = SimView::from_parts(&state.sim, &state.scene.metadata, &ctx.scenario_id)?;
    extract(ctx, &view, state.timestep)
}
