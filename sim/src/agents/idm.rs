//! The IDM route policy for reactive sim agents, with the semantics of Waymax's
//! `IDMRoutePolicy` at its defaults (`waymax/agents/waypoint_following_agent.py`), in
//! float32; `orchestrator parity --sim-agents idm` checks it against the real Waymax.
//!
//! * **Which objects**: every object but the SDC, less those whose logged box overlaps
//!   another object's logged box at step 0 (Waymax's `PlanningAgentEnvironment` leaves
//!   them, likely articulated buses or pick-ups, on log replay). Padding and objects
//!   invalid at step 0 take part in that test with their −1-filled boxes, as in Waymax.
//! * **Leader**: copies of the agent's current box at 0, 1, …, 10 m ahead along its
//!   heading; the first copy overlapping another valid object's current box gives the
//!   gap s (the distance to that copy, 0.1 m when it is the agent's own place) and
//!   v_lead (the lowest speed among the objects it overlaps).
//! * **Speed**: s* = s0 + max(0, v·T + v(v − v_lead)/(2√(a·b))) (0 without a leader),
//!   accel = a(1 − (v/v0)^δ − (s*/s)²), v' = max(0, v + accel·dt).
//! * **Move**: the agent advances (v + v')/2·dt along its current heading, and the point
//!   is projected onto the line through the nearest valid logged point (over the whole
//!   log) along that point's logged heading, which becomes the new heading. The new
//!   velocity is v' along the *current* heading; once the nearest logged point is the
//!   last valid one (within 5 cm), or farther than 5 m, the velocity is kept instead
//!   and the agent keeps going along that last line (Waymax's `invalidate_on_end=False`).
//!   A controlled object valid at t stays valid.

use crate::dynamics::DT;
use crate::geometry::Box2;
use crate::metrics::overlap::{has_overlap_prepared, PreparedBox};
use crate::state::{KinematicState, Scene, SimState, Trajectory};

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
    /// Number of look-ahead boxes ahead of the current one, evenly spaced up to
    /// `lookahead_m`.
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

/// Gap used when the leader overlaps the agent's own box (m).
const MIN_GAP_M: f32 = 0.1;
/// Distance from the last valid logged point at which the end of the log is reached (m).
const END_OF_LOG_M: f32 = 5e-2;
/// Distance from the nearest logged point beyond which the agent counts as off its log (m).
const OFF_LOG_M: f32 = 5.0;

/// Per object of `log`: whether its logged box at step 0 overlaps another object's logged box
/// at step 0 (`[N]`, O(N²); [`Scene::overlapping_at_start`] computes it once per scene).
pub fn overlapping_at_start(log: &Trajectory) -> Vec<bool> {
    let boxes: Vec<PreparedBox> = (0..log.num_objects)
        .map(|o| PreparedBox::new(log.box_at(o, 0)))
        .collect();
    (0..boxes.len())
        .map(|o| {
            (0..boxes.len())
                .filter(|&j| j != o)
                .any(|j| has_overlap_prepared(&boxes[o], &boxes[j]))
        })
        .collect()
}

/// Whether the IDM agents control `object`: not the SDC, and its logged box at step 0
/// overlaps no other object's logged box at step 0.
pub fn controls(scene: &Scene, object: usize) -> bool {
    object != scene.sdc_index() && !scene.overlapping_at_start()[object]
}

/// Every valid object's box at the state's current step, prepared once for all of the
/// step's leader searches (with each object's speed), in object order.
pub struct StepBoxes {
    boxes: Vec<(usize, PreparedBox, f32)>,
}

impl StepBoxes {
    /// Collects the boxes and speeds of the objects valid at `state`'s current step.
    pub fn of(state: &SimState) -> Self {
        let (sim, t) = (&state.sim, state.timestep);
        let boxes = (0..sim.num_objects)
            .filter(|&j| sim.valid[sim.idx(j, t)])
            .map(|j| {
                let b = PreparedBox::new(sim.box_at(j, t));
                (j, b, sim.kinematic(j, t).speed())
            })
            .collect();
        Self { boxes }
    }
}

/// The leader's gap and speed ahead of `object`, if any; `boxes` are the state's
/// [`StepBoxes`].
pub fn find_leader(
    state: &SimState,
    object: usize,
    p: &IdmParams,
    boxes: &StepBoxes,
) -> Option<(f32, f32)> {
    let own = state.sim.box_at(object, state.timestep);
    let (s, c) = own.yaw.sin_cos();
    let reach = Reach::new(&own, c, s, p.lookahead_m);
    let others: Vec<&(usize, PreparedBox, f32)> = boxes
        .boxes
        .iter()
        .filter(|(j, b, _)| *j != object && reach.may_touch(&b.b))
        .collect();
    for k in 0..=p.num_lookahead {
        let d = p.lookahead_m * k as f32 / p.num_lookahead as f32;
        let ahead = ahead_of(&own, c, s, d);
        let ahead_box = PreparedBox::new(ahead);
        let lowest = others
            .iter()
            .filter(|(_, b, _)| has_overlap_prepared(&ahead_box, b))
            .map(|(_, _, v)| *v)
            .reduce(f32::min);
        if let Some(v_lead) = lowest {
            let (dx, dy) = (own.x - ahead.x, own.y - ahead.y);
            let gap = dx.mul_add(dx, dy * dy).sqrt();
            return Some((if gap == 0.0 { MIN_GAP_M } else { gap }, v_lead));
        }
    }
    None
}

/// `own` moved `d` metres along its heading (cosine `c`, sine `s`).
fn ahead_of(own: &Box2, c: f32, s: f32, d: f32) -> Box2 {
    Box2 {
        x: c.mul_add(d, own.x),
        y: s.mul_add(d, own.y),
        ..*own
    }
}

/// The region the look-ahead boxes sweep: the segment their centres lie on and the box's
/// circumscribed radius. An object whose circle stays clear of it by more than float32
/// rounding can overlap none of the boxes, so it is left out before the exact tests (most
/// objects of a scene: it makes the leader search about linear in them, same result).
struct Reach {
    x: f64,
    y: f64,
    c: f64,
    s: f64,
    len: f64,
    radius: f64,
    scale: f64,
}

impl Reach {
    fn new(own: &Box2, c: f32, s: f32, lookahead_m: f32) -> Self {
        Self {
            x: own.x as f64,
            y: own.y as f64,
            c: c as f64,
            s: s as f64,
            len: lookahead_m as f64,
            radius: own.radius() as f64,
            scale: own.x.abs().max(own.y.abs()) as f64 + lookahead_m as f64,
        }
    }

    fn may_touch(&self, b: &Box2) -> bool {
        let (dx, dy) = (b.x as f64 - self.x, b.y as f64 - self.y);
        let along = (dx * self.c + dy * self.s).clamp(0.0, self.len);
        let (ex, ey) = (dx - along * self.c, dy - along * self.s);
        let scale = self.scale.max(b.x.abs().max(b.y.abs()) as f64);
        // Wider than the exact test's own prefilter (1e-3 + 1e-5·scale) by the rounding of
        // the boxes' centres computed in float32 along the heading.
        let reach = self.radius + b.radius() as f64 + 1e-2 + 4e-5 * scale;
        ex * ex + ey * ey <= reach * reach
    }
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

/// One IDM step of `object` from the state's current step (`boxes`: its [`StepBoxes`]).
pub fn idm_step(
    state: &SimState,
    object: usize,
    p: &IdmParams,
    boxes: &StepBoxes,
) -> KinematicState {
    let t = state.timestep;
    let cur = state.sim.kinematic(object, t);
    let v = cur.speed();
    let accel = idm_accel(v, find_leader(state, object, p, boxes), p);
    let v_new = DT.mul_add(accel, v).max(0.0);
    follow_log(state.log(), object, &cur, v, v_new)
}

/// The nearest valid logged point of `object` to `(x, y)` (the first on ties) and its
/// distance; `None` when the object is never valid.
fn nearest_logged(log: &Trajectory, object: usize, x: f32, y: f32) -> Option<(usize, f32)> {
    (0..log.num_steps)
        .filter(|&k| log.valid[log.idx(object, k)])
        .map(|k| {
            let i = log.idx(object, k);
            let (dx, dy) = (log.x[i] - x, log.y[i] - y);
            (i, dx.mul_add(dx, dy * dy).sqrt())
        })
        .fold(None, |best: Option<(usize, f32)>, (i, d)| match best {
            Some((_, bd)) if bd <= d => best,
            _ => Some((i, d)),
        })
}

/// Waymax's move along the log: advance `(v + v_new)/2·dt` along the current heading,
/// project onto the line of the nearest logged point, take that point's heading.
fn follow_log(
    log: &Trajectory,
    object: usize,
    cur: &KinematicState,
    v: f32,
    v_new: f32,
) -> KinematicState {
    let (sin_yaw, cos_yaw) = cur.yaw.sin_cos();
    let travel = (v_new + v) / 2.0 * DT;
    let x = travel.mul_add(cos_yaw, cur.x);
    let y = travel.mul_add(sin_yaw, cur.y);
    let Some((i, dist)) = nearest_logged(log, object, x, y) else {
        // Never valid in the log: nothing to follow (Waymax would project onto −1 padding).
        return KinematicState { x, y, ..*cur };
    };
    let last = (0..log.num_steps)
        .rev()
        .find(|&k| log.valid[log.idx(object, k)])
        .map_or(log.idx(object, 0), |k| log.idx(object, k));
    let (src_x, src_y, src_yaw) = (log.x[i], log.y[i], log.yaw[i]);
    let (ex, ey) = (log.x[last] - src_x, log.y[last] - src_y);
    let reached_end = ex.mul_add(ex, ey * ey).sqrt() < END_OF_LOG_M || dist > OFF_LOG_M;
    let (s, c) = src_yaw.sin_cos();
    let along = c.mul_add(x - src_x, s * (y - src_y));
    let (vel_x, vel_y) = if reached_end {
        (cur.vel_x, cur.vel_y)
    } else {
        (v_new * cos_yaw, v_new * sin_yaw)
    };
    KinematicState {
        x: c.mul_add(along, src_x),
        y: s.mul_add(along, src_y),
        yaw: src_yaw,
        vel_x,
        vel_y,
        valid: cur.valid,
    }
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
    fn the_reach_prefilter_keeps_every_object_a_look_ahead_box_overlaps() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let p = IdmParams::default();
        let (mut kept, mut touched, mut left_out) = (0, 0, 0);
        for _ in 0..200_000 {
            // Far from the origin too, where float32 spacing is coarse.
            let base = if rng.gen_bool(0.5) { 0.0 } else { 5_000.0 };
            let own = Box2 {
                x: base + rng.gen_range(-5.0..5.0),
                y: base + rng.gen_range(-5.0..5.0),
                yaw: rng.gen_range(-3.2..3.2),
                length: rng.gen_range(0.5..12.0),
                width: rng.gen_range(0.5..3.0),
            };
            let other = Box2 {
                x: own.x + rng.gen_range(-25.0..25.0),
                y: own.y + rng.gen_range(-25.0..25.0),
                yaw: rng.gen_range(-3.2..3.2),
                length: rng.gen_range(0.5..12.0),
                width: rng.gen_range(0.5..3.0),
            };
            let (s, c) = own.yaw.sin_cos();
            let reach = Reach::new(&own, c, s, p.lookahead_m);
            let overlaps = (0..=p.num_lookahead).any(|k| {
                let d = p.lookahead_m * k as f32 / p.num_lookahead as f32;
                crate::metrics::overlap::has_overlap(&ahead_of(&own, c, s, d), &other)
            });
            let may = reach.may_touch(&other);
            assert!(
                !overlaps || may,
                "left out an overlapping object: {own:?} {other:?}"
            );
            touched += overlaps as usize;
            kept += may as usize;
            left_out += !may as usize;
        }
        // Both outcomes occur, and most far objects are left out.
        assert!(
            touched > 10_000 && left_out > 100_000,
            "{touched} {kept} {left_out}"
        );
    }

    /// One object whose log runs along +x at 1 m per step from x = 0, valid 0..n.
    fn straight_log(n: usize) -> Trajectory {
        let mut log = Trajectory::filled_invalid(1, n);
        for t in 0..n {
            log.set_kinematic(
                0,
                t,
                &KinematicState {
                    x: t as f32,
                    y: 0.0,
                    yaw: 0.0,
                    vel_x: 10.0,
                    vel_y: 0.0,
                    valid: true,
                },
            );
        }
        log
    }

    fn at(x: f32, y: f32, yaw: f32, vel_x: f32) -> KinematicState {
        KinematicState {
            x,
            y,
            yaw,
            vel_x,
            vel_y: 0.0,
            valid: true,
        }
    }

    #[test]
    fn moves_by_the_mean_speed_and_projects_onto_the_log_line() {
        let log = straight_log(10);
        // 0.5 m off the line, heading slightly left: the projection puts it back on y = 0
        // with the logged heading; the velocity keeps the current heading.
        let cur = at(2.0, 0.5, 0.1, 4.0);
        let s = follow_log(&log, 0, &cur, 4.0, 6.0);
        let travel = 0.5f32;
        assert!((s.x - (2.0 + travel * 0.1f32.cos())).abs() < 1e-6, "{s:?}");
        assert_eq!((s.y, s.yaw), (0.0, 0.0));
        assert!((s.vel_x - 6.0 * 0.1f32.cos()).abs() < 1e-6);
        assert!((s.vel_y - 6.0 * 0.1f32.sin()).abs() < 1e-6);
    }

    #[test]
    fn at_the_end_of_the_log_it_keeps_its_velocity_and_goes_on() {
        let log = straight_log(10);
        // Nearest logged point is the last one (x = 9): velocity kept, position extrapolated.
        let cur = at(9.0, 0.0, 0.0, 3.0);
        let s = follow_log(&log, 0, &cur, 3.0, 3.2);
        assert_eq!((s.vel_x, s.vel_y), (3.0, 0.0));
        assert!((s.x - 9.31).abs() < 1e-5, "{s:?}");
        // More than 5 m off the log counts as the end too.
        let far = at(4.0, 6.0, 0.0, 3.0);
        let s = follow_log(&log, 0, &far, 3.0, 3.2);
        assert_eq!(s.vel_x, 3.0);
        assert_eq!(s.y, 0.0);
    }

    #[test]
    fn initially_overlapping_objects_are_not_controlled() {
        // Objects 0 and 1 overlap at step 0; object 2 is alone; object 0 is the SDC.
        let mut log = Trajectory::filled_invalid(3, 2);
        for (o, x) in [(0, 0.0), (1, 1.0), (2, 50.0)] {
            for t in 0..2 {
                log.set_kinematic(o, t, &at(x, 0.0, 0.0, 0.0));
                let i = log.idx(o, t);
                (log.length[i], log.width[i]) = (4.0, 2.0);
            }
        }
        assert_eq!(overlapping_at_start(&log), [true, true, false]);
    }
}
