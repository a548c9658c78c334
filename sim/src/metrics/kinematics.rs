//! `kinematic_infeasibility` (Waymax `KinematicsInfeasibilityMetric`, dt 0.1,
//! max_acc 10.4, max_steering 0.3): 1 if the unclipped inverse bicycle action of the
//! transition t−1 → t has |a| > 10.4 + 1e-3 or |κ| > 0.3 + 1e-3; valid where both steps
//! are valid. At t = 0 Waymax's slice index −1 wraps, so it reports 89 → 90.

use super::MetricResult;
use crate::dynamics::{inverse_unclipped, Action};
use crate::state::Trajectory;

/// Acceleration magnitude above which a transition is infeasible (m/s²), as Waymax's
/// Python float.
pub const KIM_MAX_ACCEL: f64 = 10.4;
/// Curvature magnitude above which a transition is infeasible (1/m), as a Python float.
pub const KIM_MAX_CURVATURE: f64 = 0.3;
/// Waymax's `_KIM_EPSILON`; the thresholds are formed in float64 then used as float32.
pub const KIM_EPSILON: f64 = 1e-3;

/// Whether an unclipped action exceeds the feasibility bounds.
#[inline]
pub fn is_infeasible(a: Action) -> bool {
    let max_acc = (KIM_MAX_ACCEL + KIM_EPSILON) as f32;
    let max_k = (KIM_MAX_CURVATURE + KIM_EPSILON) as f32;
    a.accel.abs() > max_acc || a.curvature.abs() > max_k
}

/// The metric of every object at step `t`, with the unclipped actions it tested.
pub fn kinematic_infeasibility(traj: &Trajectory, t: usize) -> (MetricResult, Vec<Action>) {
    let n = traj.num_objects;
    let mut out = MetricResult {
        value: Vec::with_capacity(n),
        valid: Vec::with_capacity(n),
    };
    let mut actions = Vec::with_capacity(n);
    for o in 0..n {
        let (a, valid) = inverse_unclipped(traj, o, t as i64 - 1);
        out.value.push(if is_infeasible(a) { 1.0 } else { 0.0 });
        out.valid.push(valid);
        actions.push(a);
    }
    (out, actions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds() {
        // 10.4 itself is feasible, 10.402 is not; the bounds are 10.4 + 1e-3, 0.3 + 1e-3.
        let f = |a, k| {
            is_infeasible(Action {
                accel: a,
                curvature: k,
            })
        };
        assert!(!f(10.4, 0.0));
        assert!(!f(-10.4005, 0.3005));
        assert!(f(10.402, 0.0));
        assert!(f(0.0, -0.302));
    }

    #[test]
    fn t0_reports_last_transition() {
        // Object 0 jumps in speed only between the last two steps.
        let mut tr = Trajectory::filled_invalid(1, 4);
        for t in 0..4 {
            let i = tr.idx(0, t);
            tr.valid[i] = true;
            tr.x[i] = 0.0;
            tr.y[i] = 0.0;
            tr.yaw[i] = 0.0;
            tr.vel_x[i] = if t == 3 { 5.0 } else { 1.0 };
            tr.vel_y[i] = 0.0;
        }
        let (r0, a0) = kinematic_infeasibility(&tr, 0);
        assert_eq!(r0.value, vec![1.0]);
        assert!((a0[0].accel - 40.0).abs() < 1e-4);
        let (r1, _) = kinematic_infeasibility(&tr, 1);
        assert_eq!(r1.value, vec![0.0]);
        assert_eq!(kinematic_infeasibility(&tr, 3).0.value, vec![1.0]);
    }
}
