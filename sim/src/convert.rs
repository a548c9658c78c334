//! Builds a simulator [`Scene`] from a decoded [`womd::Scenario`], matching what Waymax's
//! dataloader makes of the same record (see `docs/simulator.md`).
//!
//! Objects: proto (or tf.Example) order, padded to N; float32 casts of the payload
//! values at valid steps and −1 at invalid ones; yaw through Waymax's float32 wrap;
//! length/width/height the per-object mean over valid steps, repeated over T.
//! Roadgraph: a tf.Example's own samples as they are; for a Scenario proto every point
//! of every map feature in proto order with dir the float64 3-D unit vector to the
//! next point of the same feature (0 at the last point; polygons open), padded to P.

use womd::{FeatureKind, MapFeature, Payload, Scenario};

use crate::error::{Result, SimError};
use crate::geometry::wrap_yaw;
use crate::state::{ObjectMetadata, RoadgraphPoints, Scene, TrafficLights, Trajectory};

/// Sizes the state is padded (or cut) to. `None` keeps the scenario's own size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvertOptions {
    /// N: objects (Waymax's `max_num_objects`, 128).
    pub max_objects: Option<usize>,
    /// P: roadgraph points (`max_num_rg_points`, 20000).
    pub max_roadgraph_points: Option<usize>,
    /// L: traffic-light slots (16).
    pub max_traffic_lights: Option<usize>,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        Self {
            max_objects: Some(128),
            max_roadgraph_points: Some(20_000),
            max_traffic_lights: Some(16),
        }
    }
}

/// Waymax `MapElementIds` type of a map feature's points (driveways: WOMD's 20).
pub fn map_element_type(kind: &FeatureKind) -> i32 {
    match kind {
        FeatureKind::Lane(lane) => lane.lane_type,
        FeatureKind::RoadLine { line_type } => 5 + line_type,
        FeatureKind::RoadEdge { edge_type } => 14 + edge_type,
        FeatureKind::StopSign { .. } => 17,
        FeatureKind::Crosswalk => 18,
        FeatureKind::SpeedBump => 19,
        FeatureKind::Driveway => 20,
    }
}

/// Roadgraph points of a Scenario proto's map features (no padding).
pub fn roadgraph_from_map_features(features: &[MapFeature]) -> RoadgraphPoints {
    let mut rg = RoadgraphPoints::default();
    for f in features {
        let kind = map_element_type(&f.kind);
        let n = f.points.len();
        for (i, p) in f.points.iter().enumerate() {
            let dir = if i + 1 < n {
                let q = f.points[i + 1];
                let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if norm > 0.0 {
                    [d[0] / norm, d[1] / norm, d[2] / norm]
                } else {
                    [0.0; 3]
                }
            } else {
                [0.0; 3]
            };
            rg.x.push(p[0] as f32);
            rg.y.push(p[1] as f32);
            rg.z.push(p[2] as f32);
            rg.dir_x.push(dir[0] as f32);
            rg.dir_y.push(dir[1] as f32);
            rg.dir_z.push(dir[2] as f32);
            rg.kind.push(kind);
            rg.id.push(f.id);
            rg.valid.push(true);
        }
    }
    rg
}

fn roadgraph_from_samples(s: &womd::RoadgraphSamples) -> RoadgraphPoints {
    RoadgraphPoints {
        x: s.xyz.iter().map(|p| p[0]).collect(),
        y: s.xyz.iter().map(|p| p[1]).collect(),
        z: s.xyz.iter().map(|p| p[2]).collect(),
        dir_x: s.dir.iter().map(|p| p[0]).collect(),
        dir_y: s.dir.iter().map(|p| p[1]).collect(),
        dir_z: s.dir.iter().map(|p| p[2]).collect(),
        kind: s.kind.iter().map(|&k| k as i32).collect(),
        id: s.id.clone(),
        valid: s.valid.clone(),
    }
}

/// Pads with invalid points up to `p`, or cuts to `p` (as the tf.Example converter caps).
fn fit_roadgraph(mut rg: RoadgraphPoints, p: Option<usize>) -> RoadgraphPoints {
    if let Some(p) = p {
        if rg.len() > p {
            for v in [
                &mut rg.x,
                &mut rg.y,
                &mut rg.z,
                &mut rg.dir_x,
                &mut rg.dir_y,
                &mut rg.dir_z,
            ] {
                v.truncate(p);
            }
            rg.kind.truncate(p);
            rg.id.truncate(p);
            rg.valid.truncate(p);
        } else {
            let missing = p - rg.len();
            rg.pad(missing);
        }
    }
    rg
}

/// Which tracks to keep when there are more than `cap`: the SDC, the tracks to
/// predict, then the tracks nearest the SDC at the current step; kept in proto order.
fn select_objects(s: &Scenario, cap: usize) -> Vec<usize> {
    let o = &s.objects;
    let n = o.num_objects;
    if n <= cap {
        return (0..n).collect();
    }
    let t = s.current_time_index.min(o.num_steps.saturating_sub(1));
    let sdc_xy = {
        let i = o.idx(s.sdc_index, t);
        (o.x[i], o.y[i])
    };
    let mut order: Vec<(u8, f64, usize)> = (0..n)
        .map(|j| {
            let i = o.idx(j, t);
            let priority = if j == s.sdc_index {
                0
            } else if s.is_track_to_predict(j) {
                1
            } else {
                2
            };
            let d = if o.valid[i] {
                (o.x[i] - sdc_xy.0).hypot(o.y[i] - sdc_xy.1)
            } else {
                f64::INFINITY
            };
            (priority, d, j)
        })
        .collect();
    order.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut keep: Vec<usize> = order.iter().take(cap).map(|e| e.2).collect();
    keep.sort_unstable();
    keep
}

/// Builds the scene of a decoded scenario.
pub fn scene_from_scenario(s: &Scenario, opts: &ConvertOptions) -> Result<Scene> {
    let o = &s.objects;
    let t_len = o.num_steps;
    if s.sdc_index >= o.num_objects {
        return Err(SimError::Scenario {
            scenario_id: s.id.clone(),
            reason: format!("sdc index {} out of {} tracks", s.sdc_index, o.num_objects),
        });
    }
    let kept = match opts.max_objects {
        Some(cap) => select_objects(s, cap),
        None => (0..o.num_objects).collect(),
    };
    let n = opts.max_objects.unwrap_or(kept.len()).max(kept.len());
    let mut log = Trajectory::filled_invalid(n, t_len);
    let mut meta = ObjectMetadata {
        id: vec![-1; n],
        object_type: vec![-1; n],
        is_sdc: vec![false; n],
        is_valid: vec![false; n],
        is_modeled: vec![false; n],
        objects_of_interest: vec![false; n],
        sdc_index: 0,
    };
    for (row, &j) in kept.iter().enumerate() {
        let length = o.mean_over_valid(&o.length, j);
        let width = o.mean_over_valid(&o.width, j);
        let height = o.mean_over_valid(&o.height, j);
        for t in 0..t_len {
            let src = o.idx(j, t);
            let dst = log.idx(row, t);
            log.length[dst] = length;
            log.width[dst] = width;
            log.height[dst] = height;
            if o.valid[src] {
                log.x[dst] = o.x[src] as f32;
                log.y[dst] = o.y[src] as f32;
                log.z[dst] = o.z[src] as f32;
                log.yaw[dst] = wrap_yaw(o.yaw[src]);
                log.vel_x[dst] = o.vel_x[src];
                log.vel_y[dst] = o.vel_y[src];
                log.valid[dst] = true;
            }
        }
        meta.id[row] = o.id[j];
        meta.object_type[row] = o.object_type[j].as_i32();
        meta.is_sdc[row] = j == s.sdc_index;
        meta.is_valid[row] = true;
        meta.is_modeled[row] = s.is_track_to_predict(j);
        meta.objects_of_interest[row] = s.is_object_of_interest(j);
        if j == s.sdc_index {
            meta.sdc_index = row;
        }
    }
    let roadgraph = match (&s.payload, &s.roadgraph_samples) {
        (Payload::TfExample, Some(samples)) => roadgraph_from_samples(samples),
        _ => roadgraph_from_map_features(&s.map_features),
    };
    let roadgraph = fit_roadgraph(roadgraph, opts.max_roadgraph_points);
    let traffic_lights = traffic_lights(&s.signals, t_len, opts.max_traffic_lights);
    Scene::new(s.id.clone(), log, meta, roadgraph, traffic_lights)
}

/// Slot j at step t holds the j-th signal valid at t, in the order signals first
/// appear (the WOMD converters' per-step `lane_states` order when it is stable);
/// unused slots hold −1 and are invalid; signals beyond the slot count are dropped.
fn traffic_lights(sig: &womd::Signals, num_steps: usize, slots: Option<usize>) -> TrafficLights {
    let count = sig.num_signals();
    let l = slots.unwrap_or(count);
    let mut tl = TrafficLights::empty(l, num_steps);
    for t in 0..num_steps.min(sig.num_steps) {
        let valid_now = (0..count).filter(|&s| sig.valid[sig.idx(s, t)]);
        for (slot, s) in valid_now.take(l).enumerate() {
            let i = sig.idx(s, t);
            let k = tl.idx(slot, t);
            tl.lane_id[k] = sig.lane_ids[s];
            tl.state[k] = sig.state[i].as_i32();
            tl.stop_x[k] = sig.stop_point[i][0] as f32;
            tl.stop_y[k] = sig.stop_point[i][1] as f32;
            tl.stop_z[k] = sig.stop_point[i][2] as f32;
            tl.valid[k] = true;
        }
    }
    tl
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_feature_dirs_and_types() {
        let features = vec![
            MapFeature {
                id: 7,
                kind: FeatureKind::RoadEdge { edge_type: 1 },
                points: vec![[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 2.0]],
            },
            MapFeature {
                id: 9,
                kind: FeatureKind::StopSign { lanes: vec![1] },
                points: vec![[1.0, 1.0, 1.0]],
            },
            MapFeature {
                id: 11,
                kind: FeatureKind::Crosswalk,
                points: vec![
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [1.0, 1.0, 0.0],
                    [0.0, 1.0, 0.0],
                ],
            },
        ];
        let rg = roadgraph_from_map_features(&features);
        assert_eq!(rg.len(), 8);
        assert_eq!(rg.kind, vec![15, 15, 15, 17, 18, 18, 18, 18]);
        assert_eq!(rg.id[..4], [7, 7, 7, 9]);
        assert_eq!([rg.dir_x[0], rg.dir_y[0], rg.dir_z[0]], [0.6, 0.8, 0.0]);
        assert_eq!([rg.dir_x[1], rg.dir_y[1], rg.dir_z[1]], [0.0, 0.0, 1.0]);
        assert_eq!([rg.dir_x[2], rg.dir_y[2], rg.dir_z[2]], [0.0, 0.0, 0.0]);
        assert_eq!([rg.dir_x[3], rg.dir_y[3], rg.dir_z[3]], [0.0, 0.0, 0.0]);
        // Polygon open: the last vertex has dir 0, no closing segment.
        assert_eq!([rg.dir_x[7], rg.dir_y[7]], [0.0, 0.0]);
        assert_eq!([rg.dir_x[6], rg.dir_y[6]], [-1.0, 0.0]);
        let padded = fit_roadgraph(rg, Some(10));
        assert_eq!(padded.len(), 10);
        assert_eq!(
            (padded.kind[9], padded.id[9], padded.valid[9], padded.x[9]),
            (-1, -1, false, -1.0)
        );
    }
}
