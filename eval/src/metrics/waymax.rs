//! The `waymax` protocol (method §9): collision and off-road are Waymax's own per-step
//! `overlap` and `offroad` metrics of the SDC (the simulator's implementations, applied
//! to the SDC only); progression, distance to goal, route adherence, jerk, lateral
//! acceleration and red-light violation are this project's definitions. Means are
//! taken over all episodes.

use sim::metrics::overlap::{has_overlap_prepared, PreparedBox};
use sim::metrics::roadgraph::is_offroad;

use super::kinematics::JerkSeed;
use super::{attribution, xy, EpisodeView, Findings, ProtocolResult, StepFlags};
use crate::geom::{dist, project, unit};

/// Distance (m) from the SDC centre to a lane's (or its predecessor's) centreline within
/// which the SDC occupies that lane for the red-light rule.
pub const LANE_OCCUPANCY_M: f64 = 2.0;

/// The objects the SDC's box overlaps at `t` under Waymax `overlap`: every other object
/// valid at `t` whose box it overlaps (strict separating-axis test).
pub fn sdc_colliders<'a>(ep: &EpisodeView<'a>, t: usize) -> impl Iterator<Item = usize> + 'a {
    let sdc = ep.scene.sdc_index();
    let traj = ep.sim;
    let a = PreparedBox::new(traj.box_at(sdc, t));
    (0..traj.num_objects).filter(move |&o| {
        o != sdc
            && traj.valid[traj.idx(o, t)]
            && has_overlap_prepared(&a, &PreparedBox::new(traj.box_at(o, t)))
    })
}

/// Waymax `overlap` of the SDC at `t`: its box overlaps the box of any other object valid
/// at `t`.
pub fn sdc_overlap(ep: &EpisodeView, t: usize) -> bool {
    sdc_colliders(ep, t).next().is_some()
}

/// Waymax `offroad` of the SDC at `t`: a box corner lies on the wrong side of its nearest
/// road-edge sample.
pub fn sdc_offroad(ep: &EpisodeView, t: usize) -> bool {
    let sdc = ep.scene.sdc_index();
    let z = ep.sim.z[ep.sim.idx(sdc, t)];
    is_offroad(
        &ep.sim.box_at(sdc, t),
        z,
        &ep.scene.roadgraph,
        &ep.scene.road_edges,
    )
}

/// Whether the SDC crosses, moving forward, the stop line of a red signal between
/// `t − 1` and `t` while occupying the signal's lane or a predecessor of it.
///
/// The stop line passes through the stop point, perpendicular to the controlled lane's
/// tangent at the lane point nearest the stop point; crossing forward means the signed
/// along-lane coordinate goes from negative at `t − 1` to non-negative at `t`.
pub fn red_light_crossing(ep: &EpisodeView, t: usize) -> bool {
    let (Some(now), Some(before)) = (ep.sdc(t), ep.sdc(t - 1)) else {
        return false;
    };
    let (p1, p0) = (xy(&now), xy(&before));
    let tl = &ep.scene.traffic_lights;
    if t >= tl.num_steps {
        return false;
    }
    (0..tl.num_lights).any(|l| {
        let i = tl.idx(l, t);
        if !tl.valid[i] || !womd::SignalState::from_i32(tl.state[i]).is_red() {
            return false;
        }
        let Some(lane) = ep.map.lane(tl.lane_id[i]) else {
            return false;
        };
        let stop = [tl.stop_x[i] as f64, tl.stop_y[i] as f64];
        let Some(pr) = project(stop, &lane.points) else {
            return false;
        };
        let tangent = match lane.points.get(pr.segment + 1) {
            Some(&next) => unit(lane.points[pr.segment], next),
            None => None,
        };
        let Some(u) = tangent else {
            return false;
        };
        let along = |p: [f64; 2]| (p[0] - stop[0]) * u[0] + (p[1] - stop[1]) * u[1];
        if !(along(p0) < 0.0 && along(p1) >= 0.0) {
            return false;
        }
        let near = |id: i64| {
            ep.map.lane(id).is_some_and(|ln| {
                [p0, p1].iter().any(|&p| {
                    project(p, &ln.points).is_some_and(|q| q.distance <= LANE_OCCUPANCY_M)
                })
            })
        };
        near(lane.id)
            || ep
                .map
                .predecessors
                .get(&lane.id)
                .is_some_and(|ps| ps.iter().any(|&id| near(id)))
    })
}

/// The `waymax` protocol on one episode.
pub fn evaluate(ep: &EpisodeView) -> ProtocolResult {
    let mut steps = StepFlags::new(ep.sim.num_steps);
    let mut positions = Vec::new();
    for t in ep.scored_steps() {
        if let Some(s) = ep.sdc(t) {
            steps.collision[t] = sdc_overlap(ep, t);
            steps.offroad[t] = sdc_offroad(ep, t);
            positions.push(xy(&s));
        }
        steps.red_light[t] = red_light_crossing(ep, t);
    }
    let collision = steps.collision.iter().any(|&b| b);
    let collision_at_fault =
        attribution::first_collision_at_fault(ep, &steps.collision, |t| sdc_colliders(ep, t));
    let offroad = steps.offroad.iter().any(|&b| b);
    let red = steps.red_light.iter().any(|&b| b);

    let path = &ep.map.sdc_log_path;
    let start = ep.sdc(ep.reset_step()).map(|s| xy(&s));
    let last = positions.last().copied();
    let progression = match (start, last) {
        (Some(a), Some(b)) => match (project(a, path), project(b, path)) {
            (Some(pa), Some(pb)) => Some(pb.arc_length - pa.arc_length),
            _ => None,
        },
        _ => None,
    };
    let dist_to_goal = match (last, path.last()) {
        (Some(p), Some(&g)) => Some(dist(p, g)),
        _ => None,
    };
    let deviations: Vec<f64> = positions
        .iter()
        .filter_map(|&p| project(p, path).map(|q| q.distance))
        .collect();
    Findings {
        collision,
        collision_at_fault,
        offroad,
        offroad_clauses: None,
        red_light: red,
        progression,
        dist_to_goal,
        deviations,
        jerk_seed: JerkSeed::FromLog,
    }
    .into_result(ep, steps)
}
