//! Hand-written prost messages for the two WOMD payloads: the `Scenario` proto
//! (proto2, package `waymo.open_dataset`) and `tf.train.Example`. Field numbers
//! follow `docs/womd-format.md`. Scalars are `Option` (proto2 presence); enums are
//! held as `i32` (same varint wire form), so unknown enum values never fail a decode.
//! Unknown fields (3, 12, 13 in real Scenario files) are skipped by prost, and
//! repeated scalars decode from both packed and unpacked encodings.

use std::collections::HashMap;

/// `waymo.open_dataset.Scenario`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Scenario {
    /// Time of each step (s); one per step, the shared time axis of all tracks.
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub timestamps_seconds: Vec<f64>,
    /// One track per object, each with a state per step.
    #[prost(message, repeated, tag = "2")]
    pub tracks: Vec<Track>,
    /// Track ids (not indices) of the objects of interest.
    #[prost(int32, repeated, packed = "false", tag = "4")]
    pub objects_of_interest: Vec<i32>,
    /// The scenario's unique id.
    #[prost(string, optional, tag = "5")]
    pub scenario_id: Option<String>,
    /// Index into `tracks` of the self-driving car.
    #[prost(int32, optional, tag = "6")]
    pub sdc_track_index: Option<i32>,
    /// Traffic-signal states, one entry per step.
    #[prost(message, repeated, tag = "7")]
    pub dynamic_map_states: Vec<DynamicMapState>,
    /// The static map.
    #[prost(message, repeated, tag = "8")]
    pub map_features: Vec<MapFeature>,
    /// Index of the current step in `timestamps_seconds` (the end of the observed past).
    #[prost(int32, optional, tag = "10")]
    pub current_time_index: Option<i32>,
    /// Tracks whose futures the prediction task asks for.
    #[prost(message, repeated, tag = "11")]
    pub tracks_to_predict: Vec<RequiredPrediction>,
}

/// `Track`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Track {
    /// The object's track id, unique within the scenario.
    #[prost(int32, optional, tag = "1")]
    pub id: Option<i32>,
    /// `ObjectType` enum.
    #[prost(int32, optional, tag = "2")]
    pub object_type: Option<i32>,
    /// The object's state at each step, aligned with `Scenario::timestamps_seconds`.
    #[prost(message, repeated, tag = "3")]
    pub states: Vec<ObjectState>,
}

/// `ObjectState`: one step of a track.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ObjectState {
    /// Box centre x (m).
    #[prost(double, optional, tag = "2")]
    pub center_x: Option<f64>,
    /// Box centre y (m).
    #[prost(double, optional, tag = "3")]
    pub center_y: Option<f64>,
    /// Box centre z (m).
    #[prost(double, optional, tag = "4")]
    pub center_z: Option<f64>,
    /// Box length along the heading (m).
    #[prost(float, optional, tag = "5")]
    pub length: Option<f32>,
    /// Box width (m).
    #[prost(float, optional, tag = "6")]
    pub width: Option<f32>,
    /// Box height (m).
    #[prost(float, optional, tag = "7")]
    pub height: Option<f32>,
    /// Box heading (rad), as logged (not wrapped).
    #[prost(float, optional, tag = "8")]
    pub heading: Option<f32>,
    /// Velocity x (m/s).
    #[prost(float, optional, tag = "9")]
    pub velocity_x: Option<f32>,
    /// Velocity y (m/s).
    #[prost(float, optional, tag = "10")]
    pub velocity_y: Option<f32>,
    /// Whether the state was observed at this step; other fields are filler when false.
    #[prost(bool, optional, tag = "11")]
    pub valid: Option<bool>,
}

/// `RequiredPrediction`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RequiredPrediction {
    /// Index into `Scenario::tracks`.
    #[prost(int32, optional, tag = "1")]
    pub track_index: Option<i32>,
    /// `DifficultyLevel` enum.
    #[prost(int32, optional, tag = "2")]
    pub difficulty: Option<i32>,
}

/// `DynamicMapState`: the signals of one step.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DynamicMapState {
    /// The state of each signal-controlled lane at this step.
    #[prost(message, repeated, tag = "1")]
    pub lane_states: Vec<TrafficSignalLaneState>,
}

/// `TrafficSignalLaneState`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct TrafficSignalLaneState {
    /// Map feature id of the controlled lane.
    #[prost(int64, optional, tag = "1")]
    pub lane: Option<i64>,
    /// `State` enum.
    #[prost(int32, optional, tag = "2")]
    pub state: Option<i32>,
    /// Where vehicles in the lane stop for the signal.
    #[prost(message, optional, tag = "3")]
    pub stop_point: Option<MapPoint>,
}

/// `MapPoint`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct MapPoint {
    /// x (m).
    #[prost(double, optional, tag = "1")]
    pub x: Option<f64>,
    /// y (m).
    #[prost(double, optional, tag = "2")]
    pub y: Option<f64>,
    /// z (m).
    #[prost(double, optional, tag = "3")]
    pub z: Option<f64>,
}

/// `MapFeature`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MapFeature {
    /// The feature's id, unique within the scenario's map.
    #[prost(int64, optional, tag = "1")]
    pub id: Option<i64>,
    /// The kind-specific data; `None` when no kind field was present.
    #[prost(oneof = "FeatureData", tags = "3, 4, 5, 7, 8, 9, 10")]
    pub feature_data: Option<FeatureData>,
}

/// The `feature_data` oneof of `MapFeature`.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum FeatureData {
    /// A lane centre line.
    #[prost(message, tag = "3")]
    Lane(LaneCenter),
    /// A painted road line.
    #[prost(message, tag = "4")]
    RoadLine(RoadLine),
    /// A road edge (kerb, median).
    #[prost(message, tag = "5")]
    RoadEdge(RoadEdge),
    /// A stop sign.
    #[prost(message, tag = "7")]
    StopSign(StopSign),
    /// A crosswalk polygon.
    #[prost(message, tag = "8")]
    Crosswalk(Polygon),
    /// A speed-bump polygon.
    #[prost(message, tag = "9")]
    SpeedBump(Polygon),
    /// A driveway polygon.
    #[prost(message, tag = "10")]
    Driveway(Polygon),
}

/// `LaneCenter`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LaneCenter {
    /// Legal speed limit (mph).
    #[prost(double, optional, tag = "1")]
    pub speed_limit_mph: Option<f64>,
    /// `LaneType` enum: 0 UNDEFINED, 1 FREEWAY, 2 SURFACE_STREET, 3 BIKE_LANE.
    #[prost(int32, optional, tag = "2")]
    pub r#type: Option<i32>,
    /// Whether the lane interpolates between two other lanes (as through an intersection).
    #[prost(bool, optional, tag = "3")]
    pub interpolating: Option<bool>,
    /// Centre-line points, in driving order.
    #[prost(message, repeated, tag = "8")]
    pub polyline: Vec<MapPoint>,
    /// Ids of the lanes that lead into this one.
    #[prost(int64, repeated, packed = "true", tag = "9")]
    pub entry_lanes: Vec<i64>,
    /// Ids of the lanes this one leads into.
    #[prost(int64, repeated, packed = "true", tag = "10")]
    pub exit_lanes: Vec<i64>,
    /// Lanes adjacent on the left, with the overlapping index ranges.
    #[prost(message, repeated, tag = "11")]
    pub left_neighbors: Vec<LaneNeighbor>,
    /// Lanes adjacent on the right, with the overlapping index ranges.
    #[prost(message, repeated, tag = "12")]
    pub right_neighbors: Vec<LaneNeighbor>,
    /// Road lines or edges bounding the lane on the left.
    #[prost(message, repeated, tag = "13")]
    pub left_boundaries: Vec<BoundarySegment>,
    /// Road lines or edges bounding the lane on the right.
    #[prost(message, repeated, tag = "14")]
    pub right_boundaries: Vec<BoundarySegment>,
}

/// `BoundarySegment`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct BoundarySegment {
    /// Index into the lane's polyline where the segment starts.
    #[prost(int32, optional, tag = "1")]
    pub lane_start_index: Option<i32>,
    /// Index into the lane's polyline where the segment ends.
    #[prost(int32, optional, tag = "2")]
    pub lane_end_index: Option<i32>,
    /// Id of the road-line or road-edge feature forming the boundary.
    #[prost(int64, optional, tag = "3")]
    pub boundary_feature_id: Option<i64>,
    /// `RoadLine.RoadLineType` enum.
    #[prost(int32, optional, tag = "4")]
    pub boundary_type: Option<i32>,
}

/// `LaneNeighbor`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct LaneNeighbor {
    /// Map feature id of the neighbouring lane.
    #[prost(int64, optional, tag = "1")]
    pub feature_id: Option<i64>,
    /// Index into this lane's polyline where the neighbour starts.
    #[prost(int32, optional, tag = "2")]
    pub self_start_index: Option<i32>,
    /// Index into this lane's polyline where the neighbour ends.
    #[prost(int32, optional, tag = "3")]
    pub self_end_index: Option<i32>,
    /// Index into the neighbour's polyline where the overlap starts.
    #[prost(int32, optional, tag = "4")]
    pub neighbor_start_index: Option<i32>,
    /// Index into the neighbour's polyline where the overlap ends.
    #[prost(int32, optional, tag = "5")]
    pub neighbor_end_index: Option<i32>,
    /// Boundaries between this lane and the neighbour.
    #[prost(message, repeated, tag = "6")]
    pub boundaries: Vec<BoundarySegment>,
}

/// `RoadLine`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RoadLine {
    /// `RoadLineType` enum (0 UNKNOWN … 8 PASSING_DOUBLE_YELLOW).
    #[prost(int32, optional, tag = "1")]
    pub r#type: Option<i32>,
    /// The line's points.
    #[prost(message, repeated, tag = "2")]
    pub polyline: Vec<MapPoint>,
}

/// `RoadEdge`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RoadEdge {
    /// `RoadEdgeType` enum: 0 UNKNOWN, 1 BOUNDARY, 2 MEDIAN.
    #[prost(int32, optional, tag = "1")]
    pub r#type: Option<i32>,
    /// The edge's points; drivable area on the left.
    #[prost(message, repeated, tag = "2")]
    pub polyline: Vec<MapPoint>,
}

/// `StopSign`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct StopSign {
    /// Ids of the lanes the sign controls.
    #[prost(int64, repeated, packed = "false", tag = "1")]
    pub lane: Vec<i64>,
    /// Where the sign stands.
    #[prost(message, optional, tag = "2")]
    pub position: Option<MapPoint>,
}

/// `Crosswalk`, `SpeedBump` and `Driveway` share this shape: field 1, the polygon.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Polygon {
    /// The polygon's vertices, in order.
    #[prost(message, repeated, tag = "1")]
    pub polygon: Vec<MapPoint>,
}

/// `tf.train.Example`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Example {
    /// The feature map; `None` when field 1 is absent.
    #[prost(message, optional, tag = "1")]
    pub features: Option<Features>,
}

/// `tf.train.Features`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Features {
    /// Feature key (e.g. `state/past/x`) to its value list.
    #[prost(map = "string, message", tag = "1")]
    pub feature: HashMap<String, Feature>,
}

/// `tf.train.Feature`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Feature {
    /// Which list the feature holds; `None` when it holds none.
    #[prost(oneof = "FeatureKind", tags = "1, 2, 3")]
    pub kind: Option<FeatureKind>,
}

/// The `kind` oneof of `tf.train.Feature`.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum FeatureKind {
    /// Byte-string values.
    #[prost(message, tag = "1")]
    BytesList(BytesList),
    /// float32 values.
    #[prost(message, tag = "2")]
    FloatList(FloatList),
    /// int64 values.
    #[prost(message, tag = "3")]
    Int64List(Int64List),
}

/// `tf.train.BytesList`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct BytesList {
    /// The byte strings.
    #[prost(bytes = "vec", repeated, tag = "1")]
    pub value: Vec<Vec<u8>>,
}

/// `tf.train.FloatList`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FloatList {
    /// The floats.
    #[prost(float, repeated, packed = "true", tag = "1")]
    pub value: Vec<f32>,
}

/// `tf.train.Int64List`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Int64List {
    /// The integers.
    #[prost(int64, repeated, packed = "true", tag = "1")]
    pub value: Vec<i64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn repeated_scalars_decode_packed_and_unpacked() {
        // Field 1 of FloatList, unpacked: key 0x0d (field 1, wire 5) per value.
        let mut unpacked = Vec::new();
        for v in [1.5f32, -2.0] {
            unpacked.push(0x0d);
            unpacked.extend_from_slice(&v.to_le_bytes());
        }
        let packed = FloatList {
            value: vec![1.5, -2.0],
        }
        .encode_to_vec();
        assert_eq!(packed[0], 0x0a, "prost writes FloatList packed");
        assert_eq!(
            FloatList::decode(&unpacked[..]).unwrap().value,
            vec![1.5, -2.0]
        );
        assert_eq!(
            FloatList::decode(&packed[..]).unwrap().value,
            vec![1.5, -2.0]
        );

        // Scenario.timestamps_seconds is written unpacked; a packed form also decodes.
        let s = Scenario {
            timestamps_seconds: vec![0.0, 0.1],
            ..Default::default()
        };
        let unpacked = s.encode_to_vec();
        assert_eq!(unpacked[0], 0x09, "field 1, wire type 1 (fixed64)");
        let mut packed = vec![0x0a, 16];
        for v in [0.0f64, 0.1] {
            packed.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(
            Scenario::decode(&packed[..]).unwrap().timestamps_seconds,
            vec![0.0, 0.1]
        );

        // entry_lanes is packed in the schema; an unpacked varint run decodes as well.
        let unpacked_lanes = [0x48u8, 7, 0x48, 9]; // field 9, wire 0, twice
        assert_eq!(
            LaneCenter::decode(&unpacked_lanes[..]).unwrap().entry_lanes,
            vec![7, 9]
        );
    }

    #[test]
    fn unknown_fields_are_skipped() {
        // Field 3 (length-delimited, 2 bytes) and field 12 (varint) before field 5.
        let mut b = vec![0x1a, 2, 0xff, 0xff, 0x60, 0x05];
        b.extend_from_slice(&[0x2a, 3]);
        b.extend_from_slice(b"abc");
        let s = Scenario::decode(&b[..]).unwrap();
        assert_eq!(s.scenario_id.as_deref(), Some("abc"));
    }
}
