//! The columnar scenario every later stage reads, whichever WOMD payload it came from.
//!
//! Per-object, per-step arrays are stored row-major as `[object * num_steps + step]`.
//! Values are kept as the payload holds them (invalid steps keep the payload's own
//! filler values) so that writing a `Scenario` and reading it back is lossless;
//! conversions to simulator conventions (−1 at invalid steps, mean box sizes, the
//! float32 yaw wrap) belong to the simulator crate.

use serde::{Deserialize, Serialize};

/// WOMD `Track.ObjectType`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum ObjectType {
    /// Type not set in the payload.
    Unset = 0,
    /// A car, truck, bus or other motor vehicle.
    Vehicle = 1,
    /// A pedestrian.
    Pedestrian = 2,
    /// A cyclist.
    Cyclist = 3,
    /// Any other type, including proto values outside 0–4.
    Other = 4,
}

impl ObjectType {
    /// Maps the proto enum value; unknown values become `Other` (proto2 keeps them, we must not panic).
    pub fn from_i32(v: i32) -> Self {
        match v {
            0 => Self::Unset,
            1 => Self::Vehicle,
            2 => Self::Pedestrian,
            3 => Self::Cyclist,
            _ => Self::Other,
        }
    }
    /// The proto enum value.
    pub fn as_i32(self) -> i32 {
        self as i32
    }
    /// Lower-case name (`"vehicle"`, …), as `inspect` reports it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unset => "unset",
            Self::Vehicle => "vehicle",
            Self::Pedestrian => "pedestrian",
            Self::Cyclist => "cyclist",
            Self::Other => "other",
        }
    }
}

/// WOMD `TrafficSignalLaneState.State` (same integers as Waymax's `TrafficLightStates`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SignalState {
    /// State unknown or not reported (proto 0 and unknown values).
    Unknown = 0,
    /// Red arrow.
    ArrowStop = 1,
    /// Yellow arrow.
    ArrowCaution = 2,
    /// Green arrow.
    ArrowGo = 3,
    /// Red light.
    Stop = 4,
    /// Yellow light.
    Caution = 5,
    /// Green light.
    Go = 6,
    /// Flashing red light.
    FlashingStop = 7,
    /// Flashing yellow light.
    FlashingCaution = 8,
}

impl SignalState {
    /// Maps the proto enum value; unknown values become `Unknown`.
    pub fn from_i32(v: i32) -> Self {
        match v {
            1 => Self::ArrowStop,
            2 => Self::ArrowCaution,
            3 => Self::ArrowGo,
            4 => Self::Stop,
            5 => Self::Caution,
            6 => Self::Go,
            7 => Self::FlashingStop,
            8 => Self::FlashingCaution,
            _ => Self::Unknown,
        }
    }
    /// The proto enum value.
    pub fn as_i32(self) -> i32 {
        self as i32
    }
    /// ARROW_STOP, STOP or FLASHING_STOP: the states every red-light rule in the method treats as red.
    pub fn is_red(self) -> bool {
        matches!(self, Self::ArrowStop | Self::Stop | Self::FlashingStop)
    }
}

/// Which payload a scenario was decoded from; the tf.Example form lacks some fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Payload {
    /// A `waymo.open_dataset.Scenario` proto.
    Scenario,
    /// A `tf.Example` of the motion dataset.
    TfExample,
}

/// Per-object arrays. `A = num_objects`, `T = num_steps`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Objects {
    /// Number of objects `A`.
    pub num_objects: usize,
    /// Number of steps `T`.
    pub num_steps: usize,
    /// Track id [A].
    pub id: Vec<i64>,
    /// [A].
    pub object_type: Vec<ObjectType>,
    /// [A, T] positions (metres; doubles in the Scenario proto, float32 in tf.Example).
    pub x: Vec<f64>,
    /// [A, T] y positions (m).
    pub y: Vec<f64>,
    /// [A, T] z positions (m).
    pub z: Vec<f64>,
    /// [A, T] box heading, wrapped to [−π, π) at parse time.
    pub yaw: Vec<f32>,
    /// [A, T] box size as logged per step.
    pub length: Vec<f32>,
    /// [A, T] box width (m) as logged per step.
    pub width: Vec<f32>,
    /// [A, T] box height (m) as logged per step.
    pub height: Vec<f32>,
    /// [A, T] velocity (m/s).
    pub vel_x: Vec<f32>,
    /// [A, T] velocity y (m/s).
    pub vel_y: Vec<f32>,
    /// [A, T].
    pub valid: Vec<bool>,
}

impl Objects {
    /// Columns of `n` zeroed entries (`n` is `a * t`, or 0 when the payload cannot back them).
    pub(crate) fn zeroed(a: usize, t: usize, n: usize) -> Self {
        Self {
            num_objects: a,
            num_steps: t,
            id: Vec::with_capacity(a),
            object_type: Vec::with_capacity(a),
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            yaw: vec![0.0; n],
            length: vec![0.0; n],
            width: vec![0.0; n],
            height: vec![0.0; n],
            vel_x: vec![0.0; n],
            vel_y: vec![0.0; n],
            valid: vec![false; n],
        }
    }

    /// Index of `(object, step)` in the [A, T] arrays.
    #[inline]
    pub fn idx(&self, object: usize, step: usize) -> usize {
        object * self.num_steps + step
    }
    /// Per-object mean of a per-step size over valid steps, −1 when never valid (Waymax's masked mean).
    pub fn mean_over_valid(&self, field: &[f32], object: usize) -> f32 {
        let row = object * self.num_steps..(object + 1) * self.num_steps;
        let (mut sum, mut n) = (0f32, 0u32);
        for (v, ok) in field[row.clone()].iter().zip(&self.valid[row]) {
            if *ok {
                sum += *v;
                n += 1;
            }
        }
        if n == 0 {
            -1.0
        } else {
            sum / n as f32
        }
    }
}

/// `RequiredPrediction` of the Scenario proto.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RequiredPrediction {
    /// Index of the object in [`Objects`].
    pub track_index: usize,
    /// 0 NONE, 1 LEVEL_1, 2 LEVEL_2.
    pub difficulty: i32,
}

/// A `BoundarySegment` of a lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoundarySegment {
    /// Index into the lane's points where the segment starts.
    pub lane_start_index: i32,
    /// Index into the lane's points where the segment ends.
    pub lane_end_index: i32,
    /// Id of the road-line or road-edge feature forming the boundary.
    pub boundary_feature_id: i64,
    /// RoadLine type enum.
    pub boundary_type: i32,
}

/// A `LaneNeighbor` of a lane.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LaneNeighbor {
    /// Map feature id of the neighbouring lane.
    pub feature_id: i64,
    /// Index into this lane's points where the neighbour starts.
    pub self_start_index: i32,
    /// Index into this lane's points where the neighbour ends.
    pub self_end_index: i32,
    /// Index into the neighbour's points where the overlap starts.
    pub neighbor_start_index: i32,
    /// Index into the neighbour's points where the overlap ends.
    pub neighbor_end_index: i32,
    /// Boundaries between this lane and the neighbour.
    pub boundaries: Vec<BoundarySegment>,
}

/// Lane-centre attributes. Connectivity and speed limit are `None` when the payload lacks them (tf.Example).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lane {
    /// 0 UNDEFINED, 1 FREEWAY, 2 SURFACE_STREET, 3 BIKE_LANE.
    pub lane_type: i32,
    /// Legal speed limit (mph); `None` when absent from the payload.
    pub speed_limit_mph: Option<f64>,
    /// Whether the lane interpolates between two other lanes (as through an intersection).
    pub interpolating: bool,
    /// Ids of the lanes that lead into this one; `None` for tf.Example input.
    pub entry_lanes: Option<Vec<i64>>,
    /// Ids of the lanes this one leads into; `None` for tf.Example input.
    pub exit_lanes: Option<Vec<i64>>,
    /// Lanes adjacent on the left.
    pub left_neighbors: Vec<LaneNeighbor>,
    /// Lanes adjacent on the right.
    pub right_neighbors: Vec<LaneNeighbor>,
    /// Road lines or edges bounding the lane on the left.
    pub left_boundaries: Vec<BoundarySegment>,
    /// Road lines or edges bounding the lane on the right.
    pub right_boundaries: Vec<BoundarySegment>,
}

/// What a map feature is, with its kind-specific attributes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FeatureKind {
    /// A lane centre line; the points run in driving order.
    Lane(Lane),
    /// RoadLine type enum (0 UNKNOWN … 8 PASSING_DOUBLE_YELLOW).
    RoadLine {
        /// RoadLine type enum value.
        line_type: i32,
    },
    /// RoadEdge type enum (0 UNKNOWN, 1 BOUNDARY, 2 MEDIAN); drivable area on the left.
    RoadEdge {
        /// RoadEdge type enum value.
        edge_type: i32,
    },
    /// Lanes controlled by the sign; the sign position is the feature's single point.
    StopSign {
        /// Ids of the controlled lanes.
        lanes: Vec<i64>,
    },
    /// A crosswalk; the points are the polygon's vertices.
    Crosswalk,
    /// A speed bump; the points are the polygon's vertices.
    SpeedBump,
    /// A driveway; the points are the polygon's vertices.
    Driveway,
}

/// Short names of the feature kinds, in the order `inspect` reports them.
pub const FEATURE_KIND_NAMES: [&str; 7] = [
    "lane",
    "road_line",
    "road_edge",
    "stop_sign",
    "crosswalk",
    "speed_bump",
    "driveway",
];

impl FeatureKind {
    /// Short name, one of [`FEATURE_KIND_NAMES`].
    pub fn name(&self) -> &'static str {
        FEATURE_KIND_NAMES[self.ordinal()]
    }
    /// Position of the kind in [`FEATURE_KIND_NAMES`] (0 lane … 6 driveway).
    pub fn ordinal(&self) -> usize {
        match self {
            Self::Lane(_) => 0,
            Self::RoadLine { .. } => 1,
            Self::RoadEdge { .. } => 2,
            Self::StopSign { .. } => 3,
            Self::Crosswalk => 4,
            Self::SpeedBump => 5,
            Self::Driveway => 6,
        }
    }
}

/// One map feature: id, kind and its points (a polyline, a polygon's vertices, or one point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapFeature {
    /// The feature's id, unique within the map.
    pub id: i64,
    /// What the feature is.
    pub kind: FeatureKind,
    /// `[x, y, z]` points (m).
    pub points: Vec<[f64; 3]>,
}

/// Roadgraph samples exactly as a tf.Example holds them (Waymax map element ids in `kind`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RoadgraphSamples {
    /// `[x, y, z]` position of each sample (m).
    pub xyz: Vec<[f32; 3]>,
    /// Direction of each sample, `[dx, dy, dz]`, as the payload holds it.
    pub dir: Vec<[f32; 3]>,
    /// Waymax map element type of each sample.
    pub kind: Vec<i64>,
    /// Map feature id of each sample.
    pub id: Vec<i64>,
    /// Whether each sample is valid (padding rows are not).
    pub valid: Vec<bool>,
}

/// Traffic signals matched by lane id across steps. `L = lane_ids.len()`, arrays are [L, T].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Signals {
    /// Number of steps `T` (the scenario's).
    pub num_steps: usize,
    /// Controlled lane id per signal, in order of first appearance.
    pub lane_ids: Vec<i64>,
    /// [L, T] signal state; `Unknown` at steps the lane was not reported.
    pub state: Vec<SignalState>,
    /// [L, T] `[x, y, z]` stop point (m); zeros at steps the lane was not reported.
    pub stop_point: Vec<[f64; 3]>,
    /// [L, T] whether the lane's state was reported at the step.
    pub valid: Vec<bool>,
}

impl Signals {
    /// Index of `(signal, step)` in the [L, T] arrays.
    #[inline]
    pub fn idx(&self, signal: usize, step: usize) -> usize {
        signal * self.num_steps + step
    }
    /// Number of signal-controlled lanes `L`.
    pub fn num_signals(&self) -> usize {
        self.lane_ids.len()
    }
    /// Largest number of valid signals at any one step.
    pub fn max_valid_per_step(&self) -> usize {
        (0..self.num_steps)
            .map(|t| {
                (0..self.num_signals())
                    .filter(|&s| self.valid[self.idx(s, t)])
                    .count()
            })
            .max()
            .unwrap_or(0)
    }
}

/// One WOMD scenario in columnar form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The scenario id.
    pub id: String,
    /// Which payload it was decoded from.
    pub payload: Payload,
    /// Time of each step (s), length `T`.
    pub timestamps_seconds: Vec<f64>,
    /// Index of the current step (the last observed one; 10 in WOMD).
    pub current_time_index: usize,
    /// Object index of the self-driving car.
    pub sdc_index: usize,
    /// The per-object arrays.
    pub objects: Objects,
    /// Objects the prediction task asks for, with difficulty.
    pub tracks_to_predict: Vec<RequiredPrediction>,
    /// Track ids of the objects of interest.
    pub objects_of_interest: Vec<i64>,
    /// Map features in payload order (tf.Example: rebuilt by grouping samples by id).
    pub map_features: Vec<MapFeature>,
    /// The tf.Example's own roadgraph samples, used as they are by the simulator; `None` for Scenario input.
    pub roadgraph_samples: Option<RoadgraphSamples>,
    /// Traffic signals by controlled lane.
    pub signals: Signals,
}

impl Scenario {
    /// Number of steps `T`.
    pub fn num_steps(&self) -> usize {
        self.objects.num_steps
    }
    /// Whether `object` is the self-driving car.
    pub fn is_sdc(&self, object: usize) -> bool {
        object == self.sdc_index
    }
    /// Whether `object` is among the tracks to predict.
    pub fn is_track_to_predict(&self, object: usize) -> bool {
        self.tracks_to_predict
            .iter()
            .any(|r| r.track_index == object)
    }
    /// Whether `object`'s track id is among the objects of interest; panics if `object` ≥ `A`.
    pub fn is_object_of_interest(&self, object: usize) -> bool {
        self.objects_of_interest.contains(&self.objects.id[object])
    }
    /// Whether lane connectivity and speed limits are present (false for tf.Example input).
    pub fn has_lane_connectivity(&self) -> bool {
        self.payload == Payload::Scenario
    }
    /// Object counts by type, indexed by `ObjectType as usize`.
    pub fn tracks_by_type(&self) -> [usize; 5] {
        let mut n = [0; 5];
        for t in &self.objects.object_type {
            n[*t as usize] += 1;
        }
        n
    }
    /// Map feature counts indexed by `FeatureKind::ordinal`.
    pub fn features_by_kind(&self) -> [usize; 7] {
        let mut n = [0; 7];
        for f in &self.map_features {
            n[f.kind.ordinal()] += 1;
        }
        n
    }
}

/// Wraps an angle to [−π, π); values already in range are returned unchanged, so the wrap is idempotent.
pub fn wrap_angle_f32(h: f32) -> f32 {
    use std::f64::consts::PI;
    if (-std::f32::consts::PI..std::f32::consts::PI).contains(&h) {
        return h;
    }
    let w = (h as f64 + PI).rem_euclid(2.0 * PI) - PI;
    let w = w as f32;
    if w >= std::f32::consts::PI {
        -std::f32::consts::PI
    } else {
        w
    }
}
