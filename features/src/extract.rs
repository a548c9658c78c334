//! The ego-frame feature extractor (method §4), one function for logs and simulator states.

use std::f64::consts::FRAC_PI_4;

use womd::ObjectType;

use crate::context::SceneContext;
use crate::error::{FeaturesError, Result};
use crate::geometry::{nearest_vertex_dist2, segment_dist2, wrap, EgoFrame};
use crate::layout::{
    Observation, AGENTS, AGENT_DIM, EGO, GOAL, GOAL_OFFSETS_STEPS, LANE_DIM, MAP, NUM_AGENTS,
    NUM_LANES, TRAFFIC_LIGHTS,
};
use crate::view::{ObjectState, WorldView};

/// A signal counts only with its stop point at most this far (m).
pub const SIGNAL_MAX_DISTANCE_M: f64 = 50.0;
/// A signal's stop point counts as ahead when its ego-frame x exceeds this (m).
pub const SIGNAL_MIN_AHEAD_M: f64 = -1.0;
/// Without lane connectivity, a stop point counts only within this lateral offset (m).
pub const SIGNAL_MAX_LATERAL_M: f64 = 3.0;
/// The current lane's heading must lie within this of the SDC's (rad).
pub const CURRENT_LANE_MAX_HEADING_RAD: f64 = FRAC_PI_4;
/// How many exit-lane hops count as "a successor" of the current lane.
pub const SIGNAL_SUCCESSOR_DEPTH: usize = 3;

/// The state features at step `t` of the world seen through `view`.
///
/// Errors when `t` is past the end or the SDC is not valid at `t` (no ego frame).
pub fn extract(ctx: &SceneContext, view: &impl WorldView, t: usize) -> Result<Observation> {
    if t >= view.num_steps() || t >= ctx.num_steps {
        return Err(FeaturesError::StepOutOfRange {
            scenario: ctx.scenario_id.clone(),
            step: t,
            num_steps: view.num_steps().min(ctx.num_steps),
        });
    }
    let sdc = view.sdc_index();
    let ego = view
        .state(sdc, t)
        .ok_or_else(|| FeaturesError::SdcInvalid {
            scenario: ctx.scenario_id.clone(),
            step: t,
        })?;
    let frame = EgoFrame::new(ego.x, ego.y, ego.yaw);
    let mut obs = Observation::zeroed();

    obs.set_row(EGO, 0, &[ego.speed() as f32]);
    fill_agents(&mut obs, view, sdc, t, &frame);
    fill_map(&mut obs, ctx, &frame);
    if let Some([is_red, x]) = traffic_light(ctx, t, &frame) {
        obs.set_row(TRAFFIC_LIGHTS, 0, &[is_red as f32, x as f32]);
    }
    for (k, dt) in GOAL_OFFSETS_STEPS.iter().enumerate() {
        if let Some(Some(p)) = ctx.sdc_log.get(t + dt) {
            let q = frame.point(p[0], p[1]);
            obs.set_row(GOAL, k, &[q[0] as f32, q[1] as f32]);
        }
    }
    Ok(obs)
}

fn fill_agents(
    obs: &mut Observation,
    view: &impl WorldView,
    sdc: usize,
    t: usize,
    frame: &EgoFrame,
) {
    let mut near: Vec<(f64, usize, ObjectState)> = (0..view.num_objects())
        .filter(|&i| i != sdc)
        .filter_map(|i| {
            view.state(i, t).map(|s| {
                let (dx, dy) = (s.x - frame.x, s.y - frame.y);
                (dx * dx + dy * dy, i, s)
            })
        })
        .collect();
    let by_distance = |a: &(f64, usize, ObjectState), b: &(f64, usize, ObjectState)| {
        a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
    };
    if near.len() > NUM_AGENTS {
        near.select_nth_unstable_by(NUM_AGENTS - 1, by_distance);
        near.truncate(NUM_AGENTS);
    }
    near.sort_by(by_distance);
    for (row, (_, i, s)) in near.iter().enumerate() {
        let p = frame.point(s.x, s.y);
        let v = frame.vector(s.vel_x, s.vel_y);
        let h = frame.heading(s.yaw);
        let ty = view.object_type(*i);
        let is_vehicle = ty == ObjectType::Vehicle;
        let is_vru = matches!(ty, ObjectType::Pedestrian | ObjectType::Cyclist);
        let row_values: [f32; AGENT_DIM] = [
            p[0] as f32,
            p[1] as f32,
            v[0] as f32,
            v[1] as f32,
            h.cos() as f32,
            h.sin() as f32,
            s.length as f32,
            s.width as f32,
            is_vehicle as u8 as f32,
            is_vru as u8 as f32,
        ];
        obs.set_row(AGENTS, row, &row_values);
    }
}

/// Indices of the `NUM_LANES` lanes whose nearest vertex is closest to the SDC, nearest first.
pub fn nearest_lanes(ctx: &SceneContext, origin: [f64; 2]) -> Vec<usize> {
    let mut order: Vec<(f64, usize)> = ctx
        .lanes
        .iter()
        .enumerate()
        .map(|(i, l)| (l.bbox.dist2(origin), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // Kept sorted by (distance², index), at most NUM_LANES long.
    let mut best: Vec<(f64, usize)> = Vec::with_capacity(NUM_LANES + 1);
    for (lower_bound, i) in order {
        if best.len() == NUM_LANES && lower_bound > best[NUM_LANES - 1].0 {
            break;
        }
        let d2 = nearest_vertex_dist2(&ctx.lanes[i].points, origin);
        let key = (d2, i);
        let at = best.partition_point(|b| b.0.total_cmp(&key.0).then(b.1.cmp(&key.1)).is_lt());
        if at < NUM_LANES {
            best.insert(at, key);
            best.truncate(NUM_LANES);
        }
    }
    best.into_iter().map(|(_, i)| i).collect()
}

fn fill_map(obs: &mut Observation, ctx: &SceneContext, frame: &EgoFrame) {
    for (row, lane) in nearest_lanes(ctx, [frame.x, frame.y])
        .into_iter()
        .enumerate()
    {
        let mut values = [0f32; LANE_DIM];
        for (k, p) in ctx.lanes[lane].resampled.iter().enumerate() {
            let q = frame.point(p[0], p[1]);
            values[2 * k] = q[0] as f32;
            values[2 * k + 1] = q[1] as f32;
        }
        obs.set_row(MAP, row, &values);
    }
}

/// The SDC's current lane: the lane with the nearest centreline segment whose heading is
/// within [`CURRENT_LANE_MAX_HEADING_RAD`] of the SDC's. `None` when no lane qualifies.
pub fn current_lane(ctx: &SceneContext, frame: &EgoFrame) -> Option<usize> {
    let origin = [frame.x, frame.y];
    let mut order: Vec<(f64, usize)> = ctx
        .lanes
        .iter()
        .enumerate()
        .map(|(i, l)| (l.bbox.dist2(origin), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(f64, usize)> = None;
    for (lower_bound, i) in order {
        if best.is_some_and(|(d, _)| lower_bound > d) {
            break;
        }
        for w in ctx.lanes[i].points.windows(2) {
            let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            if dx == 0.0 && dy == 0.0 {
                continue;
            }
            if wrap(dy.atan2(dx) - frame.yaw).abs() > CURRENT_LANE_MAX_HEADING_RAD {
                continue;
            }
            let d2 = segment_dist2(w[0], w[1], origin);
            if best.is_none_or(|(d, _)| d2 < d) {
                best = Some((d2, i));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// `[is_red, ego-frame x of the stop point]` of the signal that governs the SDC at `t`
/// (method §4), `None` when no signal qualifies. Not red gives `[0, 0]`.
pub fn traffic_light(ctx: &SceneContext, t: usize, frame: &EgoFrame) -> Option<[f64; 2]> {
    let signals = ctx.signals.get(t)?;
    if signals.is_empty() {
        return None;
    }
    let lane_ids: Option<Vec<i64>> = if ctx.has_connectivity {
        let start = current_lane(ctx, frame)?;
        let mut reach = vec![start];
        let mut frontier = vec![start];
        for _ in 0..SIGNAL_SUCCESSOR_DEPTH {
            let mut next = Vec::new();
            for &l in &frontier {
                for &e in &ctx.lanes[l].exits {
                    if !reach.contains(&e) {
                        reach.push(e);
                        next.push(e);
                    }
                }
            }
            frontier = next;
        }
        Some(reach.into_iter().map(|l| ctx.lanes[l].id).collect())
    } else {
        None
    };
    let mut best: Option<(f64, &crate::context::SignalAt, [f64; 2])> = None;
    for s in signals {
        let q = frame.point(s.stop_point[0], s.stop_point[1]);
        let dist = q[0].hypot(q[1]);
        let ok = match &lane_ids {
            Some(ids) => {
                ids.contains(&s.lane_id)
                    && q[0] > SIGNAL_MIN_AHEAD_M
                    && dist <= SIGNAL_MAX_DISTANCE_M
            }
            None => {
                q[0] > SIGNAL_MIN_AHEAD_M
                    && q[0] <= SIGNAL_MAX_DISTANCE_M
                    && q[1].abs() < SIGNAL_MAX_LATERAL_M
            }
        };
        if ok && best.is_none_or(|(d, _, _)| dist < d) {
            best = Some((dist, s, q));
        }
    }
    best.map(|(_, s, q)| {
        if s.state.is_red() {
            [1.0, q[0]]
        } else {
            [0.0, 0.0]
        }
    })
}
