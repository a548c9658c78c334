//! Comfort metrics shared by both protocols: the maximum |jerk| from finite differences
//! of speed, and the maximum |lateral acceleration| from heading changes.

use super::{speed, EpisodeView};
use crate::geom::wrap;

/// Step length (s).
pub const DT_S: f64 = 0.1;

/// How the acceleration before the first scored step is seeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JerkSeed {
    /// a_10 = (v_10 − v_9)/dt from the log (the `waymax` protocol); when v_9 is invalid
    /// the first jerk is taken at step 12.
    FromLog,
    /// a_10 = 0 (the study's quirk, which inflates the first step's jerk).
    Zero,
}

/// max over scored steps t of |a_t − a_{t−1}|/dt with a_t = (v_t − v_{t−1})/dt, v = ‖vel‖.
/// Steps 0..=10 of the simulated trajectory are the log's, so v_9 and v_10 are logged
/// speeds. Differences are only taken between valid consecutive steps; `None` when no
/// jerk is defined.
pub fn max_abs_jerk(ep: &EpisodeView, seed: JerkSeed) -> Option<f64> {
    let t0 = ep.reset_step();
    let v = |t: usize| ep.sdc(t).map(|s| speed(&s));
    let mut prev_accel = match seed {
        JerkSeed::Zero => v(t0).map(|_| 0.0),
        JerkSeed::FromLog => t0
            .checked_sub(1)
            .and_then(|t| Some((v(t0)? - v(t)?) / DT_S)),
    };
    let mut best: Option<f64> = None;
    for t in ep.scored_steps() {
        let accel = match (v(t), v(t - 1)) {
            (Some(a), Some(b)) => Some((a - b) / DT_S),
            _ => None,
        };
        if let (Some(a), Some(p)) = (accel, prev_accel) {
            let j = ((a - p) / DT_S).abs();
            best = Some(best.map_or(j, |b: f64| b.max(j)));
        }
        prev_accel = accel;
    }
    best
}

/// max over scored steps t of |v_t · wrap(ψ_t − ψ_{t−1}) / dt| (ψ the box heading);
/// `None` when no two consecutive steps are valid.
pub fn max_abs_lat_accel(ep: &EpisodeView) -> Option<f64> {
    let mut best: Option<f64> = None;
    for t in ep.scored_steps() {
        if let (Some(s), Some(p)) = (ep.sdc(t), ep.sdc(t - 1)) {
            let yaw_rate = wrap(s.yaw as f64 - p.yaw as f64) / DT_S;
            let a = (speed(&s) * yaw_rate).abs();
            best = Some(best.map_or(a, |b: f64| b.max(a)));
        }
    }
    best
}
