//! The IDM route policy for reactive sim agents (after Waymax's `IDMRoutePolicy`).
//!
//! The leader is the first valid object whose box overlaps one of
//! [`IdmParams::num_lookahead`] copies of the agent's box placed 1, 2, … 10 m ahead
//! along its heading; the gap s is that look-ahead distance (at least 0.1 m) and
//! v_lead the lowest speed among the objects hit there. With
//! s* = s0 + max(0, v·T + v(v − v_lead)/(2√(a·b))) (0 without a leader),
//! accel = a(1 − (v/v0)^δ − (s*/s)²) and v' = max(0, v + accel·dt). The agent then
//! advances v'·dt along its own logged path, starting from its projection onto the
//! closer of the two path segments at the nearest logged point, and stops at the
//! path's end.

use crate::dynamics::DT;
use crate::metrics::overlap::{has_overlap_prepared, PreparedBox};
use crate::state::{KinematicState, SimState};

/// IDM parameters (Waymax's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdmParams {
    /// v0 (m/s).
    pub desired_speed: f32,
    /// s0 (m).
    pub min_gap_m: f32,
    /// T (s).
    pub headway_s: f32,
    /// a (m/s²).
    pub max_accel: f32,
    /// b (m/s²).
    pub comfortable_braking: f32,
    /// δ.
    pub exponent: f32,
    /// How far ahead the look-ahead boxes reach (m).
    pub lookahead_m: f32,
    /// Number of look-ahead boxes, evenly spaced up to `lookahead_m`.
    pub num_lookahead: usize,
}

impl Default for IdmParams {
    fn default() -> Self {
        Self {
            desired_speed: 30.0,
            min_gap_m: 2.0,
            headway_s: 2.0,
            max_accel: 2.0,
            comfortable_braking: 4.0,
            exponent: 4.0,
            lookahead_m: 10.0,
            num_lookahead: 10,
        }
    }
}

/// Minimum gap to the leader used in the IDM formula (m).
const MIN_GAP_DIVISOR_M: f32 = 0.1;

/// The leader's gap and speed ahead of `object`, if any.
pub fn find_leader(state: &SimState, object: usize, p: &IdmParams) -> Option<(f32, f32)> {
    let sim = &state.sim;
    let t = state.timestep;
    let own = sim.box_at(object, t);
    let (s, c) = own.yaw.sin_cos();
    let others: Vec<(usize, PreparedBox)> = (0..sim.num_objects)
        .filter(|&j| j != object && sim.valid[sim.idx(j, t)])
        .map(|j| (j, PreparedBox::new(sim.box_at(j, t))))
        .collect();
    for k in 1..=p.num_lookahead {
        let d = p.lookahead_m * k as f32 / p.num_lookahead as f32;
        let mut ahead = own;
        ahead.x += d * c;
        ahead.y += d * s;
        let ahead = PreparedBox::new(ahead);
        let lowest = others
            .iter()
            .filter(|(_, b)| has_overlap_prepared(&ahead, b))
            .map(|(j, _)| sim.kinematic(*j, t).speed())
            .reduce(f32::min);
        if let Some(v_lead) = lowest {
            return Some((d.max(MIN_GAP_DIVISOR_M), v_lead));
        }
    }
    None
}

/// IDM acceleration for speed `v` with an optional leader (gap, speed).
pub fn idm_accel(v: f32, leader: Option<(f32, f32)>, p: &IdmParams) -> f32 {
    let free = (v / p.desired_speed).powf(p.exponent);
    let interaction = match leader {
        Some((gap, v_lead)) => {
            let s_star = p.min_gap_m
                + (v * p.headway_s
                    + v * (v - v_lead) / (2.0 * (p.max_accel * p.comfortable_braking).sqrt()))
                .max(0.0);
            (s_star / gap).powi(2)
        }
        None => 0.0,
    };
    p.max_accel * (1.0 - free - interaction)
}

/// One IDM step of `object` from the state's current step.
pub fn idm_step(state: &SimState, object: usize, p: &IdmParams) -> KinematicState {
    let t = state.timestep;
    let cur = state.sim.kinematic(object, t);
    let v = cur.speed();
    let accel = idm_accel(v, find_leader(state, object, p), p);
    let v_new = (v + accel * DT).max(0.0);
    let path = logged_path(state, object);
    match advance_along(&path, [cur.x as f64, cur.y as f64], (v_new * DT) as f64) {
        Some((xy, heading, at_end)) => {
            let speed = if at_end { 0.0 } else { v_new as f64 };
            KinematicState {
                x: xy[0] as f32,
                y: xy[1] as f32,
                yaw: heading as f32,
                vel_x: (speed * heading.cos()) as f32,
                vel_y: (speed * heading.sin()) as f32,
                valid: cur.valid,
            }
        }
        // No path to follow (never moved in the log): stay put.
        None => KinematicState {
            vel_x: 0.0,
            vel_y: 0.0,
            ..cur
        },
    }
}

/// The object's valid logged positions with repeated points dropped.
fn logged_path(state: &SimState, object: usize) -> Vec<[f64; 2]> {
    let log = state.log();
    let mut path: Vec<[f64; 2]> = Vec::with_capacity(log.num_steps);
    for t in 0..log.num_steps {
        let i = log.idx(object, t);
        if !log.valid[i] {
            continue;
        }
        let p = [log.x[i] as f64, log.y[i] as f64];
        if path
            .last()
            .is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-3)
        {
            path.push(p);
        }
    }
    path
}

/// Moves `dist` metres along `path` from the projection of `from` onto the closer
/// segment at the nearest path point. Returns the new point, the segment heading and whether the
/// end was reached; `None` for a path of fewer than two points.
fn advance_along(path: &[[f64; 2]], from: [f64; 2], dist: f64) -> Option<([f64; 2], f64, bool)> {
    if path.len() < 2 {
        return None;
    }
    let mut cum = Vec::with_capacity(path.len());
    let mut acc = 0.0;
    cum.push(0.0);
    for w in path.windows(2) {
        acc += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        cum.push(acc);
    }
    let total = acc;
    let nearest = (0..path.len())
        .min_by(|&a, &b| {
            let da = (path[a][0] - from[0]).hypot(path[a][1] - from[1]);
            let db = (path[b][0] - from[0]).hypot(path[b][1] - from[1]);
            da.total_cmp(&db)
        })
        .unwrap_or(0);
    // Project onto whichever segment next to the nearest point is closer.
    let candidates = [
        nearest.checked_sub(1),
        (nearest + 1 < path.len()).then_some(nearest),
    ];
    let s_cur = candidates
        .iter()
        .flatten()
        .map(|&seg| {
            let (a, b) = (path[seg], path[seg + 1]);
            let len = cum[seg + 1] - cum[seg];
            let u = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            let along = ((from[0] - a[0]) * u[0] + (from[1] - a[1]) * u[1]).clamp(0.0, len);
            let foot = [a[0] + along * u[0], a[1] + along * u[1]];
            let dist = (from[0] - foot[0]).hypot(from[1] - foot[1]);
            (dist, cum[seg] + along)
        })
        .min_by(|p, q| p.0.total_cmp(&q.0))
        .map_or(0.0, |(_, s)| s);
    let s_new = s_cur + dist;
    let at_end = s_new >= total;
    let s_new = s_new.min(total);
    // Segment containing s_new.
    let k = match cum.iter().position(|&c| c > s_new) {
        Some(i) => i.saturating_sub(1).min(path.len() - 2),
        None => path.len() - 2,
    };
    let (a, b) = (path[k], path[k + 1]);
    let len = cum[k + 1] - cum[k];
    let f = ((s_new - cum[k]) / len).clamp(0.0, 1.0);
    let xy = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
    let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
    Some((xy, heading, at_end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_road_accelerates_leader_brakes() {
        let p = IdmParams::default();
        // Free road at 10 m/s: a(1 − (1/3)^4) ≈ 1.975.
        let a = idm_accel(10.0, None, &p);
        assert!((a - 2.0 * (1.0 - (1.0f32 / 3.0).powi(4))).abs() < 1e-5);
        // Stopped leader 5 m ahead at 10 m/s: s* = 2 + 20 + 100/(2·√8) ≈ 39.68 → hard braking.
        let a = idm_accel(10.0, Some((5.0, 0.0)), &p);
        let s_star = 2.0 + 20.0 + 100.0 / (2.0 * 8.0f32.sqrt());
        assert!((a - 2.0 * (1.0 - (1.0f32 / 3.0).powi(4) - (s_star / 5.0).powi(2))).abs() < 1e-3);
        assert!(a < -100.0);
    }

    #[test]
    fn advance_follows_polyline_corner() {
        let path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let (xy, heading, end) = advance_along(&path, [8.0, 0.5], 4.0).expect("path");
        assert!(
            (xy[0] - 10.0).abs() < 1e-9 && (xy[1] - 2.0).abs() < 1e-9,
            "{xy:?}"
        );
        assert!((heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(!end);
        let (xy, _, end) = advance_along(&path, [8.0, 0.0], 100.0).expect("path");
        assert!(end && (xy[1] - 10.0).abs() < 1e-9);
        assert!(advance_along(&[[1.0, 1.0]], [0.0, 0.0], 1.0).is_none());
    }
}
