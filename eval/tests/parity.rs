//! Backend parity on hand-built road scenes: a backend against itself agrees exactly, and
//! a backend that moves the SDC by 1 cm at one step is caught at that step only.

mod common;

use std::sync::Arc;

use eval::backend::{boxed, BackendSession};
use eval::parity::{run_parity, POSE_TOL_M};
use eval::{BackendError, EvalConfig, NativeBackend, SdcDriver, StepBackend};
use sim::metrics::StepMetrics;
use sim::rollout::{NativeSession, RolloutConfig, Session};
use sim::state::{Scene, SimState};
use sim::{Action, SimError};

/// The native simulator with the SDC's x at `timestep` moved by `dx` metres once the
/// rollout is over (nothing downstream of the step sees it).
struct Shifted {
    timestep: usize,
    dx: f32,
}

struct ShiftedSession {
    inner: NativeSession,
    timestep: usize,
    dx: f32,
}

impl Session for ShiftedSession {
    type Error = SimError;

    fn reset(&mut self) -> Result<Vec<StepMetrics>, SimError> {
        self.inner.reset()
    }

    fn states(&self) -> &[SimState] {
        self.inner.states()
    }

    fn step(&mut self, actions: &[Option<Action>]) -> Result<Vec<StepMetrics>, SimError> {
        self.inner.step(actions)
    }

    fn finish(&mut self) -> Vec<SimState> {
        let mut states = self.inner.finish();
        for s in &mut states {
            let i = s.sim.idx(s.scene.sdc_index(), self.timestep);
            s.sim.x[i] += self.dx;
        }
        states
    }
}

impl StepBackend for Shifted {
    fn name(&self) -> &str {
        "shifted"
    }

    fn start<'a>(
        &'a mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
        _controls_sdc: bool,
    ) -> Result<BackendSession<'a>, BackendError> {
        Ok(boxed(ShiftedSession {
            inner: NativeSession::new(scenes, cfg),
            timestep: self.timestep,
            dx: self.dx,
        }))
    }
}

fn scenarios() -> Vec<womd::Scenario> {
    vec![
        common::build_road("a", common::straight(8.0)),
        common::build_road("b", common::along_x(|t| 4.0 + 0.05 * t as f64)),
    ]
}

#[test]
fn a_backend_agrees_with_itself() {
    let cfg = EvalConfig::default();
    let r = run_parity(
        &scenarios(),
        SdcDriver::ExpertActions,
        &cfg,
        &mut NativeBackend,
        &mut NativeBackend,
    )
    .unwrap();
    let s = &r.summary;
    assert_eq!((s.episodes, s.steps), (2, 2 * 81));
    assert_eq!((s.max_pos_m, s.max_yaw_rad, s.max_vel_mps), (0.0, 0.0, 0.0));
    assert_eq!(
        s.overlap_mismatches + s.offroad_mismatches + s.valid_mismatches,
        0
    );
    assert!(s.within_tolerance);
    // Both backends timed with and without metrics.
    assert_eq!(r.timings.len(), 4);
}

#[test]
fn a_pose_difference_is_caught_at_its_step() {
    let cfg = EvalConfig::default();
    let mut shifted = Shifted {
        timestep: 50,
        dx: 0.01,
    };
    let r = run_parity(
        &scenarios(),
        SdcDriver::ConstantVelocity,
        &cfg,
        &mut NativeBackend,
        &mut shifted,
    )
    .unwrap();
    let s = &r.summary;
    assert!(!s.within_tolerance);
    assert!((s.max_sdc_pos_m - 0.01).abs() < 1e-4, "{}", s.max_sdc_pos_m);
    assert!(s.max_sdc_pos_m > POSE_TOL_M);
    let off: Vec<usize> = r
        .steps
        .iter()
        .filter(|d| d.sdc_pos_m > 0.0)
        .map(|d| d.timestep)
        .collect();
    assert_eq!(off, vec![50, 50], "one step per episode");
}
