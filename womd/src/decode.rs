//! Payload decoding: a record's bytes (a `Scenario` proto or a `tf.Example`) into the
//! columnar [`Scenario`].
//!
//! Conventions: headings are wrapped with [`wrap_angle_f32`]; tracks and map
//! features keep payload order; signals are matched by lane id across steps (lane
//! ids in order of first appearance, arrays `[L, T]`). For a tf.Example, padding
//! rows (id −1) are dropped, past/current/future are joined into one time axis, the
//! map is rebuilt by grouping roadgraph samples into contiguous runs of one id, and
//! what the form lacks (lane connectivity, speed limits, stop-sign lanes, the
//! difficulty of predictions) is left `None` or empty.

use std::collections::HashMap;

use prost::Message;
use serde::Serialize;

use crate::error::{Result, WomdError};
use crate::proto;
use crate::scenario::*;
use crate::tfrecord::RecordLocation;
use crate::wire::{Fields, WireValue};

/// Which payload to expect in a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum PayloadChoice {
    /// Detect per record from the top-level fields.
    #[default]
    Auto,
    /// Always decode as a `Scenario` proto.
    Scenario,
    /// Always decode as a `tf.Example`.
    TfExample,
}

/// Steps of the tf.Example's past, current and future groups.
pub const EXAMPLE_PAST_STEPS: usize = 10;
/// Steps in the tf.Example's current group (the current step itself).
pub const EXAMPLE_CURRENT_STEPS: usize = 1;
/// Steps in the tf.Example's future group.
pub const EXAMPLE_FUTURE_STEPS: usize = 80;
/// Traffic-light slots per step in a tf.Example.
pub const EXAMPLE_SIGNAL_SLOTS: usize = 16;
/// WOMD's step length, used only to fill timestamps of steps no object is valid at.
pub(crate) const STEP_SECONDS: f64 = 0.1;

const TIME_GROUPS: [(&str, usize); 3] = [
    ("past", EXAMPLE_PAST_STEPS),
    ("current", EXAMPLE_CURRENT_STEPS),
    ("future", EXAMPLE_FUTURE_STEPS),
];

/// Tells a Scenario from a tf.Example by the top-level fields: a Scenario has
/// field 5 (id), 2 (tracks), 7, 8, 11 (messages), 6, 10 (varints) or unpacked
/// doubles in field 1; an Example has only field 1 holding a `Features` map.
/// The error string says why the bytes are neither.
pub fn detect_payload(bytes: &[u8]) -> std::result::Result<Payload, String> {
    if bytes.is_empty() {
        return Err("empty payload".into());
    }
    let mut scenario_fields = false;
    let mut only_field_1 = true;
    let mut features: Option<&[u8]> = None;
    for f in Fields::new(bytes) {
        let (num, v) = f.map_err(|e| format!("not a protobuf message: {e}"))?;
        match (num, v) {
            (1, WireValue::Bytes(b)) => {
                features.get_or_insert(b);
            }
            (1, WireValue::Fixed64)
            | (2 | 5 | 7 | 8 | 11, WireValue::Bytes(_))
            | (6 | 10, WireValue::Varint) => {
                scenario_fields = true;
                only_field_1 = false;
            }
            _ => only_field_1 = false,
        }
    }
    if scenario_fields {
        return Ok(Payload::Scenario);
    }
    if only_field_1 {
        if let Some(b) = features {
            if looks_like_features(b) {
                return Ok(Payload::TfExample);
            }
        }
    }
    Err("no Scenario fields (5 id, 2 tracks, ...) and no tf.Example feature map".into())
}

fn looks_like_features(b: &[u8]) -> bool {
    Fields::new(b).all(|f| match f {
        Ok((1, WireValue::Bytes(entry))) => {
            let mut has_key = false;
            for g in Fields::new(entry) {
                match g {
                    Ok((1, WireValue::Bytes(_))) => has_key = true,
                    Ok((2, WireValue::Bytes(_))) => {}
                    _ => return false,
                }
            }
            has_key
        }
        _ => false,
    })
}

/// The id of a Scenario payload, read from its top-level field 5 without decoding the rest
/// (the last occurrence wins, as in a full decode). `None` for a tf.Example, a malformed
/// message or an id that is not UTF-8: decode the record to learn more.
pub fn peek_scenario_id(bytes: &[u8], choice: PayloadChoice) -> Option<String> {
    let is_scenario = match choice {
        PayloadChoice::Scenario => true,
        PayloadChoice::TfExample => false,
        PayloadChoice::Auto => matches!(detect_payload(bytes), Ok(Payload::Scenario)),
    };
    if !is_scenario {
        return None;
    }
    let mut id = None;
    for f in Fields::new(bytes) {
        match f {
            Ok((5, WireValue::Bytes(b))) => id = Some(b),
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    std::str::from_utf8(id?).ok().map(str::to_string)
}

/// Decodes one record's payload, detecting its kind when `choice` is `Auto`.
pub fn decode_record(
    bytes: &[u8],
    loc: &RecordLocation,
    choice: PayloadChoice,
) -> Result<Scenario> {
    let kind = match choice {
        PayloadChoice::Scenario => Payload::Scenario,
        PayloadChoice::TfExample => Payload::TfExample,
        PayloadChoice::Auto => {
            detect_payload(bytes).map_err(|reason| WomdError::UnknownPayload {
                path: loc.path.clone(),
                record: loc.index,
                offset: loc.offset,
                reason,
            })?
        }
    };
    match kind {
        Payload::Scenario => decode_scenario_proto(bytes, loc),
        Payload::TfExample => decode_tf_example(bytes, loc),
    }
}

/// Decodes a `Scenario` proto payload with the schema-specific wire decoder
/// ([`crate::scenario_wire`]), the default.
pub fn decode_scenario_proto(bytes: &[u8], loc: &RecordLocation) -> Result<Scenario> {
    crate::scenario_wire::decode_scenario_wire(bytes, loc)
}

/// Decodes a `Scenario` proto payload through prost's message tree and
/// [`scenario_from_proto`]: the reference the wire decoder is tested against, and the
/// baseline of the decode benchmark. Same result, same error kinds.
pub fn decode_scenario_prost(bytes: &[u8], loc: &RecordLocation) -> Result<Scenario> {
    let p =
        proto::Scenario::decode(bytes).map_err(|source| protobuf_error(loc, "Scenario", source))?;
    scenario_from_proto(p, loc)
}

/// Decodes a `tf.Example` payload.
pub fn decode_tf_example(bytes: &[u8], loc: &RecordLocation) -> Result<Scenario> {
    let ex = proto::Example::decode(bytes)
        .map_err(|source| protobuf_error(loc, "tf.Example", source))?;
    scenario_from_example(&ex, loc)
}

fn protobuf_error(
    loc: &RecordLocation,
    kind: &'static str,
    source: prost::DecodeError,
) -> WomdError {
    WomdError::Protobuf {
        path: loc.path.clone(),
        record: loc.index,
        offset: loc.offset,
        kind,
        source: source.into(),
    }
}

pub(crate) fn invalid(
    loc: &RecordLocation,
    field: impl Into<String>,
    detail: impl Into<String>,
) -> WomdError {
    WomdError::InvalidField {
        path: loc.path.clone(),
        record: loc.index,
        offset: loc.offset,
        field: field.into(),
        detail: detail.into(),
    }
}

pub(crate) fn index_in(
    loc: &RecordLocation,
    field: &str,
    v: Option<i32>,
    len: usize,
) -> Result<usize> {
    let v = v.ok_or_else(|| invalid(loc, field, "missing"))?;
    usize::try_from(v)
        .ok()
        .filter(|&i| i < len)
        .ok_or_else(|| invalid(loc, field, format!("{v} is out of range 0..{len}")))
}

#[inline]
fn point(p: &proto::MapPoint) -> [f64; 3] {
    [p.x.unwrap_or(0.0), p.y.unwrap_or(0.0), p.z.unwrap_or(0.0)]
}

/// Converts a decoded `Scenario` proto.
pub fn scenario_from_proto(p: proto::Scenario, loc: &RecordLocation) -> Result<Scenario> {
    let a = p.tracks.len();
    let t = if p.timestamps_seconds.is_empty() {
        p.tracks.first().map_or(0, |tr| tr.states.len())
    } else {
        p.timestamps_seconds.len()
    };
    let objects = objects_from_tracks(&p.tracks, t, loc)?;
    let sdc_index = if a == 0 {
        0
    } else {
        index_in(loc, "sdc_track_index", p.sdc_track_index, a)?
    };
    let current_time_index = match p.current_time_index {
        None if t == 0 => 0,
        v => index_in(loc, "current_time_index", v, t)?,
    };
    let tracks_to_predict = p
        .tracks_to_predict
        .iter()
        .enumerate()
        .map(|(i, r)| {
            Ok(RequiredPrediction {
                track_index: index_in(
                    loc,
                    &format!("tracks_to_predict[{i}].track_index"),
                    r.track_index,
                    a,
                )?,
                difficulty: r.difficulty.unwrap_or(0),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let signals = signals_from_proto(&p.dynamic_map_states, t, loc)?;
    let map_features = p
        .map_features
        .iter()
        .enumerate()
        .map(|(i, f)| map_feature_from_proto(f, i, loc))
        .collect::<Result<Vec<_>>>()?;
    Ok(Scenario {
        id: p.scenario_id.unwrap_or_default(),
        payload: Payload::Scenario,
        timestamps_seconds: if p.timestamps_seconds.is_empty() {
            (0..t).map(|i| i as f64 * STEP_SECONDS).collect()
        } else {
            p.timestamps_seconds
        },
        current_time_index,
        sdc_index,
        objects,
        tracks_to_predict,
        objects_of_interest: p
            .objects_of_interest
            .iter()
            .map(|&v| i64::from(v))
            .collect(),
        map_features,
        roadgraph_samples: None,
        signals,
    })
}

fn objects_from_tracks(tracks: &[proto::Track], t: usize, loc: &RecordLocation) -> Result<Objects> {
    let a = tracks.len();
    let n = a * t;
    let mut o = Objects {
        num_objects: a,
        num_steps: t,
        id: Vec::with_capacity(a),
        object_type: Vec::with_capacity(a),
        x: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        z: Vec::with_capacity(n),
        yaw: Vec::with_capacity(n),
        length: Vec::with_capacity(n),
        width: Vec::with_capacity(n),
        height: Vec::with_capacity(n),
        vel_x: Vec::with_capacity(n),
        vel_y: Vec::with_capacity(n),
        valid: Vec::with_capacity(n),
    };
    for (i, tr) in tracks.iter().enumerate() {
        if tr.states.len() != t {
            return Err(invalid(
                loc,
                format!("tracks[{i}].states"),
                format!(
                    "{} states, expected {t} (one per timestamp)",
                    tr.states.len()
                ),
            ));
        }
        let id = tr
            .id
            .ok_or_else(|| invalid(loc, format!("tracks[{i}].id"), "missing"))?;
        o.id.push(i64::from(id));
        o.object_type
            .push(ObjectType::from_i32(tr.object_type.unwrap_or(0)));
        for s in &tr.states {
            o.x.push(s.center_x.unwrap_or(0.0));
            o.y.push(s.center_y.unwrap_or(0.0));
            o.z.push(s.center_z.unwrap_or(0.0));
            o.yaw.push(wrap_angle_f32(s.heading.unwrap_or(0.0)));
            o.length.push(s.length.unwrap_or(0.0));
            o.width.push(s.width.unwrap_or(0.0));
            o.height.push(s.height.unwrap_or(0.0));
            o.vel_x.push(s.velocity_x.unwrap_or(0.0));
            o.vel_y.push(s.velocity_y.unwrap_or(0.0));
            o.valid.push(s.valid.unwrap_or(false));
        }
    }
    Ok(o)
}

/// Collects signal observations `(step, lane, state, stop point)` into `[L, T]` arrays.
pub(crate) struct SignalBuilder {
    pub(crate) num_steps: usize,
    slot: HashMap<i64, usize>,
    /// Slot of the previous observation: lanes tend to come in the same order every
    /// step, so the next one is usually the slot after it (checked before hashing).
    last: usize,
    pub(crate) signals: Signals,
}

impl SignalBuilder {
    pub(crate) fn new(num_steps: usize) -> Self {
        Self {
            num_steps,
            slot: HashMap::new(),
            last: usize::MAX,
            signals: Signals {
                num_steps,
                ..Signals::default()
            },
        }
    }

    pub(crate) fn observe(&mut self, step: usize, lane: i64, state: SignalState, stop: [f64; 3]) {
        let t = self.num_steps;
        let s = &mut self.signals;
        let next = self.last.wrapping_add(1);
        let guess = if next < s.lane_ids.len() { next } else { 0 };
        let k = match s.lane_ids.get(guess) {
            Some(&l) if l == lane => guess,
            _ => *self.slot.entry(lane).or_insert_with(|| {
                s.lane_ids.push(lane);
                s.state.extend(std::iter::repeat_n(SignalState::Unknown, t));
                s.stop_point.extend(std::iter::repeat_n([0.0; 3], t));
                s.valid.extend(std::iter::repeat_n(false, t));
                s.lane_ids.len() - 1
            }),
        };
        self.last = k;
        let i = k * t + step;
        s.state[i] = state;
        s.stop_point[i] = stop;
        s.valid[i] = true;
    }
}

fn signals_from_proto(
    states: &[proto::DynamicMapState],
    t: usize,
    loc: &RecordLocation,
) -> Result<Signals> {
    if states.len() > t {
        return Err(invalid(
            loc,
            "dynamic_map_states",
            format!("{} steps, more than the {t} timestamps", states.len()),
        ));
    }
    let mut b = SignalBuilder::new(t);
    for (step, d) in states.iter().enumerate() {
        for (j, ls) in d.lane_states.iter().enumerate() {
            let lane = ls.lane.ok_or_else(|| {
                invalid(
                    loc,
                    format!("dynamic_map_states[{step}].lane_states[{j}].lane"),
                    "missing",
                )
            })?;
            let stop = ls.stop_point.as_ref().map_or([0.0; 3], point);
            b.observe(
                step,
                lane,
                SignalState::from_i32(ls.state.unwrap_or(0)),
                stop,
            );
        }
    }
    Ok(b.signals)
}

fn boundary(b: &proto::BoundarySegment) -> BoundarySegment {
    BoundarySegment {
        lane_start_index: b.lane_start_index.unwrap_or(0),
        lane_end_index: b.lane_end_index.unwrap_or(0),
        boundary_feature_id: b.boundary_feature_id.unwrap_or(0),
        boundary_type: b.boundary_type.unwrap_or(0),
    }
}

fn neighbor(n: &proto::LaneNeighbor) -> LaneNeighbor {
    LaneNeighbor {
        feature_id: n.feature_id.unwrap_or(0),
        self_start_index: n.self_start_index.unwrap_or(0),
        self_end_index: n.self_end_index.unwrap_or(0),
        neighbor_start_index: n.neighbor_start_index.unwrap_or(0),
        neighbor_end_index: n.neighbor_end_index.unwrap_or(0),
        boundaries: n.boundaries.iter().map(boundary).collect(),
    }
}

fn points(ps: &[proto::MapPoint]) -> Vec<[f64; 3]> {
    ps.iter().map(point).collect()
}

fn map_feature_from_proto(
    f: &proto::MapFeature,
    i: usize,
    loc: &RecordLocation,
) -> Result<MapFeature> {
    use proto::FeatureData as D;
    let id =
        f.id.ok_or_else(|| invalid(loc, format!("map_features[{i}].id"), "missing"))?;
    let data = f.feature_data.as_ref().ok_or_else(|| {
        invalid(
            loc,
            format!("map_features[{i}]"),
            "no feature data (lane, road_line, ...)",
        )
    })?;
    let (kind, pts) = match data {
        D::Lane(l) => (
            FeatureKind::Lane(Lane {
                lane_type: l.r#type.unwrap_or(0),
                speed_limit_mph: l.speed_limit_mph,
                interpolating: l.interpolating.unwrap_or(false),
                entry_lanes: Some(l.entry_lanes.clone()),
                exit_lanes: Some(l.exit_lanes.clone()),
                left_neighbors: l.left_neighbors.iter().map(neighbor).collect(),
                right_neighbors: l.right_neighbors.iter().map(neighbor).collect(),
                left_boundaries: l.left_boundaries.iter().map(boundary).collect(),
                right_boundaries: l.right_boundaries.iter().map(boundary).collect(),
            }),
            points(&l.polyline),
        ),
        D::RoadLine(r) => (
            FeatureKind::RoadLine {
                line_type: r.r#type.unwrap_or(0),
            },
            points(&r.polyline),
        ),
        D::RoadEdge(r) => (
            FeatureKind::RoadEdge {
                edge_type: r.r#type.unwrap_or(0),
            },
            points(&r.polyline),
        ),
        D::StopSign(s) => (
            FeatureKind::StopSign {
                lanes: s.lane.clone(),
            },
            s.position.iter().map(point).collect(),
        ),
        D::Crosswalk(p) => (FeatureKind::Crosswalk, points(&p.polygon)),
        D::SpeedBump(p) => (FeatureKind::SpeedBump, points(&p.polygon)),
        D::Driveway(p) => (FeatureKind::Driveway, points(&p.polygon)),
    };
    Ok(MapFeature {
        id,
        kind,
        points: pts,
    })
}

/// Typed, shape-checked access to a tf.Example's feature map.
struct Keys<'a> {
    map: &'a HashMap<String, proto::Feature>,
    loc: &'a RecordLocation,
}

fn kind_name(f: &proto::Feature) -> &'static str {
    match f.kind {
        Some(proto::FeatureKind::BytesList(_)) => "bytes_list",
        Some(proto::FeatureKind::FloatList(_)) => "float_list",
        Some(proto::FeatureKind::Int64List(_)) => "int64_list",
        None => "feature with no list",
    }
}

impl<'a> Keys<'a> {
    fn get(&self, key: &str) -> Result<&'a proto::Feature> {
        self.map.get(key).ok_or_else(|| WomdError::MissingKey {
            path: self.loc.path.clone(),
            record: self.loc.index,
            offset: self.loc.offset,
            key: key.to_string(),
        })
    }

    fn has(&self, key: &str) -> bool {
        self.map.contains_key(key)
    }

    fn wrong_type(&self, key: &str, expected: &'static str, f: &proto::Feature) -> WomdError {
        WomdError::WrongKeyType {
            path: self.loc.path.clone(),
            record: self.loc.index,
            offset: self.loc.offset,
            key: key.to_string(),
            expected,
            found: kind_name(f),
        }
    }

    fn check_len<T>(&self, key: &str, v: &'a [T], len: usize) -> Result<&'a [T]> {
        if v.len() == len {
            Ok(v)
        } else {
            Err(WomdError::BadShape {
                path: self.loc.path.clone(),
                record: self.loc.index,
                offset: self.loc.offset,
                key: key.to_string(),
                expected: len,
                found: v.len(),
            })
        }
    }

    fn floats_any(&self, key: &str) -> Result<&'a [f32]> {
        let f = self.get(key)?;
        match &f.kind {
            Some(proto::FeatureKind::FloatList(l)) => Ok(&l.value),
            _ => Err(self.wrong_type(key, "float_list", f)),
        }
    }

    fn ints_any(&self, key: &str) -> Result<&'a [i64]> {
        let f = self.get(key)?;
        match &f.kind {
            Some(proto::FeatureKind::Int64List(l)) => Ok(&l.value),
            _ => Err(self.wrong_type(key, "int64_list", f)),
        }
    }

    fn floats(&self, key: &str, len: usize) -> Result<&'a [f32]> {
        self.check_len(key, self.floats_any(key)?, len)
    }

    fn ints(&self, key: &str, len: usize) -> Result<&'a [i64]> {
        self.check_len(key, self.ints_any(key)?, len)
    }

    fn bytes(&self, key: &str, len: usize) -> Result<&'a [Vec<u8>]> {
        let f = self.get(key)?;
        match &f.kind {
            Some(proto::FeatureKind::BytesList(l)) => self.check_len(key, &l.value, len),
            _ => Err(self.wrong_type(key, "bytes_list", f)),
        }
    }
}

/// Converts a decoded `tf.Example` in the WOMD layout.
pub fn scenario_from_example(ex: &proto::Example, loc: &RecordLocation) -> Result<Scenario> {
    let empty = HashMap::new();
    let keys = Keys {
        map: ex.features.as_ref().map_or(&empty, |f| &f.feature),
        loc,
    };
    let id_bytes = &keys.bytes("scenario/id", 1)?[0];
    let id = String::from_utf8(id_bytes.clone())
        .map_err(|_| invalid(loc, "scenario/id", "not UTF-8"))?;

    let ids = keys.floats_any("state/id")?;
    let rows = ids.len();
    let kept: Vec<usize> = (0..rows).filter(|&r| ids[r] != -1.0).collect();
    let types = keys.floats("state/type", rows)?;
    let is_sdc = keys.ints("state/is_sdc", rows)?;
    let to_predict = keys.ints("state/tracks_to_predict", rows)?;
    let of_interest = if keys.has("state/objects_of_interest") {
        Some(keys.ints("state/objects_of_interest", rows)?)
    } else {
        None
    };

    let t: usize = TIME_GROUPS.iter().map(|g| g.1).sum();
    let a = kept.len();
    let n = a * t;
    let mut o = Objects {
        id: kept.iter().map(|&r| ids[r] as i64).collect(),
        object_type: kept
            .iter()
            .map(|&r| ObjectType::from_i32(types[r] as i32))
            .collect(),
        ..Objects::zeroed(a, t, n)
    };
    let mut step_micros: Vec<Option<i64>> = vec![None; t];
    let mut step0 = 0;
    for (group, steps) in TIME_GROUPS {
        let len = rows * steps;
        let f = |name: &str| keys.floats(&format!("state/{group}/{name}"), len);
        let (x, y, z, yaw) = (f("x")?, f("y")?, f("z")?, f("bbox_yaw")?);
        let (length, width, height) = (f("length")?, f("width")?, f("height")?);
        let (vx, vy) = (f("velocity_x")?, f("velocity_y")?);
        let valid = keys.ints(&format!("state/{group}/valid"), len)?;
        let micros = keys.ints(&format!("state/{group}/timestamp_micros"), len)?;
        for (k, &r) in kept.iter().enumerate() {
            for s in 0..steps {
                let src = r * steps + s;
                let dst = k * t + step0 + s;
                o.x[dst] = f64::from(x[src]);
                o.y[dst] = f64::from(y[src]);
                o.z[dst] = f64::from(z[src]);
                o.yaw[dst] = wrap_angle_f32(yaw[src]);
                o.length[dst] = length[src];
                o.width[dst] = width[src];
                o.height[dst] = height[src];
                o.vel_x[dst] = vx[src];
                o.vel_y[dst] = vy[src];
                o.valid[dst] = valid[src] != 0;
                if o.valid[dst] {
                    let m = &mut step_micros[step0 + s];
                    *m = Some(m.map_or(micros[src], |v| v.max(micros[src])));
                }
            }
        }
        // Steps no object is valid at take the traffic-light clock when it has one.
        let tl_key = format!("traffic_light_state/{group}/timestamp_micros");
        if keys.has(&tl_key) {
            let tl = keys.ints(&tl_key, steps)?;
            for s in 0..steps {
                if step_micros[step0 + s].is_none() && tl[s] >= 0 {
                    step_micros[step0 + s] = Some(tl[s]);
                }
            }
        }
        step0 += steps;
    }

    let sdc: Vec<usize> = (0..a).filter(|&k| is_sdc[kept[k]] == 1).collect();
    let sdc_index = match sdc.as_slice() {
        [i] => *i,
        [] if a == 0 => 0,
        other => {
            return Err(invalid(
                loc,
                "state/is_sdc",
                format!(
                    "{} rows are marked as the SDC, expected exactly 1",
                    other.len()
                ),
            ))
        }
    };
    let tracks_to_predict = (0..a)
        .filter(|&k| to_predict[kept[k]] == 1)
        .map(|track_index| RequiredPrediction {
            track_index,
            difficulty: 0,
        })
        .collect();
    let objects_of_interest = match of_interest {
        Some(v) => (0..a)
            .filter(|&k| v[kept[k]] == 1)
            .map(|k| o.id[k])
            .collect(),
        None => Vec::new(),
    };

    let samples = roadgraph_from_example(&keys)?;
    let map_features = features_from_samples(&samples, loc)?;
    let signals = signals_from_example(&keys, t)?;

    Ok(Scenario {
        id,
        payload: Payload::TfExample,
        timestamps_seconds: fill_timestamps(&step_micros),
        current_time_index: EXAMPLE_PAST_STEPS,
        sdc_index,
        objects: o,
        tracks_to_predict,
        objects_of_interest,
        map_features,
        roadgraph_samples: Some(samples),
        signals,
    })
}

/// Seconds per step; a step with no clock at all is placed 0.1 s after the last known one
/// (or before the first known one).
fn fill_timestamps(micros: &[Option<i64>]) -> Vec<f64> {
    let known: Vec<Option<f64>> = micros.iter().map(|m| m.map(|v| v as f64 / 1e6)).collect();
    let first = known.iter().position(Option::is_some);
    let mut out = Vec::with_capacity(known.len());
    let mut last: Option<(usize, f64)> = None;
    for (i, k) in known.iter().enumerate() {
        let v = match (k, last, first) {
            (Some(v), _, _) => *v,
            (None, Some((j, v)), _) => v + (i - j) as f64 * STEP_SECONDS,
            (None, None, Some(f)) => known[f].unwrap_or(0.0) - (f - i) as f64 * STEP_SECONDS,
            (None, None, None) => i as f64 * STEP_SECONDS,
        };
        if k.is_some() {
            last = Some((i, v));
        }
        out.push(v);
    }
    out
}

fn roadgraph_from_example(keys: &Keys) -> Result<RoadgraphSamples> {
    let kind = keys.ints_any("roadgraph_samples/type")?;
    let p = kind.len();
    let id = keys.ints("roadgraph_samples/id", p)?;
    let valid = keys.ints("roadgraph_samples/valid", p)?;
    let xyz = keys.floats("roadgraph_samples/xyz", 3 * p)?;
    let dir = keys.floats("roadgraph_samples/dir", 3 * p)?;
    let triples = |v: &[f32]| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok(RoadgraphSamples {
        xyz: triples(xyz),
        dir: triples(dir),
        kind: kind.to_vec(),
        id: id.to_vec(),
        valid: valid.iter().map(|&v| v != 0).collect(),
    })
}

/// The map feature kind of a Waymax map element type id.
pub fn kind_from_element_type(t: i64) -> Option<FeatureKind> {
    Some(match t {
        0..=3 => FeatureKind::Lane(Lane {
            lane_type: t as i32,
            speed_limit_mph: None,
            interpolating: false,
            entry_lanes: None,
            exit_lanes: None,
            left_neighbors: Vec::new(),
            right_neighbors: Vec::new(),
            left_boundaries: Vec::new(),
            right_boundaries: Vec::new(),
        }),
        5..=13 => FeatureKind::RoadLine {
            line_type: (t - 5) as i32,
        },
        14..=16 => FeatureKind::RoadEdge {
            edge_type: (t - 14) as i32,
        },
        17 => FeatureKind::StopSign { lanes: Vec::new() },
        18 => FeatureKind::Crosswalk,
        19 => FeatureKind::SpeedBump,
        20 => FeatureKind::Driveway,
        _ => return None,
    })
}

/// Rebuilds map features from valid samples: each contiguous run of one id (and one
/// type) is a feature, its samples the points.
pub fn features_from_samples(
    s: &RoadgraphSamples,
    loc: &RecordLocation,
) -> Result<Vec<MapFeature>> {
    let mut out: Vec<MapFeature> = Vec::new();
    let mut run: Option<(i64, i64)> = None;
    for i in 0..s.kind.len() {
        if !s.valid[i] {
            run = None;
            continue;
        }
        let key = (s.id[i], s.kind[i]);
        let p = s.xyz[i];
        let p = [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])];
        match (run, out.last_mut()) {
            (Some(r), Some(f)) if r == key => f.points.push(p),
            _ => {
                let kind = kind_from_element_type(key.1).ok_or_else(|| {
                    invalid(
                        loc,
                        "roadgraph_samples/type",
                        format!("sample {i} has unknown map element type {}", key.1),
                    )
                })?;
                out.push(MapFeature {
                    id: key.0,
                    kind,
                    points: vec![p],
                });
                run = Some(key);
            }
        }
    }
    Ok(out)
}

fn signals_from_example(keys: &Keys, t: usize) -> Result<Signals> {
    let mut b = SignalBuilder::new(t);
    if !keys.has("traffic_light_state/current/state") {
        return Ok(b.signals);
    }
    let mut step0 = 0;
    for (group, steps) in TIME_GROUPS {
        let len = steps * EXAMPLE_SIGNAL_SLOTS;
        let key = |name: &str| format!("traffic_light_state/{group}/{name}");
        let state = keys.ints(&key("state"), len)?;
        let valid = keys.ints(&key("valid"), len)?;
        let id = keys.ints(&key("id"), len)?;
        let (x, y, z) = (
            keys.floats(&key("x"), len)?,
            keys.floats(&key("y"), len)?,
            keys.floats(&key("z"), len)?,
        );
        for s in 0..steps {
            for j in 0..EXAMPLE_SIGNAL_SLOTS {
                let i = s * EXAMPLE_SIGNAL_SLOTS + j;
                if valid[i] == 0 {
                    continue;
                }
                let stop = [f64::from(x[i]), f64::from(y[i]), f64::from(z[i])];
                let st =
                    i32::try_from(state[i]).map_or(SignalState::Unknown, SignalState::from_i32);
                b.observe(step0 + s, id[i], st, stop);
            }
        }
        step0 += steps;
    }
    Ok(b.signals)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loc() -> RecordLocation {
        RecordLocation::memory(0)
    }

    #[test]
    fn detects_kinds_and_rejects_junk() {
        let s = proto::Scenario {
            scenario_id: Some("x".into()),
            ..Default::default()
        };
        assert_eq!(detect_payload(&s.encode_to_vec()), Ok(Payload::Scenario));
        let mut feature = HashMap::new();
        feature.insert("k".to_string(), proto::Feature::default());
        let e = proto::Example {
            features: Some(proto::Features { feature }),
        };
        assert_eq!(detect_payload(&e.encode_to_vec()), Ok(Payload::TfExample));
        assert!(detect_payload(b"").is_err());
        assert!(detect_payload(b"hello, this is not a protobuf").is_err());
        let err = decode_record(b"\xff\xff\xff", &loc(), PayloadChoice::Auto).unwrap_err();
        assert!(matches!(err, WomdError::UnknownPayload { .. }), "{err}");
    }

    #[test]
    fn timestamps_fill_gaps_from_neighbours() {
        let got = fill_timestamps(&[None, Some(1_000_000), None, Some(1_200_000), None]);
        let want = [0.9, 1.0, 1.1, 1.2, 1.3];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(fill_timestamps(&[None, None]), vec![0.0, 0.1]);
    }

    #[test]
    fn samples_group_into_contiguous_runs_with_waymax_kinds() {
        let s = RoadgraphSamples {
            xyz: vec![[0.0; 3], [1.0, 0.0, 0.0], [5.0; 3], [6.0; 3], [9.0; 3]],
            dir: vec![[0.0; 3]; 5],
            kind: vec![2, 2, 15, 17, -1],
            id: vec![7, 7, 8, 9, -1],
            valid: vec![true, true, true, true, false],
        };
        let f = features_from_samples(&s, &loc()).unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!(f[0].id, 7);
        assert_eq!(f[0].points, vec![[0.0; 3], [1.0, 0.0, 0.0]]);
        assert!(
            matches!(&f[0].kind, FeatureKind::Lane(l) if l.lane_type == 2 && l.entry_lanes.is_none())
        );
        assert_eq!(f[1].kind, FeatureKind::RoadEdge { edge_type: 1 });
        assert_eq!(f[2].kind, FeatureKind::StopSign { lanes: vec![] });
        let mut bad = s.clone();
        bad.kind[2] = 4;
        assert!(features_from_samples(&bad, &loc()).is_err());
    }

    #[test]
    fn signals_match_lanes_across_steps() {
        let mut b = SignalBuilder::new(3);
        b.observe(0, 50, SignalState::Go, [1.0; 3]);
        b.observe(1, 60, SignalState::Stop, [2.0; 3]);
        b.observe(1, 50, SignalState::Caution, [1.0; 3]);
        let s = b.signals;
        assert_eq!(s.lane_ids, vec![50, 60]);
        assert_eq!(s.valid, vec![true, true, false, false, true, false]);
        assert_eq!(s.state[1], SignalState::Caution);
        assert_eq!(s.state[4], SignalState::Stop);
        assert_eq!(s.max_valid_per_step(), 2);
    }
}
