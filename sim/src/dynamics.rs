//! Waymax's `InvertibleBicycleModel` (dt 0.1 s, |a| ≤ 6 m/s², |κ| ≤ 0.3 1/m), forward
//! and inverse, in float32 with Waymax's operation order.
//!
//! Forward from (x, y, ψ, vx, vy), v = ‖v‖, a and κ clipped:
//! x' = x + vx·dt + ½a·cosψ·dt², y' likewise with sinψ, ψ' = wrap(ψ + κ(v·dt + ½a·dt²)),
//! v' = v + a·dt (not clamped at 0), (vx', vy') = v'(cosψ', sinψ').
//! Inverse from steps t, t+1: a = (v₁ − v₀)/dt; κ = wrap(ψ̂₁ − wrap(ψ₀)) / (v₀dt + ½a·dt²)
//! with ψ̂₁ = atan2(vy₁, vx₁), or wrap(ψ₁) when v₁ ≤ 0.6; κ = 0 if v₀ < 0.6 or v₁ < 0.6;
//! (a, κ) = 0 unless both steps are valid.
//!
//! Operation order follows what XLA compiles these expressions to on CPU, established
//! against the golden vectors: `x + vx·dt` and the curvature denominator are fused
//! multiply-adds, and the division by the constant dt is a multiplication by
//! `f32(1/dt)` = 10. With that, the golden `accel` and forward `x`/`y` are matched bit
//! for bit; the remaining ulp-level differences come from `atan2`/`sin`/`cos`.

use crate::geometry::wrap_yaw;
use crate::state::{KinematicState, Trajectory};

/// Step length (s).
pub const DT: f32 = 0.1;
/// `dt²` as Waymax forms it: the Python float `0.1**2` (0.010000000000000002) cast to
/// float32, which is the same float32 as `0.01`.
pub const DT_SQ: f32 = 0.01;
/// `f32(1 / f32(0.1))` = 10.0, the reciprocal XLA multiplies by instead of dividing by dt.
const INV_DT: f32 = 1.0 / DT;
/// Acceleration bound of the action space (m/s²).
pub const MAX_ACCEL: f32 = 6.0;
/// Curvature bound of the action space (1/m).
pub const MAX_CURVATURE: f32 = 0.3;
/// Below this speed (m/s) the inverse reports zero curvature and uses the box yaw.
pub const INVERSE_SPEED_LIMIT: f32 = 0.6;

/// A bicycle-model action.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Action {
    /// Acceleration (m/s²).
    pub accel: f32,
    /// Steering curvature (1/m).
    pub curvature: f32,
}

impl Action {
    /// Clipped to the action space, ±[`MAX_ACCEL`], ±[`MAX_CURVATURE`].
    #[inline]
    pub fn clipped(self) -> Self {
        Self {
            accel: self.accel.clamp(-MAX_ACCEL, MAX_ACCEL),
            curvature: self.curvature.clamp(-MAX_CURVATURE, MAX_CURVATURE),
        }
    }
}

/// One forward step (Waymax `compute_update`); the action is clipped first. The result's
/// `valid` is the input's (the action is taken as valid).
#[inline]
pub fn forward(s: &KinematicState, action: Action) -> KinematicState {
    let Action { accel, curvature } = action.clipped();
    let speed = s.speed();
    let (sin_yaw, cos_yaw) = s.yaw.sin_cos();
    let half_a = 0.5 * accel;
    let x = (half_a * cos_yaw).mul_add(DT_SQ, s.vel_x.mul_add(DT, s.x));
    let y = (half_a * sin_yaw).mul_add(DT_SQ, s.vel_y.mul_add(DT, s.y));
    let delta_yaw = curvature * speed.mul_add(DT, half_a * DT_SQ);
    let yaw = wrap_yaw(s.yaw + delta_yaw);
    let v = speed + accel * DT;
    let (sin_new, cos_new) = yaw.sin_cos();
    KinematicState {
        x,
        y,
        yaw,
        vel_x: v * cos_new,
        vel_y: v * sin_new,
        valid: s.valid,
    }
}

/// Unclipped inverse from two kinematic states (Waymax `compute_inverse` with
/// `estimate_yaw_with_velocity=True`): the action and whether both states are valid.
/// Invalid pairs give a zero action.
#[inline]
pub fn inverse_from_states(s0: &KinematicState, s1: &KinematicState) -> (Action, bool) {
    let valid = s0.valid && s1.valid;
    if !valid {
        return (Action::default(), false);
    }
    let v0 = s0.speed();
    let v1 = s1.speed();
    let accel = (v1 - v0) * INV_DT;
    let new_yaw = wrap_yaw(s1.yaw);
    let yaw = wrap_yaw(s0.yaw);
    let real_new_yaw = if v1.abs() <= INVERSE_SPEED_LIMIT {
        new_yaw
    } else {
        s1.vel_y.atan2(s1.vel_x)
    };
    let delta_yaw = wrap_yaw(real_new_yaw - yaw);
    let mut curvature = delta_yaw / v0.mul_add(DT, 0.5 * accel * DT_SQ);
    if v0.abs() < INVERSE_SPEED_LIMIT || v1.abs() < INVERSE_SPEED_LIMIT {
        curvature = 0.0;
    }
    (Action { accel, curvature }, true)
}

/// Waymax's step index for a transition starting at `t` (`lax.dynamic_slice` of size 2):
/// negative indices count from the end, then the start is clamped to `T − 2`.
#[inline]
pub fn transition_start(t: i64, num_steps: usize) -> usize {
    let n = num_steps as i64;
    let t = if t < 0 { t + n } else { t };
    t.clamp(0, (n - 2).max(0)) as usize
}

/// Unclipped inverse action of `object` for the transition `t → t+1` of `traj`
/// (`t` may be negative or past the end; see [`transition_start`]).
pub fn inverse_unclipped(traj: &Trajectory, object: usize, t: i64) -> (Action, bool) {
    let t = transition_start(t, traj.num_steps);
    inverse_from_states(&traj.kinematic(object, t), &traj.kinematic(object, t + 1))
}

/// Clipped inverse action (Waymax `InvertibleBicycleModel.inverse`).
pub fn inverse(traj: &Trajectory, object: usize, t: i64) -> (Action, bool) {
    let (a, valid) = inverse_unclipped(traj, object, t);
    (a.clipped(), valid)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(x: f32, y: f32, yaw: f32, vx: f32, vy: f32) -> KinematicState {
        KinematicState {
            x,
            y,
            yaw,
            vel_x: vx,
            vel_y: vy,
            valid: true,
        }
    }

    #[test]
    fn forward_straight_constant_accel() {
        // 10 m/s along +x, a = 2: x' = 1 + 0.01 = 1.01, v' = 10.2.
        let s = forward(
            &st(0.0, 0.0, 0.0, 10.0, 0.0),
            Action {
                accel: 2.0,
                curvature: 0.0,
            },
        );
        assert!((s.x - 1.01).abs() < 1e-6);
        assert_eq!(s.y, 0.0);
        assert!((s.vel_x - 10.2).abs() < 1e-5);
        assert_eq!(s.yaw, 0.0);
    }

    #[test]
    fn forward_clips_and_turns() {
        // κ clipped to 0.3, a to 6: Δψ = 0.3·(5·0.1 + 3·0.01) = 0.159.
        let s = forward(
            &st(0.0, 0.0, 0.0, 5.0, 0.0),
            Action {
                accel: 100.0,
                curvature: 1.0,
            },
        );
        assert!((s.yaw - 0.159).abs() < 1e-6, "{}", s.yaw);
        let v = (s.vel_x * s.vel_x + s.vel_y * s.vel_y).sqrt();
        assert!((v - 5.6).abs() < 1e-5);
        // Speed is not clamped at zero.
        let s = forward(
            &st(0.0, 0.0, 0.0, 0.1, 0.0),
            Action {
                accel: -6.0,
                curvature: 0.0,
            },
        );
        assert!((s.vel_x + 0.5).abs() < 1e-6, "{}", s.vel_x);
    }

    #[test]
    fn inverse_recovers_forward_velocity() {
        let s0 = st(1.0, 2.0, 0.3, 8.0 * 0.3f32.cos(), 8.0 * 0.3f32.sin());
        let a = Action {
            accel: 1.5,
            curvature: 0.05,
        };
        let s1 = forward(&s0, a);
        let (b, valid) = inverse_from_states(&s0, &s1);
        assert!(valid);
        assert!((b.accel - a.accel).abs() < 1e-4, "{b:?}");
        assert!((b.curvature - a.curvature).abs() < 1e-4, "{b:?}");
    }

    #[test]
    fn inverse_slow_and_invalid() {
        let s0 = st(0.0, 0.0, 0.0, 0.5, 0.0);
        let s1 = st(0.0, 0.0, 1.0, 0.55, 0.3);
        let (a, valid) = inverse_from_states(&s0, &s1);
        assert!(valid);
        assert_eq!(a.curvature, 0.0);
        let mut s1b = s1;
        s1b.valid = false;
        assert_eq!(inverse_from_states(&s0, &s1b), (Action::default(), false));
    }

    #[test]
    fn transition_index_quirk() {
        assert_eq!(transition_start(-1, 91), 89);
        assert_eq!(transition_start(0, 91), 0);
        assert_eq!(transition_start(89, 91), 89);
        assert_eq!(transition_start(90, 91), 89);
    }
}
