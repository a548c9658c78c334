//! Collision attribution: whether the SDC is at fault for its first collision under a
//! protocol (`docs/evaluation.md`, "Collision attribution").
//!
//! Fault is judged against the log, the only account of what the other road users
//! expected: a contact is excused when the log explains it, and the SDC is at fault
//! otherwise. At the first step `t` the protocol flags, each object the protocol finds
//! overlapping the SDC is excused when
//!
//! - **the logged pose overlaps it** ([`Excuse::LoggedPoseOverlaps`]): the SDC's
//!   *logged* box at `t` overlaps the object's box at `t` too (the human, where it was,
//!   had the same contact), or
//! - **rear-ended while trailing** ([`Excuse::RearEndedWhileTrailing`]): the object
//!   drove into the SDC's rear ([`RearEnd`]) while the SDC is on its logged path but
//!   behind its logged progress ([`Trail`]) — it occupies road the human had already
//!   left, which a follower replaying its log drives into without reacting.
//!
//! The collision is the SDC's fault when any overlapping object is not excused.

use std::f64::consts::FRAC_PI_4;

use sim::metrics::overlap::has_overlap;
use sim::state::Trajectory;

use super::EpisodeView;
use crate::geom::{dist, project, wrap};

/// Largest |heading difference| (rad) between a follower and the SDC: 45° keeps followers
/// through curves (two cars 6 m apart on a 7.6 m radius differ by 45°) and merging
/// behind the SDC, and excludes crossing traffic (≈ 90°).
pub const FOLLOWER_HEADING_TOL_RAD: f64 = FRAC_PI_4;
/// Largest distance (m) from the SDC's centre to its logged path for it to still be in
/// the lane the human drove: half of a 3.5 m lane (assuming the human kept to the lane
/// centre). A lane change moves the centre a whole lane width.
pub const ON_LOGGED_PATH_M: f64 = 1.75;
/// Smallest shortfall (m) of the SDC's progress along its logged path against the
/// logged progress at the same step for it to trail the log: ten times the float32
/// position round-off of WOMD coordinates (ulp ≤ 1e-3 m below 16 km), so an SDC on
/// its log is never taken for one behind it.
pub const TRAIL_MIN_M: f64 = 0.1;

/// Why one overlapping object does not make the collision the SDC's fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Excuse {
    /// The SDC's logged box overlaps the object at the same step.
    LoggedPoseOverlaps,
    /// The object ran into the SDC's rear while the SDC trailed its log on its logged path.
    RearEndedWhileTrailing,
}

/// The other object, in the SDC's frame at one step, as the rear-end test reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RearEnd {
    /// The object's centre along the SDC's heading from the SDC's centre (m; < 0 behind).
    pub lon: f64,
    /// The object's centre across the SDC's heading (m; > 0 left).
    pub lat: f64,
    /// The object's heading minus the SDC's, wrapped to [−π, π).
    pub heading_diff: f64,
    /// The object's velocity along the SDC's heading minus the SDC's forward speed along
    /// it (its backward speed counts as 0: backing into an object is not being hit).
    pub closing_mps: f64,
}

impl RearEnd {
    /// `other` relative to `sdc` at step `t` of `traj`.
    pub fn at(traj: &Trajectory, sdc: usize, other: usize, t: usize) -> Self {
        let s = traj.kinematic(sdc, t);
        let o = traj.kinematic(other, t);
        let yaw = s.yaw as f64;
        let (sin, cos) = yaw.sin_cos();
        let d = [o.x as f64 - s.x as f64, o.y as f64 - s.y as f64];
        let along = |vx: f32, vy: f32| vx as f64 * cos + vy as f64 * sin;
        Self {
            lon: d[0] * cos + d[1] * sin,
            lat: -d[0] * sin + d[1] * cos,
            heading_diff: wrap(o.yaw as f64 - yaw),
            closing_mps: along(o.vel_x, o.vel_y) - along(s.vel_x, s.vel_y).max(0.0),
        }
    }

    /// Whether this is a rear-end by a follower on an SDC of length `sdc_length`: the
    /// object's centre lies in the 90° wedge opening backwards from the middle of the
    /// SDC's rear bumper (behind it by at least its lateral offset), its heading agrees
    /// with the SDC's within [`FOLLOWER_HEADING_TOL_RAD`], and it is closing in.
    pub fn is_rear_end(&self, sdc_length: f64) -> bool {
        self.lon <= -sdc_length / 2.0 - self.lat.abs()
            && self.heading_diff.abs() <= FOLLOWER_HEADING_TOL_RAD
            && self.closing_mps > 0.0
    }
}

/// The SDC's simulated centre against its logged path up to one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trail {
    /// Distance (m) from the SDC's centre to the polyline of its valid logged positions
    /// at steps 0..=t.
    pub offset: f64,
    /// The logged progress at `t` (that polyline's length) minus the arc length of the
    /// SDC's projection onto it (m; > 0 behind the log).
    pub shortfall: f64,
}

impl Trail {
    /// The SDC of `sim` at `t` against `log`; `None` when either is invalid at `t`.
    pub fn at(sim: &Trajectory, log: &Trajectory, sdc: usize, t: usize) -> Option<Self> {
        let s = sim.kinematic(sdc, t);
        if !s.valid || t >= log.num_steps || !log.valid[log.idx(sdc, t)] {
            return None;
        }
        let path: Vec<[f64; 2]> = (0..=t)
            .map(|k| log.kinematic(sdc, k))
            .filter(|k| k.valid)
            .map(|k| [k.x as f64, k.y as f64])
            .collect();
        let length: f64 = path.windows(2).map(|w| dist(w[0], w[1])).sum();
        let pr = project([s.x as f64, s.y as f64], &path)?;
        Some(Self {
            offset: pr.distance,
            shortfall: length - pr.arc_length,
        })
    }

    /// On the logged path ([`ON_LOGGED_PATH_M`]) and behind the log ([`TRAIL_MIN_M`]).
    pub fn is_trailing(&self) -> bool {
        self.offset <= ON_LOGGED_PATH_M && self.shortfall >= TRAIL_MIN_M
    }
}

/// Why the contact of the SDC with `other` at step `t` is not the SDC's fault, `None`
/// when it is. `sim` is the simulated trajectory, `log` the logged one (same objects and
/// sizes); the SDC is valid at `t` wherever a protocol flags a collision.
pub fn excuse(
    sim: &Trajectory,
    log: &Trajectory,
    sdc: usize,
    other: usize,
    t: usize,
) -> Option<Excuse> {
    let logged_sdc_valid = t < log.num_steps && log.valid[log.idx(sdc, t)];
    if logged_sdc_valid && has_overlap(&log.box_at(sdc, t), &sim.box_at(other, t)) {
        return Some(Excuse::LoggedPoseOverlaps);
    }
    let rear_end = RearEnd::at(sim, sdc, other, t).is_rear_end(sim.length[sim.idx(sdc, t)] as f64);
    let trailing = Trail::at(sim, log, sdc, t).is_some_and(|tr| tr.is_trailing());
    (rear_end && trailing).then_some(Excuse::RearEndedWhileTrailing)
}

/// Whether the SDC is at fault for its contact at `t` with `colliders` (the objects the
/// protocol found overlapping it): when any of them is not excused.
pub fn at_fault(
    sim: &Trajectory,
    log: &Trajectory,
    sdc: usize,
    t: usize,
    colliders: impl IntoIterator<Item = usize>,
) -> bool {
    colliders
        .into_iter()
        .any(|o| excuse(sim, log, sdc, o, t).is_none())
}

/// The attribution of an episode's first collision: `None` without a collision, else
/// [`at_fault`] at the first step flagged in `collision` with the objects `colliders`
/// returns for that step (the protocol's own overlap test).
pub fn first_collision_at_fault<I>(
    ep: &EpisodeView,
    collision: &[bool],
    colliders: impl Fn(usize) -> I,
) -> Option<bool>
where
    I: IntoIterator<Item = usize>,
{
    let t = collision.iter().position(|&c| c)?;
    Some(at_fault(
        ep.sim,
        &ep.scene.log,
        ep.scene.sdc_index(),
        t,
        colliders(t),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SDC: usize = 0;
    const FOLLOWER: usize = 1;
    const BESIDE: usize = 2;
    /// The step judged; the logged SDC drives along +x at 10 m per step up to it.
    const T: usize = 2;

    /// Writes a valid 4.8 × 2.0 m box at (x, y) with heading `yaw` moving at `v` along it.
    fn put(traj: &mut Trajectory, o: usize, t: usize, (x, y, yaw, v): (f32, f32, f32, f32)) {
        let s = sim::KinematicState {
            x,
            y,
            yaw,
            vel_x: v * yaw.cos(),
            vel_y: v * yaw.sin(),
            valid: true,
        };
        traj.set_kinematic(o, t, &s);
        let i = traj.idx(o, t);
        traj.length[i] = 4.8;
        traj.width[i] = 2.0;
    }

    /// The log (SDC at x = 0, 10, 20) and a simulated step with the SDC at `sdc`.
    fn scene(sdc: (f32, f32, f32, f32)) -> (Trajectory, Trajectory) {
        let mut log = Trajectory::filled_invalid(3, T + 1);
        for t in 0..=T {
            put(&mut log, SDC, t, (10.0 * t as f32, 0.0, 0.0, 100.0));
        }
        let mut sim = log.clone();
        put(&mut sim, SDC, T, sdc);
        (log, sim)
    }

    /// The SDC 5 m behind its log at 5 m/s, a 10 m/s follower 0.3 m into its rear.
    fn rear_ended() -> (Trajectory, Trajectory) {
        let (log, mut sim) = scene((15.0, 0.0, 0.0, 5.0));
        put(&mut sim, FOLLOWER, T, (10.5, 0.0, 0.0, 10.0));
        (log, sim)
    }

    #[test]
    fn a_follower_running_into_a_trailing_sdc_is_excused() {
        let (log, sim) = rear_ended();
        let trail = Trail::at(&sim, &log, SDC, T).unwrap();
        assert!((trail.shortfall - 5.0).abs() < 1e-9 && trail.offset < 1e-9);
        assert_eq!(
            excuse(&sim, &log, SDC, FOLLOWER, T),
            Some(Excuse::RearEndedWhileTrailing)
        );
        assert!(!at_fault(&sim, &log, SDC, T, [FOLLOWER]));
    }

    #[test]
    fn any_unexcused_object_makes_the_collision_the_sdcs_fault() {
        let (log, mut sim) = rear_ended();
        put(&mut sim, BESIDE, T, (15.0, 1.9, 0.0, 5.0));
        assert_eq!(excuse(&sim, &log, SDC, BESIDE, T), None);
        assert!(at_fault(&sim, &log, SDC, T, [FOLLOWER, BESIDE]));
    }

    #[test]
    fn a_rear_end_is_the_sdcs_fault_off_its_logged_path_or_without_a_log() {
        // Changed lanes: 3.5 m off the logged path, the follower in the new lane.
        let (log, mut sim) = scene((15.0, 3.5, 0.0, 5.0));
        put(&mut sim, FOLLOWER, T, (10.5, 3.5, 0.0, 10.0));
        assert!(RearEnd::at(&sim, SDC, FOLLOWER, T).is_rear_end(4.8));
        assert!(at_fault(&sim, &log, SDC, T, [FOLLOWER]));
        // The logged SDC is invalid at T: nothing shows it trails the log.
        let (mut log, sim) = rear_ended();
        let i = log.idx(SDC, T);
        log.valid[i] = false;
        assert!(Trail::at(&sim, &log, SDC, T).is_none());
        assert!(at_fault(&sim, &log, SDC, T, [FOLLOWER]));
    }

    #[test]
    fn only_a_closing_follower_from_behind_rear_ends() {
        let rear = |other: (f32, f32, f32, f32), sdc_v: f32| {
            let (log, mut sim) = scene((15.0, 0.0, 0.0, sdc_v));
            put(&mut sim, FOLLOWER, T, other);
            (
                RearEnd::at(&sim, SDC, FOLLOWER, T).is_rear_end(4.8),
                at_fault(&sim, &log, SDC, T, [FOLLOWER]),
            )
        };
        assert_eq!(rear((10.5, 0.0, 0.0, 10.0), 5.0), (true, false));
        // Crossing behind the SDC (heading 90°).
        assert_eq!(
            rear((11.8, 0.0, std::f32::consts::FRAC_PI_2, 10.0), 5.0),
            (false, true)
        );
        // Not closing: a stationary object the SDC backs into.
        assert_eq!(rear((10.5, 0.0, 0.0, 0.0), -0.5), (false, true));
        // Beside rather than behind: centre 2.2 m behind the bumper, 2.5 m to the side.
        assert!(!rear((10.4, 2.5, 0.0, 10.0), 5.0).0);
    }

    #[test]
    fn a_contact_the_log_has_is_excused_wherever_the_sdc_is() {
        // An object overlapping the logged SDC at T (20, 0) and the simulated one beside it.
        let (log, mut sim) = scene((21.0, 1.5, 0.0, 10.0));
        put(&mut sim, BESIDE, T, (20.0, 0.5, 0.0, 10.0));
        assert_eq!(
            excuse(&sim, &log, SDC, BESIDE, T),
            Some(Excuse::LoggedPoseOverlaps)
        );
        assert!(!at_fault(&sim, &log, SDC, T, [BESIDE]));
    }
}
