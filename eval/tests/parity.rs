//! Backend parity on hand-built road scenes: a backend against itself agrees exactly, and
//! a backend that moves the SDC by 1 cm at one step is caught at that step only.

mod common;

use std::sync::Arc;

use eval::parity::{run_parity, POSE_TOL_M};
use eval::{BackendError, EvalConfig, NativeBackend, SdcDriver, StepBackend};
use sim::agents::BatchPolicy;
use sim::rollout::{Episode, RolloutConfig};
use sim::state::Scene;

/// The native simulator with the SDC's x at `timestep` moved by `dx` metres afterwards.
struct Shifted {
    timestep: usize,
    dx: f32,
}

impl StepBackend for Shifted {
    fn name(&self) -> &str {
        "shifted"
    }

    fn rollout_batch(
        &mut self,
        scenes: &[Arc<Scene>],
        policy: &mut dyn BatchPolicy,
        cfg: &RolloutConfig,
    ) -> Result<Vec<Episode>, BackendError> {
        let mut eps = NativeBackend.rollout_batch(scenes, policy, cfg)?;
        for e in &mut eps {
            let sdc = e.state.scene.sdc_index();
            let i = e.state.sim.idx(sdc, self.timestep);
            e.state.sim.x[i] += self.dx;
        }
        Ok(eps)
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
