//! The `study` protocol: the reference code's own metric definitions as they behave,
//! quirks included (`study-protocol.md`). Distances to the map are to roadgraph points,
//! not segments; collision only considers objects whose centre is within 10 m; the jerk
//! is seeded with a_10 = 0; the conditional metrics are averaged over successful
//! episodes only (by the aggregation, see [`mod@crate::aggregate`]).
//!
//! Quirk kept: the lane-centre point set is "type < 4" with no validity check, so
//! padding points (type −1, at (−1, −1)) count as lane centres, as in the reference.

use std::collections::HashMap;

use sim::geometry::Box2;
use sim::metrics::overlap::has_overlap;

use super::kinematics::JerkSeed;
use super::{attribution, speed, xy, EpisodeView, Findings, ProtocolResult, StepFlags};
use crate::geom::{dist, point_segment, unit};
use crate::grid::GridIndex;

/// Other objects count for collision only when their centre is nearer than this (m).
pub const COLLISION_RADIUS_M: f64 = 10.0;
/// Off-road (a): the nearest lane-centre point is farther than this (m).
pub const LANE_CENTRE_MAX_M: f64 = 5.0;
/// Off-road (b): the nearest road-edge or solid-line point is nearer than this (m).
pub const EDGE_MIN_M: f64 = 0.5;
/// Off-road (c): the farthest box corner's nearest lane-centre point is farther than this (m).
pub const CORNER_LANE_MAX_M: f64 = 2.5;
/// Red light: within this distance of the stop point (m)…
pub const STOP_POINT_RADIUS_M: f64 = 3.0;
/// …and faster than this (m/s).
pub const RED_LIGHT_MIN_SPEED_MPS: f64 = 1.0;
/// Lane-centre points that propose candidate lanes for lane matching.
pub const LANE_MATCH_CANDIDATES: usize = 5;
/// Road-edge and solid-line types of off-road rule (b).
pub const EDGE_TYPES: [i32; 6] = [15, 16, 7, 8, 11, 12];

/// Extra reach (m) around the SDC's path when pre-selecting map points; every threshold
/// decision only needs points within 5 m of the centre or 2.5 m of a corner.
const SEARCH_MARGIN_M: f64 = 20.0;
/// Cell side of the point grids (m).
const GRID_CELL_M: f64 = 2.0;

/// The map points the protocol uses: lane-centre and edge points near the SDC's path in
/// grid indexes (every threshold decision only needs points within a few metres), all
/// lane-centre points for the rare k-nearest query that reaches farther, and each lane's
/// polyline for the nearest segment.
struct StudyMap {
    lane_near: GridIndex,
    lane_near_ids: Vec<i64>,
    lane_all: Vec<([f64; 2], i64)>,
    edge_near: GridIndex,
    /// Lane id → its points in roadgraph order (for the nearest segment).
    lanes: HashMap<i64, Vec<[f64; 2]>>,
}

impl StudyMap {
    fn new(ep: &EpisodeView, lo: [f64; 2], hi: [f64; 2]) -> Self {
        let rg = &ep.scene.roadgraph;
        let inside = |p: [f64; 2]| {
            p[0] >= lo[0] - SEARCH_MARGIN_M
                && p[0] <= hi[0] + SEARCH_MARGIN_M
                && p[1] >= lo[1] - SEARCH_MARGIN_M
                && p[1] <= hi[1] + SEARCH_MARGIN_M
        };
        let (mut lane_pts, mut lane_near_ids, mut lane_all, mut edge_pts) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut lanes: HashMap<i64, Vec<[f64; 2]>> = HashMap::new();
        for i in 0..rg.len() {
            let p = [rg.x[i] as f64, rg.y[i] as f64];
            let kind = rg.kind[i];
            if kind < 4 {
                lane_all.push((p, rg.id[i]));
                if inside(p) {
                    lane_pts.push(p);
                    lane_near_ids.push(rg.id[i]);
                }
                if (0..4).contains(&kind) && rg.valid[i] {
                    lanes.entry(rg.id[i]).or_default().push(p);
                }
            } else if EDGE_TYPES.contains(&kind) && inside(p) {
                edge_pts.push(p);
            }
        }
        Self {
            lane_near: GridIndex::new(lane_pts, GRID_CELL_M),
            lane_near_ids,
            lane_all,
            edge_near: GridIndex::new(edge_pts, GRID_CELL_M),
            lanes,
        }
    }

    /// Lane ids of the `k` nearest lane-centre points (ties by roadgraph order).
    fn k_nearest_lane_ids(&self, p: [f64; 2], k: usize) -> Vec<i64> {
        if let Some(near) = self.lane_near.k_nearest(p, k, SEARCH_MARGIN_M) {
            return near
                .into_iter()
                .map(|(_, i)| self.lane_near_ids[i as usize])
                .collect();
        }
        let mut d: Vec<(f64, usize)> = self
            .lane_all
            .iter()
            .enumerate()
            .map(|(i, (q, _))| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2), i))
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        d.into_iter()
            .take(k)
            .map(|(_, i)| self.lane_all[i].1)
            .collect()
    }

    /// Whether some lane-centre point lies within `r` (≤ r m) of `p`.
    fn lane_within(&self, p: [f64; 2], r: f64) -> bool {
        self.lane_near.any_within(p, r, false)
    }
}

/// The study's lane match at a pose: among the lanes of the 5 nearest lane-centre points,
/// the one whose nearest segment minimises d + 2·(1 − cos) with cos ≥ 0 between the
/// segment direction and the heading.
fn match_lane(map: &StudyMap, p: [f64; 2], yaw: f64) -> Option<i64> {
    let mut candidates = map.k_nearest_lane_ids(p, LANE_MATCH_CANDIDATES);
    candidates.dedup();
    let mut seen = Vec::new();
    let heading = [yaw.cos(), yaw.sin()];
    let mut best: Option<(f64, i64)> = None;
    for id in candidates {
        if seen.contains(&id) {
            continue;
        }
        seen.push(id);
        let Some(pts) = map.lanes.get(&id) else {
            continue;
        };
        let nearest = pts
            .windows(2)
            .filter_map(|w| {
                let (d, _) = point_segment(p, w[0], w[1]);
                unit(w[0], w[1]).map(|u| (d, u))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((d, u)) = nearest else {
            continue;
        };
        let cos = u[0] * heading[0] + u[1] * heading[1];
        if cos < 0.0 {
            continue;
        }
        let score = d + 2.0 * (1.0 - cos);
        if !best.is_some_and(|b| b.0 <= score) {
            best = Some((score, id));
        }
    }
    best.map(|b| b.1)
}

/// The objects the study counts as colliding with the SDC at `t`: every other object valid
/// at `t` whose centre is within [`COLLISION_RADIUS_M`] of the SDC's and whose box the
/// SDC's box overlaps. Empty where the SDC is invalid.
pub fn sdc_colliders<'a>(ep: &EpisodeView<'a>, t: usize) -> impl Iterator<Item = usize> + 'a {
    let traj = ep.sim;
    let sdc = ep.scene.sdc_index();
    let sdc_state = ep.sdc(t);
    let sdc_box = traj.box_at(sdc, t);
    (0..traj.num_objects).filter(move |&o| {
        let Some(s) = sdc_state else {
            return false;
        };
        if o == sdc || !traj.valid[traj.idx(o, t)] {
            return false;
        }
        let b: Box2 = traj.box_at(o, t);
        dist(xy(&s), [b.x as f64, b.y as f64]) < COLLISION_RADIUS_M && has_overlap(&sdc_box, &b)
    })
}

/// The `study` protocol on one episode.
pub fn evaluate(ep: &EpisodeView) -> ProtocolResult {
    let traj = ep.sim;
    let sdc = ep.scene.sdc_index();
    let mut steps = StepFlags::new(traj.num_steps);
    let valid_steps: Vec<(usize, sim::KinematicState)> = ep
        .scored_steps()
        .filter_map(|t| ep.sdc(t).map(|s| (t, s)))
        .collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for (_, s) in &valid_steps {
        let p = xy(s);
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let map = StudyMap::new(ep, lo, hi);
    let tl = &ep.scene.traffic_lights;
    let mut clauses = super::OffroadClauses::default();

    for &(t, s) in &valid_steps {
        let p = xy(&s);
        let sdc_box = traj.box_at(sdc, t);
        steps.collision[t] = sdc_colliders(ep, t).next().is_some();
        // (a) nearest lane point > 5 m, (b) nearest edge/solid-line point < 0.5 m,
        // (c) some corner's nearest lane point > 2.5 m.
        let far_from_lane = !map.lane_within(p, LANE_CENTRE_MAX_M);
        let on_edge = map.edge_near.any_within(p, EDGE_MIN_M, true);
        let corner_far = sdc_box
            .corners()
            .iter()
            .any(|c| !map.lane_within([c[0] as f64, c[1] as f64], CORNER_LANE_MAX_M));
        steps.offroad[t] = far_from_lane || on_edge || corner_far;
        clauses.note(t, [far_from_lane, on_edge, corner_far]);

        if t < tl.num_steps && speed(&s) > RED_LIGHT_MIN_SPEED_MPS {
            if let Some(lane) = match_lane(&map, p, s.yaw as f64) {
                let first = (0..tl.num_lights)
                    .map(|l| tl.idx(l, t))
                    .find(|&i| tl.valid[i] && tl.lane_id[i] == lane);
                steps.red_light[t] = first.is_some_and(|i| {
                    womd::SignalState::from_i32(tl.state[i]).is_red()
                        && dist(p, [tl.stop_x[i] as f64, tl.stop_y[i] as f64]) < STOP_POINT_RADIUS_M
                });
            }
        }
    }
    let collision = steps.collision.iter().any(|&b| b);
    let collision_at_fault =
        attribution::first_collision_at_fault(ep, &steps.collision, |t| sdc_colliders(ep, t));
    let offroad = steps.offroad.iter().any(|&b| b);
    let red = steps.red_light.iter().any(|&b| b);

    let last_t = traj.num_steps.checked_sub(1);
    let p_end = last_t.and_then(|t| ep.sdc(t)).map(|s| xy(&s));
    let log_start = ep.sdc_log(ep.reset_step()).map(|s| xy(&s));
    let log_end = last_t.and_then(|t| ep.sdc_log(t)).map(|s| xy(&s));
    let progression = p_end.zip(log_start).map(|(a, b)| dist(a, b));
    let dist_to_goal = p_end.zip(log_end).map(|(a, b)| dist(a, b));
    let path = &ep.map.sdc_log_path;
    let deviations: Vec<f64> = valid_steps
        .iter()
        .filter_map(|(_, s)| {
            let p = xy(s);
            match path.len() {
                0 => None,
                1 => Some(dist(p, path[0])),
                _ => path
                    .windows(2)
                    .map(|w| point_segment(p, w[0], w[1]).0)
                    .min_by(f64::total_cmp),
            }
        })
        .collect();
    Findings {
        collision,
        collision_at_fault,
        offroad,
        offroad_clauses: Some(clauses),
        red_light: red,
        progression,
        dist_to_goal,
        deviations,
        jerk_seed: JerkSeed::Zero,
    }
    .into_result(ep, steps)
}
