//! Writing: the columnar [`Scenario`] back to a `Scenario` proto and into TFRecord
//! shards (the synthetic corpus uses this). Only Scenario-payload scenarios are
//! written; a tf.Example-derived one lacks lane connectivity and would not read back equal.
//!
//! Reading a written scenario gives back an equal value when the scenario is in the
//! form the reader produces: yaws already wrapped, object types among the five known
//! ones, and signals ordered by first valid step (each valid at least once), since
//! the proto stores signals per step and the reader orders them by first appearance.

use std::path::Path;

use prost::Message;

use crate::error::{Result, WomdError};
use crate::proto;
use crate::scenario::*;
use crate::tfrecord::TfRecordWriter;

fn unwritable(s: &Scenario, detail: impl Into<String>) -> WomdError {
    WomdError::Unwritable {
        scenario: s.id.clone(),
        detail: detail.into(),
    }
}

fn to_i32(s: &Scenario, what: &str, v: impl TryInto<i32> + Copy + std::fmt::Debug) -> Result<i32> {
    v.try_into()
        .map_err(|_| unwritable(s, format!("{what} {v:?} does not fit the proto's int32")))
}

/// Checks that every array has the length its counts promise.
pub fn check_shapes(s: &Scenario) -> Result<()> {
    let o = &s.objects;
    let (a, t) = (o.num_objects, o.num_steps);
    let per_step = [
        ("x", o.x.len()),
        ("y", o.y.len()),
        ("z", o.z.len()),
        ("yaw", o.yaw.len()),
        ("length", o.length.len()),
        ("width", o.width.len()),
        ("height", o.height.len()),
        ("vel_x", o.vel_x.len()),
        ("vel_y", o.vel_y.len()),
        ("valid", o.valid.len()),
    ];
    for (name, len) in per_step {
        if len != a * t {
            return Err(unwritable(
                s,
                format!("objects.{name} has {len} values, expected {a}×{t}"),
            ));
        }
    }
    if o.id.len() != a || o.object_type.len() != a {
        return Err(unwritable(
            s,
            format!("objects.id/object_type must have {a} values"),
        ));
    }
    if s.timestamps_seconds.len() != t {
        return Err(unwritable(
            s,
            format!("{} timestamps for {t} steps", s.timestamps_seconds.len()),
        ));
    }
    if a > 0 && s.sdc_index >= a {
        return Err(unwritable(
            s,
            format!("sdc_index {} ≥ {a} objects", s.sdc_index),
        ));
    }
    if t > 0 && s.current_time_index >= t {
        return Err(unwritable(
            s,
            format!("current_time_index {} ≥ {t} steps", s.current_time_index),
        ));
    }
    if let Some(r) = s.tracks_to_predict.iter().find(|r| r.track_index >= a) {
        return Err(unwritable(
            s,
            format!("track to predict {} ≥ {a} objects", r.track_index),
        ));
    }
    let g = &s.signals;
    let l = g.lane_ids.len();
    if l > 0 && g.num_steps != t {
        return Err(unwritable(
            s,
            format!("signals have {} steps, objects {t}", g.num_steps),
        ));
    }
    if g.state.len() != l * t || g.stop_point.len() != l * t || g.valid.len() != l * t {
        return Err(unwritable(
            s,
            format!("signal arrays must have {l}×{t} values"),
        ));
    }
    Ok(())
}

fn map_point(p: &[f64; 3]) -> proto::MapPoint {
    proto::MapPoint {
        x: Some(p[0]),
        y: Some(p[1]),
        z: Some(p[2]),
    }
}

fn boundary(b: &BoundarySegment) -> proto::BoundarySegment {
    proto::BoundarySegment {
        lane_start_index: Some(b.lane_start_index),
        lane_end_index: Some(b.lane_end_index),
        boundary_feature_id: Some(b.boundary_feature_id),
        boundary_type: Some(b.boundary_type),
    }
}

fn neighbor(n: &LaneNeighbor) -> proto::LaneNeighbor {
    proto::LaneNeighbor {
        feature_id: Some(n.feature_id),
        self_start_index: Some(n.self_start_index),
        self_end_index: Some(n.self_end_index),
        neighbor_start_index: Some(n.neighbor_start_index),
        neighbor_end_index: Some(n.neighbor_end_index),
        boundaries: n.boundaries.iter().map(boundary).collect(),
    }
}

fn map_feature(s: &Scenario, f: &MapFeature) -> Result<proto::MapFeature> {
    use proto::FeatureData as D;
    let polyline = || f.points.iter().map(map_point).collect::<Vec<_>>();
    let polygon = || proto::Polygon {
        polygon: polyline(),
    };
    let data = match &f.kind {
        FeatureKind::Lane(l) => D::Lane(proto::LaneCenter {
            speed_limit_mph: l.speed_limit_mph,
            r#type: Some(l.lane_type),
            interpolating: Some(l.interpolating),
            polyline: polyline(),
            entry_lanes: l.entry_lanes.clone().unwrap_or_default(),
            exit_lanes: l.exit_lanes.clone().unwrap_or_default(),
            left_neighbors: l.left_neighbors.iter().map(neighbor).collect(),
            right_neighbors: l.right_neighbors.iter().map(neighbor).collect(),
            left_boundaries: l.left_boundaries.iter().map(boundary).collect(),
            right_boundaries: l.right_boundaries.iter().map(boundary).collect(),
        }),
        FeatureKind::RoadLine { line_type } => D::RoadLine(proto::RoadLine {
            r#type: Some(*line_type),
            polyline: polyline(),
        }),
        FeatureKind::RoadEdge { edge_type } => D::RoadEdge(proto::RoadEdge {
            r#type: Some(*edge_type),
            polyline: polyline(),
        }),
        FeatureKind::StopSign { lanes } => {
            if f.points.len() > 1 {
                return Err(unwritable(
                    s,
                    format!(
                        "stop sign {} has {} points, the proto holds one",
                        f.id,
                        f.points.len()
                    ),
                ));
            }
            D::StopSign(proto::StopSign {
                lane: lanes.clone(),
                position: f.points.first().map(map_point),
            })
        }
        FeatureKind::Crosswalk => D::Crosswalk(polygon()),
        FeatureKind::SpeedBump => D::SpeedBump(polygon()),
        FeatureKind::Driveway => D::Driveway(polygon()),
    };
    Ok(proto::MapFeature {
        id: Some(f.id),
        feature_data: Some(data),
    })
}

/// Builds the `Scenario` proto of a scenario.
pub fn scenario_to_proto(s: &Scenario) -> Result<proto::Scenario> {
    if s.payload != Payload::Scenario {
        return Err(unwritable(
            s,
            "only Scenario-payload scenarios are written (this one came from a tf.Example)",
        ));
    }
    check_shapes(s)?;
    let o = &s.objects;
    let t = o.num_steps;
    let mut tracks = Vec::with_capacity(o.num_objects);
    for a in 0..o.num_objects {
        let states = (a * t..(a + 1) * t)
            .map(|i| proto::ObjectState {
                center_x: Some(o.x[i]),
                center_y: Some(o.y[i]),
                center_z: Some(o.z[i]),
                length: Some(o.length[i]),
                width: Some(o.width[i]),
                height: Some(o.height[i]),
                heading: Some(o.yaw[i]),
                velocity_x: Some(o.vel_x[i]),
                velocity_y: Some(o.vel_y[i]),
                valid: Some(o.valid[i]),
            })
            .collect();
        tracks.push(proto::Track {
            id: Some(to_i32(s, "track id", o.id[a])?),
            object_type: Some(o.object_type[a].as_i32()),
            states,
        });
    }
    let g = &s.signals;
    let dynamic_map_states = (0..t)
        .map(|step| proto::DynamicMapState {
            lane_states: (0..g.num_signals())
                .filter(|&k| g.valid[g.idx(k, step)])
                .map(|k| {
                    let i = g.idx(k, step);
                    proto::TrafficSignalLaneState {
                        lane: Some(g.lane_ids[k]),
                        state: Some(g.state[i].as_i32()),
                        stop_point: Some(map_point(&g.stop_point[i])),
                    }
                })
                .collect(),
        })
        .collect();
    Ok(proto::Scenario {
        timestamps_seconds: s.timestamps_seconds.clone(),
        tracks,
        objects_of_interest: s
            .objects_of_interest
            .iter()
            .map(|&v| to_i32(s, "object of interest", v))
            .collect::<Result<_>>()?,
        scenario_id: Some(s.id.clone()),
        sdc_track_index: Some(to_i32(s, "sdc_index", s.sdc_index)?),
        dynamic_map_states,
        map_features: s
            .map_features
            .iter()
            .map(|f| map_feature(s, f))
            .collect::<Result<_>>()?,
        current_time_index: Some(to_i32(s, "current_time_index", s.current_time_index)?),
        tracks_to_predict: s
            .tracks_to_predict
            .iter()
            .map(|r| {
                Ok(proto::RequiredPrediction {
                    track_index: Some(to_i32(s, "track to predict", r.track_index)?),
                    difficulty: Some(r.difficulty),
                })
            })
            .collect::<Result<_>>()?,
    })
}

/// Serialises a scenario to `Scenario` proto bytes.
pub fn encode_scenario(s: &Scenario) -> Result<Vec<u8>> {
    Ok(scenario_to_proto(s)?.encode_to_vec())
}

/// Writes scenarios as one TFRecord shard of `Scenario` protos; returns the record count.
pub fn write_scenarios<'a>(
    path: &Path,
    scenarios: impl IntoIterator<Item = &'a Scenario>,
) -> Result<u64> {
    let mut w = TfRecordWriter::create(path)?;
    for s in scenarios {
        w.write_record(&encode_scenario(s)?)?;
    }
    let n = w.records();
    w.finish()?;
    Ok(n)
}
