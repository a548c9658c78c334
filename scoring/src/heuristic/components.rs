//! The five heuristic components of one scenario's log, per step (method §6.1), each in
//! [0, 1]: volatility, interaction, off-road proximity, lane deviation, density.

use features::actions::DT_S_F64;
use womd::{FeatureKind, Scenario};

use super::config::HeuristicConfig;
use crate::error::{Result, ScoringError};
use crate::grid::{segments_of, SegmentGrid};
use crate::stats::clip01;

/// Component values at one step, in [`super::COMPONENTS`] order.
pub type Components = [f64; 5];

pub use sim::geometry::wrap_angle as wrap_f64;

/// Road-edge and lane-centre segment grids of a scenario's map (both payloads: for
/// tf.Example input the polylines are the ones rebuilt from roadgraph samples).
#[derive(Debug, Clone)]
pub struct MapGrids {
    /// Segments of the road-edge polylines (off-road proximity).
    pub road_edges: SegmentGrid,
    /// Segments of the lane-centre polylines (lane deviation).
    pub lanes: SegmentGrid,
}

impl MapGrids {
    /// Builds both grids with cells of `cell_m` metres.
    pub fn new(scenario: &Scenario, cell_m: f64) -> Self {
        let edges = segments_of(&scenario.map_features, |f| {
            matches!(f.kind, FeatureKind::RoadEdge { .. })
        });
        let lanes = segments_of(&scenario.map_features, |f| {
            matches!(f.kind, FeatureKind::Lane(_))
        });
        Self {
            road_edges: SegmentGrid::build(edges, cell_m),
            lanes: SegmentGrid::build(lanes, cell_m),
        }
    }
}

fn check_shapes(s: &Scenario) -> Result<()> {
    let o = &s.objects;
    let n = o.num_objects * o.num_steps;
    let lens = [
        o.x.len(),
        o.y.len(),
        o.yaw.len(),
        o.vel_x.len(),
        o.vel_y.len(),
        o.valid.len(),
        o.length.len(),
        o.width.len(),
    ];
    if lens.iter().any(|&l| l != n) || s.sdc_index >= o.num_objects {
        return Err(ScoringError::MalformedScenario {
            scenario: s.id.clone(),
            reason: format!(
                "{} objects × {} steps but column lengths {lens:?}, sdc_index {}",
                o.num_objects, o.num_steps, s.sdc_index
            ),
        });
    }
    Ok(())
}

/// Volatility at step t: max(clip(|jerk|/j_n), clip(|yaw acceleration|/α_n)) by backward
/// differences of the logged speed and the unwrapped yaw; 0 unless t−2..t are all valid.
pub fn volatility(s: &Scenario, t: usize, cfg: &HeuristicConfig) -> f64 {
    let o = &s.objects;
    let a = s.sdc_index;
    if t < 2 || !(t - 2..=t).all(|k| o.valid[o.idx(a, k)]) {
        return 0.0;
    }
    let speed = |k: usize| {
        let i = o.idx(a, k);
        (o.vel_x[i] as f64).hypot(o.vel_y[i] as f64)
    };
    let yaw = |k: usize| o.yaw[o.idx(a, k)] as f64;
    let dt2 = DT_S_F64 * DT_S_F64;
    let jerk = (speed(t) - 2.0 * speed(t - 1) + speed(t - 2)) / dt2;
    let yaw_acc = (wrap_f64(yaw(t) - yaw(t - 1)) - wrap_f64(yaw(t - 1) - yaw(t - 2))) / dt2;
    clip01(jerk.abs() / cfg.jerk_norm_mps3).max(clip01(yaw_acc.abs() / cfg.yaw_accel_norm_radps2))
}

/// Interaction at step t: clip(max over valid other agents of −min(0, Δp·Δv) / I_n), with
/// Δp, Δv the agent's position and velocity minus the SDC's (closing pairs have Δp·Δv < 0).
pub fn interaction(s: &Scenario, t: usize, cfg: &HeuristicConfig) -> f64 {
    let o = &s.objects;
    let i0 = o.idx(s.sdc_index, t);
    let mut worst = 0.0f64;
    for a in (0..o.num_objects).filter(|&a| a != s.sdc_index) {
        let i = o.idx(a, t);
        if !o.valid[i] {
            continue;
        }
        let dp = (o.x[i] - o.x[i0], o.y[i] - o.y[i0]);
        let dv = (
            o.vel_x[i] as f64 - o.vel_x[i0] as f64,
            o.vel_y[i] as f64 - o.vel_y[i0] as f64,
        );
        worst = worst.max(-(dp.0 * dv.0 + dp.1 * dv.1).min(0.0));
    }
    clip01(worst / cfg.interaction_norm_m2ps)
}

/// The SDC box corners at step t (box size = per-object mean over valid steps, as the simulator uses).
pub fn sdc_corners(s: &Scenario, t: usize) -> [[f64; 2]; 4] {
    let o = &s.objects;
    let a = s.sdc_index;
    let i = o.idx(a, t);
    let hl = o.mean_over_valid(&o.length, a).max(0.0) as f64 / 2.0;
    let hw = o.mean_over_valid(&o.width, a).max(0.0) as f64 / 2.0;
    let (sn, cs) = (o.yaw[i] as f64).sin_cos();
    let (x, y) = (o.x[i], o.y[i]);
    let f = [hl * cs, hl * sn];
    let l = [-hw * sn, hw * cs];
    [
        [x + f[0] - l[0], y + f[1] - l[1]],
        [x + f[0] + l[0], y + f[1] + l[1]],
        [x - f[0] + l[0], y - f[1] + l[1]],
        [x - f[0] - l[0], y - f[1] - l[1]],
    ]
}

/// Off-road proximity at step t: clip(1 − d_edge/d_t), d_edge the distance from the
/// nearest SDC box corner to the nearest road-edge segment; 0 when the map has no road edge.
pub fn offroad(s: &Scenario, t: usize, grids: &MapGrids, cfg: &HeuristicConfig) -> f64 {
    let d = sdc_corners(s, t)
        .iter()
        .filter_map(|c| grids.road_edges.nearest_within(*c, cfg.offroad_threshold_m))
        .min_by(f64::total_cmp);
    d.map_or(0.0, |d| clip01(1.0 - d / cfg.offroad_threshold_m))
}

/// Lane deviation at step t: clip(d_lane/d_n), d_lane the distance from the SDC centre to
/// the nearest lane-centre segment; 0 when the map has no lane.
pub fn lane_deviation(s: &Scenario, t: usize, grids: &MapGrids, cfg: &HeuristicConfig) -> f64 {
    if grids.lanes.is_empty() {
        return 0.0;
    }
    let o = &s.objects;
    let i = o.idx(s.sdc_index, t);
    // Beyond d_n the component saturates at 1, so the search can stop there.
    match grids
        .lanes
        .nearest_within([o.x[i], o.y[i]], cfg.lane_norm_m)
    {
        Some(d) => clip01(d / cfg.lane_norm_m),
        None => 1.0,
    }
}

/// Density at step t: clip(n_valid_agents / N_n), counting valid objects other than the SDC.
pub fn density(s: &Scenario, t: usize, cfg: &HeuristicConfig) -> f64 {
    let o = &s.objects;
    let n = (0..o.num_objects)
        .filter(|&a| a != s.sdc_index && o.valid[o.idx(a, t)])
        .count();
    clip01(n as f64 / cfg.density_norm_agents)
}

/// The components at every step: `None` where the SDC is invalid (those steps score 0).
pub fn scenario_components(s: &Scenario, cfg: &HeuristicConfig) -> Result<Vec<Option<Components>>> {
    check_shapes(s)?;
    let grids = MapGrids::new(s, cfg.grid_cell_m);
    let o = &s.objects;
    Ok((0..o.num_steps)
        .map(|t| {
            o.valid[o.idx(s.sdc_index, t)].then(|| {
                [
                    volatility(s, t, cfg),
                    interaction(s, t, cfg),
                    offroad(s, t, &grids, cfg),
                    lane_deviation(s, t, &grids, cfg),
                    density(s, t, cfg),
                ]
            })
        })
        .collect())
}
