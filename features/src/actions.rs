//! Expert actions: the bicycle-model inverse of the logged SDC step t → t+1 (method §5),
//! clipped to the action box. The inverse itself is the simulator's
//! ([`sim::dynamics::inverse_from_states`]), so labels and closed-loop dynamics agree.

use sim::geometry::wrap_yaw;
use sim::KinematicState;
use womd::Scenario;

pub use sim::dynamics::{Action, DT, MAX_ACCEL, MAX_CURVATURE};

/// Simulation step (s), for f64 arithmetic.
pub const DT_S_F64: f64 = 0.1;

/// The logged kinematic state of `object` at `step` in the simulator's float32 convention
/// (positions cast to f32, yaw through the simulator's wrap); `None` when out of range.
pub fn logged_kinematics(
    scenario: &Scenario,
    object: usize,
    step: usize,
) -> Option<KinematicState> {
    let o = &scenario.objects;
    if object >= o.num_objects || step >= o.num_steps {
        return None;
    }
    let i = o.idx(object, step);
    Some(KinematicState {
        x: o.x[i] as f32,
        y: o.y[i] as f32,
        yaw: wrap_yaw(o.yaw[i]),
        vel_x: o.vel_x[i],
        vel_y: o.vel_y[i],
        valid: o.valid[i],
    })
}

/// The SDC's clipped expert action for t → t+1; `None` unless the SDC is valid at both steps.
pub fn expert_action(scenario: &Scenario, t: usize) -> Option<Action> {
    let sdc = scenario.sdc_index;
    let s0 = logged_kinematics(scenario, sdc, t)?;
    let s1 = logged_kinematics(scenario, sdc, t + 1)?;
    let (action, valid) = sim::inverse_from_states(&s0, &s1);
    valid.then(|| action.clipped())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::SceneBuilder;
    use womd::ObjectType;

    fn two_steps(v0: (f32, f32, f32), v1: (f32, f32, f32)) -> Scenario {
        let mut b = SceneBuilder::new("a", 2);
        let sdc = b.object(
            ObjectType::Vehicle,
            4.0,
            2.0,
            vec![
                Some((0.0, 0.0, v0.0, v0.1, v0.2)),
                Some((1.0, 0.0, v1.0, v1.1, v1.2)),
            ],
        );
        b.sdc(sdc);
        b.build()
    }

    #[test]
    fn straight_acceleration_is_clipped() {
        // 10 → 11 m/s along +x: a = 10 m/s², clipped to 6; no turn.
        let s = two_steps((0.0, 10.0, 0.0), (0.0, 11.0, 0.0));
        assert_eq!(
            expert_action(&s, 0),
            Some(Action {
                accel: 6.0,
                curvature: 0.0
            })
        );
        assert_eq!(expert_action(&s, 1), None);
    }

    #[test]
    fn constant_speed_turn() {
        // 10 m/s, heading turns by 0.05 rad over one step: κ = 0.05 / (10·0.1) = 0.05 1/m.
        let s = two_steps(
            (0.0, 10.0, 0.0),
            (0.05, 10.0 * 0.05f32.cos(), 10.0 * 0.05f32.sin()),
        );
        let a = expert_action(&s, 0).unwrap();
        assert!(a.accel.abs() < 1e-3, "{a:?}");
        assert!((a.curvature - 0.05).abs() < 1e-4, "{a:?}");
    }
}
