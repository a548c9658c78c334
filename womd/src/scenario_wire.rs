//! The default `Scenario` decoder: a schema-specific protobuf wire walker that writes
//! straight into the columnar [`Scenario`], with no message tree in between.
//!
//! Two passes over the top level only: the first reads the scalars (timestamps, id,
//! indices, objects of interest) and counts tracks, steps of signals and map
//! features, so every column is reserved once; the second decodes each track, signal
//! step, map feature and prediction in place. The nested bytes — nearly all of the
//! payload — are walked once.
//!
//! It accepts exactly what the prost messages in [`crate::proto`] accept and gives the
//! same value as `prost decode` + [`crate::decode::scenario_from_proto`] (tested on the
//! real record, on shuffled and padded encodings, and on mutated bytes): any field
//! order, unknown fields of every wire type skipped (groups too), packed and unpacked
//! repeated scalars, last-one-wins for singular scalars, merging for the singular
//! messages (`stop_point`, `position`) and for a repeated `feature_data` variant,
//! appending for repeated fields. Malformed bytes fail with a [`WireError`] naming the
//! field path; wire errors take precedence over the semantic checks (state counts,
//! missing ids, index ranges), which are reported in the order the prost path reports
//! them.

use crate::decode::{index_in, invalid, SignalBuilder, STEP_SECONDS};
use crate::error::{Result, WomdError};
use crate::scenario::*;
use crate::tfrecord::RecordLocation;
use crate::wire::{Reader, WireError, WireProblem, WireResult, RECURSION_LIMIT};

/// `(field number, name, expected wire type)` of each message, for errors about a
/// known field with the wrong wire type. Repeated scalars also accept length-delimited.
type Known = [(u32, &'static str, &'static str)];

const SCENARIO: &Known = &[
    (1, "timestamps_seconds", "fixed64 or packed"),
    (2, "tracks", "length-delimited"),
    (4, "objects_of_interest", "varint or packed"),
    (5, "scenario_id", "length-delimited"),
    (6, "sdc_track_index", "varint"),
    (7, "dynamic_map_states", "length-delimited"),
    (8, "map_features", "length-delimited"),
    (10, "current_time_index", "varint"),
    (11, "tracks_to_predict", "length-delimited"),
];
const TRACK: &Known = &[
    (1, "id", "varint"),
    (2, "object_type", "varint"),
    (3, "states", "length-delimited"),
];
const OBJECT_STATE: &Known = &[
    (2, "center_x", "fixed64"),
    (3, "center_y", "fixed64"),
    (4, "center_z", "fixed64"),
    (5, "length", "fixed32"),
    (6, "width", "fixed32"),
    (7, "height", "fixed32"),
    (8, "heading", "fixed32"),
    (9, "velocity_x", "fixed32"),
    (10, "velocity_y", "fixed32"),
    (11, "valid", "varint"),
];
const REQUIRED_PREDICTION: &Known = &[(1, "track_index", "varint"), (2, "difficulty", "varint")];
const DYNAMIC_MAP_STATE: &Known = &[(1, "lane_states", "length-delimited")];
const LANE_STATE: &Known = &[
    (1, "lane", "varint"),
    (2, "state", "varint"),
    (3, "stop_point", "length-delimited"),
];
const MAP_POINT: &Known = &[
    (1, "x", "fixed64"),
    (2, "y", "fixed64"),
    (3, "z", "fixed64"),
];
const MAP_FEATURE: &Known = &[
    (1, "id", "varint"),
    (3, "lane", "length-delimited"),
    (4, "road_line", "length-delimited"),
    (5, "road_edge", "length-delimited"),
    (7, "stop_sign", "length-delimited"),
    (8, "crosswalk", "length-delimited"),
    (9, "speed_bump", "length-delimited"),
    (10, "driveway", "length-delimited"),
];
const LANE: &Known = &[
    (1, "speed_limit_mph", "fixed64"),
    (2, "type", "varint"),
    (3, "interpolating", "varint"),
    (8, "polyline", "length-delimited"),
    (9, "entry_lanes", "varint or packed"),
    (10, "exit_lanes", "varint or packed"),
    (11, "left_neighbors", "length-delimited"),
    (12, "right_neighbors", "length-delimited"),
    (13, "left_boundaries", "length-delimited"),
    (14, "right_boundaries", "length-delimited"),
];
const BOUNDARY: &Known = &[
    (1, "lane_start_index", "varint"),
    (2, "lane_end_index", "varint"),
    (3, "boundary_feature_id", "varint"),
    (4, "boundary_type", "varint"),
];
const NEIGHBOR: &Known = &[
    (1, "feature_id", "varint"),
    (2, "self_start_index", "varint"),
    (3, "self_end_index", "varint"),
    (4, "neighbor_start_index", "varint"),
    (5, "neighbor_end_index", "varint"),
    (6, "boundaries", "length-delimited"),
];
const LINE: &Known = &[(1, "type", "varint"), (2, "polyline", "length-delimited")];
const STOP_SIGN: &Known = &[
    (1, "lane", "varint or packed"),
    (2, "position", "length-delimited"),
];
const POLYGON: &Known = &[(1, "polygon", "length-delimited")];

/// Canonical `MapPoint` body: three keyed doubles.
const POINT_LEN: usize = 27;

/// Bytes of one canonically encoded `MapPoint` field (key, length, three keyed doubles):
/// used only to size point vectors.
const POINT_FIELD_BYTES: usize = 29;

/// Decodes a `Scenario` proto payload into the columnar [`Scenario`].
pub fn decode_scenario_wire(bytes: &[u8], loc: &RecordLocation) -> Result<Scenario> {
    decode(bytes, loc).map_err(|e| match e {
        Failure::Wire(source) => WomdError::Protobuf {
            path: loc.path.clone(),
            record: loc.index,
            offset: loc.offset,
            kind: "Scenario",
            source: source.into(),
        },
        Failure::Invalid(e) => e,
    })
}

enum Failure {
    Wire(WireError),
    Invalid(WomdError),
}

impl From<WireError> for Failure {
    fn from(e: WireError) -> Self {
        Self::Wire(e)
    }
}

/// What the first top-level pass finds.
#[derive(Default)]
struct TopLevel<'a> {
    timestamps: Vec<f64>,
    objects_of_interest: Vec<i64>,
    id: Option<String>,
    sdc_track_index: Option<i32>,
    current_time_index: Option<i32>,
    tracks: usize,
    first_track: Option<Reader<'a>>,
    dynamic_map_states: usize,
    map_features: usize,
    tracks_to_predict: usize,
}

#[inline(always)]
fn i32_of(v: u64) -> i32 {
    v as i32
}

fn scan_top_level(bytes: &[u8]) -> WireResult<TopLevel<'_>> {
    let mut top = TopLevel::default();
    let mut r = Reader::new(bytes);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x09 => top
                .timestamps
                .push(r.f64().map_err(|e| e.in_field("timestamps_seconds"))?),
            0x0a => packed_f64(&mut r, &mut top.timestamps)
                .map_err(|e| e.in_field("timestamps_seconds"))?,
            0x12 => {
                let t = r
                    .sub()
                    .map_err(|e| e.at_index(top.tracks).in_field("tracks"))?;
                top.first_track.get_or_insert(t);
                top.tracks += 1;
            }
            0x20 => {
                let v = r.varint().map_err(|e| e.in_field("objects_of_interest"))?;
                top.objects_of_interest.push(i64::from(i32_of(v)));
            }
            0x22 => {
                let ooi = &mut top.objects_of_interest;
                packed_varints(&mut r, |v| ooi.push(i64::from(i32_of(v))))
                    .map_err(|e| e.in_field("objects_of_interest"))?
            }
            0x2a => {
                let b = r.bytes().map_err(|e| e.in_field("scenario_id"))?;
                let s = std::str::from_utf8(b).map_err(|_| {
                    WireError::new(WireProblem::NotUtf8, at).in_field("scenario_id")
                })?;
                top.id = Some(s.to_owned());
            }
            0x30 => {
                let v = r.varint().map_err(|e| e.in_field("sdc_track_index"))?;
                top.sdc_track_index = Some(i32_of(v));
            }
            0x50 => {
                let v = r.varint().map_err(|e| e.in_field("current_time_index"))?;
                top.current_time_index = Some(i32_of(v));
            }
            0x3a => {
                r.sub().map_err(|e| {
                    e.at_index(top.dynamic_map_states)
                        .in_field("dynamic_map_states")
                })?;
                top.dynamic_map_states += 1;
            }
            0x42 => {
                r.sub()
                    .map_err(|e| e.at_index(top.map_features).in_field("map_features"))?;
                top.map_features += 1;
            }
            0x5a => {
                r.sub().map_err(|e| {
                    e.at_index(top.tracks_to_predict)
                        .in_field("tracks_to_predict")
                })?;
                top.tracks_to_predict += 1;
            }
            k => r.other_field(k, at, SCENARIO, RECURSION_LIMIT)?,
        }
    }
    Ok(top)
}

/// Number of `states` of a track (field 3 occurrences), for the step count of a
/// scenario without timestamps.
fn count_states(mut r: Reader, budget: u32) -> WireResult<usize> {
    let mut n = 0;
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 | 0x10 => drop(r.varint()?),
            0x1a => {
                r.sub()?;
                n += 1;
            }
            k => r.other_field(k, at, TRACK, budget)?,
        }
    }
    Ok(n)
}

fn packed_f64(r: &mut Reader, out: &mut Vec<f64>) -> WireResult<()> {
    let at = r.offset();
    let b = r.bytes()?;
    if b.len() % 8 != 0 {
        return Err(WireError::new(
            WireProblem::PackedLength {
                len: b.len(),
                width: 8,
            },
            at,
        ));
    }
    out.extend(
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))),
    );
    Ok(())
}

fn packed_varints(r: &mut Reader, mut f: impl FnMut(u64)) -> WireResult<()> {
    let mut p = r.sub()?;
    while !p.at_end() {
        f(p.varint()?);
    }
    Ok(())
}

/// Deferred semantic errors, first of each group, reported in the prost path's order
/// once the whole payload has parsed.
#[derive(Default)]
struct Deferred {
    tracks: Option<WomdError>,
    predictions: Option<WomdError>,
    signals: Option<WomdError>,
    features: Option<WomdError>,
}

fn note(slot: &mut Option<WomdError>, e: impl FnOnce() -> WomdError) {
    if slot.is_none() {
        *slot = Some(e());
    }
}

fn decode(bytes: &[u8], loc: &RecordLocation) -> std::result::Result<Scenario, Failure> {
    let top = scan_top_level(bytes)?;
    let a = top.tracks;
    let t = match (top.timestamps.len(), top.first_track) {
        (0, Some(tr)) => {
            count_states(tr, RECURSION_LIMIT - 1).map_err(|e| e.at_index(0).in_field("tracks"))?
        }
        (n, _) => n,
    };
    let mut deferred = Deferred::default();
    // Each state takes at least 2 bytes: a count the payload cannot back is an error
    // for sure, so no columns are reserved for it (a hostile count reserves nothing).
    let states = a.checked_mul(t).filter(|&n| n <= bytes.len() / 2);
    let mut objects = Objects::zeroed(a, t, states.unwrap_or(0));
    let mut signals = SignalBuilder::new(t);
    if top.dynamic_map_states > t {
        let n = top.dynamic_map_states;
        note(&mut deferred.signals, || {
            invalid(
                loc,
                "dynamic_map_states",
                format!("{n} steps, more than the {t} timestamps"),
            )
        });
    }
    let mut map_features = Vec::with_capacity(top.map_features);
    let mut tracks_to_predict = Vec::with_capacity(top.tracks_to_predict);

    let budget = RECURSION_LIMIT - 1;
    let (mut i_track, mut i_step, mut i_pred) = (0, 0, 0);
    let mut r = Reader::new(bytes);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x12 => {
                let tr = r.sub()?;
                track(tr, i_track, t, budget, &mut objects, &mut deferred, loc)
                    .map_err(|e| e.at_index(i_track).in_field("tracks"))?;
                i_track += 1;
            }
            0x3a => {
                let d = r.sub()?;
                dynamic_map_state(d, i_step, budget, &mut signals, &mut deferred, loc)
                    .map_err(|e| e.at_index(i_step).in_field("dynamic_map_states"))?;
                i_step += 1;
            }
            0x42 => {
                let f = r.sub()?;
                let i = map_features.len();
                let feature =
                    map_feature(f, budget).map_err(|e| e.at_index(i).in_field("map_features"))?;
                match feature.finish(i, loc) {
                    Ok(f) => map_features.push(f),
                    Err(e) => note(&mut deferred.features, || e),
                }
            }
            0x5a => {
                let p = r.sub()?;
                let (index, difficulty) = required_prediction(p, budget)
                    .map_err(|e| e.at_index(i_pred).in_field("tracks_to_predict"))?;
                let field = || format!("tracks_to_predict[{i_pred}].track_index");
                match index_in(loc, &field(), index, a) {
                    Ok(track_index) => tracks_to_predict.push(RequiredPrediction {
                        track_index,
                        difficulty,
                    }),
                    Err(e) => note(&mut deferred.predictions, || e),
                }
                i_pred += 1;
            }
            // Everything else was checked by the first pass.
            k => match k & 7 {
                0 => drop(r.varint()?),
                1 => drop(r.take(8)?),
                2 => drop(r.bytes()?),
                5 => drop(r.take(4)?),
                _ => r.other_field(k, at, SCENARIO, RECURSION_LIMIT)?,
            },
        }
    }

    if let Some(e) = deferred.tracks {
        return Err(Failure::Invalid(e));
    }
    let sdc_index = if a == 0 {
        0
    } else {
        index_in(loc, "sdc_track_index", top.sdc_track_index, a).map_err(Failure::Invalid)?
    };
    let current_time_index = match top.current_time_index {
        None if t == 0 => 0,
        v => index_in(loc, "current_time_index", v, t).map_err(Failure::Invalid)?,
    };
    if let Some(e) = deferred
        .predictions
        .or(deferred.signals)
        .or(deferred.features)
    {
        return Err(Failure::Invalid(e));
    }
    let timestamps_seconds = if top.timestamps.is_empty() {
        (0..t).map(|i| i as f64 * STEP_SECONDS).collect()
    } else {
        top.timestamps
    };
    Ok(Scenario {
        id: top.id.unwrap_or_default(),
        payload: Payload::Scenario,
        timestamps_seconds,
        current_time_index,
        sdc_index,
        objects,
        tracks_to_predict,
        objects_of_interest: top.objects_of_interest,
        map_features,
        roadgraph_samples: None,
        signals: signals.signals,
    })
}

impl Objects {
    /// Columns of `n` zeroed entries (`n` is `a * t`, or 0 when the payload cannot back them).
    fn zeroed(a: usize, t: usize, n: usize) -> Self {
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

    /// The `t` entries of object `i` in every column (empty when not reserved).
    fn rows(&mut self, i: usize, t: usize) -> Rows<'_> {
        let r = i.saturating_mul(t)..(i + 1).saturating_mul(t);
        let r = if r.end <= self.x.len() { r } else { 0..0 };
        Rows {
            x: &mut self.x[r.clone()],
            y: &mut self.y[r.clone()],
            z: &mut self.z[r.clone()],
            yaw: &mut self.yaw[r.clone()],
            length: &mut self.length[r.clone()],
            width: &mut self.width[r.clone()],
            height: &mut self.height[r.clone()],
            vel_x: &mut self.vel_x[r.clone()],
            vel_y: &mut self.vel_y[r.clone()],
            valid: &mut self.valid[r],
        }
    }
}

/// One object's slice of every per-step column.
struct Rows<'c> {
    x: &'c mut [f64],
    y: &'c mut [f64],
    z: &'c mut [f64],
    yaw: &'c mut [f32],
    length: &'c mut [f32],
    width: &'c mut [f32],
    height: &'c mut [f32],
    vel_x: &'c mut [f32],
    vel_y: &'c mut [f32],
    valid: &'c mut [bool],
}

impl Rows<'_> {
    /// Writes step `s` (ignored past the end: that track's state count is an error).
    #[inline(always)]
    fn put(&mut self, s: usize, st: State) {
        if s < self.x.len() {
            self.x[s] = st.x;
            self.y[s] = st.y;
            self.z[s] = st.z;
            self.yaw[s] = wrap_angle_f32(st.heading);
            self.length[s] = st.length;
            self.width[s] = st.width;
            self.height[s] = st.height;
            self.vel_x[s] = st.vx;
            self.vel_y[s] = st.vy;
            self.valid[s] = st.valid;
        }
    }
}

/// One decoded `ObjectState`; absent fields are 0 / false, as in the prost path.
#[derive(Default)]
struct State {
    x: f64,
    y: f64,
    z: f64,
    length: f32,
    width: f32,
    height: f32,
    heading: f32,
    vx: f32,
    vy: f32,
    valid: bool,
}

fn track(
    mut r: Reader,
    i: usize,
    t: usize,
    budget: u32,
    o: &mut Objects,
    deferred: &mut Deferred,
    loc: &RecordLocation,
) -> WireResult<()> {
    let (mut id, mut object_type) = (None, 0);
    let mut n = 0usize;
    let mut rows = o.rows(i, t);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => id = Some(i32_of(r.varint().map_err(|e| e.in_field("id"))?)),
            0x10 => object_type = i32_of(r.varint().map_err(|e| e.in_field("object_type"))?),
            // States come in runs; the run is read here without going back to the match.
            0x1a => loop {
                let st = object_state(&mut r, budget - 1)
                    .map_err(|e| e.at_index(n).in_field("states"))?;
                rows.put(n, st);
                n += 1;
                if !r.take_key_byte(0x1a) {
                    break;
                }
            },
            k => r.other_field(k, at, TRACK, budget)?,
        }
    }
    if n != t {
        note(&mut deferred.tracks, || {
            invalid(
                loc,
                format!("tracks[{i}].states"),
                format!("{n} states, expected {t} (one per timestamp)"),
            )
        });
    }
    if id.is_none() {
        note(&mut deferred.tracks, || {
            invalid(loc, format!("tracks[{i}].id"), "missing")
        });
    }
    o.id.push(i64::from(id.unwrap_or(0)));
    o.object_type.push(ObjectType::from_i32(object_type));
    Ok(())
}

/// Canonical encoding of an `ObjectState` with every field present: keys at these
/// offsets, 59 bytes in all. Checked byte for byte before the unrolled read.
const STATE_LEN: usize = 59;
const STATE_KEYS: [(usize, u8); 10] = [
    (0, 0x11),
    (9, 0x19),
    (18, 0x21),
    (27, 0x2d),
    (32, 0x35),
    (37, 0x3d),
    (42, 0x45),
    (47, 0x4d),
    (52, 0x55),
    (57, 0x58),
];

/// The common shape of a state at a step where the object is not valid: only
/// `center_z` and `valid`, 11 bytes.
const INVALID_STATE_LEN: usize = 11;

#[inline(always)]
fn f64_at(b: &[u8], i: usize) -> f64 {
    f64::from_le_bytes(b[i..i + 8].try_into().unwrap_or([0; 8]))
}

#[inline(always)]
fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes(b[i..i + 4].try_into().unwrap_or([0; 4]))
}

/// One `ObjectState`. The two shapes real records use are read unrolled after a
/// byte-for-byte check of their keys; anything else takes the general loop.
#[inline(always)]
fn object_state(outer: &mut Reader, budget: u32) -> WireResult<State> {
    if let Some(b) = outer.peek_short(STATE_LEN as u8) {
        if STATE_KEYS.iter().all(|&(i, k)| b[i] == k) && b[58] < 0x80 {
            outer.consume_short(STATE_LEN as u8);
            return Ok(State {
                x: f64_at(b, 1),
                y: f64_at(b, 10),
                z: f64_at(b, 19),
                length: f32_at(b, 28),
                width: f32_at(b, 33),
                height: f32_at(b, 38),
                heading: f32_at(b, 43),
                vx: f32_at(b, 48),
                vy: f32_at(b, 53),
                valid: b[58] != 0,
            });
        }
    }
    if let Some(b) = outer.peek_short(INVALID_STATE_LEN as u8) {
        if b[0] == 0x21 && b[9] == 0x58 && b[10] < 0x80 {
            outer.consume_short(INVALID_STATE_LEN as u8);
            return Ok(State {
                z: f64_at(b, 1),
                valid: b[10] != 0,
                ..State::default()
            });
        }
    }
    let mut r = outer.sub()?;
    let mut s = State::default();
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x11 => s.x = r.f64().map_err(|e| e.in_field("center_x"))?,
            0x19 => s.y = r.f64().map_err(|e| e.in_field("center_y"))?,
            0x21 => s.z = r.f64().map_err(|e| e.in_field("center_z"))?,
            0x2d => s.length = r.f32().map_err(|e| e.in_field("length"))?,
            0x35 => s.width = r.f32().map_err(|e| e.in_field("width"))?,
            0x3d => s.height = r.f32().map_err(|e| e.in_field("height"))?,
            0x45 => s.heading = r.f32().map_err(|e| e.in_field("heading"))?,
            0x4d => s.vx = r.f32().map_err(|e| e.in_field("velocity_x"))?,
            0x55 => s.vy = r.f32().map_err(|e| e.in_field("velocity_y"))?,
            0x58 => s.valid = r.varint().map_err(|e| e.in_field("valid"))? != 0,
            k => r.other_field(k, at, OBJECT_STATE, budget)?,
        }
    }
    Ok(s)
}

fn required_prediction(mut r: Reader, budget: u32) -> WireResult<(Option<i32>, i32)> {
    let (mut index, mut difficulty) = (None, 0);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => index = Some(i32_of(r.varint().map_err(|e| e.in_field("track_index"))?)),
            0x10 => difficulty = i32_of(r.varint().map_err(|e| e.in_field("difficulty"))?),
            k => r.other_field(k, at, REQUIRED_PREDICTION, budget)?,
        }
    }
    Ok((index, difficulty))
}

fn dynamic_map_state(
    mut r: Reader,
    step: usize,
    budget: u32,
    signals: &mut SignalBuilder,
    deferred: &mut Deferred,
    loc: &RecordLocation,
) -> WireResult<()> {
    let mut j = 0;
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x0a => {
                let ls = r.sub()?;
                let (lane, state, stop) = lane_state(ls, budget - 1)
                    .map_err(|e| e.at_index(j).in_field("lane_states"))?;
                match lane {
                    Some(lane) if step < signals.num_steps => {
                        signals.observe(step, lane, SignalState::from_i32(state), stop)
                    }
                    Some(_) => {}
                    None => note(&mut deferred.signals, || {
                        invalid(
                            loc,
                            format!("dynamic_map_states[{step}].lane_states[{j}].lane"),
                            "missing",
                        )
                    }),
                }
                j += 1;
            }
            k => r.other_field(k, at, DYNAMIC_MAP_STATE, budget)?,
        }
    }
    Ok(())
}

fn lane_state(mut r: Reader, budget: u32) -> WireResult<(Option<i64>, i32, [f64; 3])> {
    let (mut lane, mut state, mut stop) = (None, 0, [0.0; 3]);
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => lane = Some(r.varint().map_err(|e| e.in_field("lane"))? as i64),
            0x10 => state = i32_of(r.varint().map_err(|e| e.in_field("state"))?),
            0x1a => {
                let p = r.sub().map_err(|e| e.in_field("stop_point"))?;
                merge_point(p, budget - 1, &mut stop).map_err(|e| e.in_field("stop_point"))?
            }
            k => r.other_field(k, at, LANE_STATE, budget)?,
        }
    }
    Ok((lane, state, stop))
}

/// Merges a `MapPoint` into `p`: coordinates it holds replace those in `p`.
#[inline(always)]
fn merge_point(mut r: Reader, budget: u32, p: &mut [f64; 3]) -> WireResult<()> {
    let b = r.remaining();
    if b.len() == POINT_LEN && b[0] == 0x09 && b[9] == 0x11 && b[18] == 0x19 {
        *p = [f64_at(b, 1), f64_at(b, 10), f64_at(b, 19)];
        return Ok(());
    }
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x09 => p[0] = r.f64().map_err(|e| e.in_field("x"))?,
            0x11 => p[1] = r.f64().map_err(|e| e.in_field("y"))?,
            0x19 => p[2] = r.f64().map_err(|e| e.in_field("z"))?,
            k => r.other_field(k, at, MAP_POINT, budget)?,
        }
    }
    Ok(())
}

/// One element of a repeated `MapPoint` field, appended to `points`.
#[inline(always)]
fn push_point(
    r: &mut Reader,
    budget: u32,
    points: &mut Vec<[f64; 3]>,
    name: &'static str,
) -> WireResult<()> {
    if let Some(b) = r.peek_short(POINT_LEN as u8) {
        if b[0] == 0x09 && b[9] == 0x11 && b[18] == 0x19 {
            points.push([f64_at(b, 1), f64_at(b, 10), f64_at(b, 19)]);
            r.consume_short(POINT_LEN as u8);
            return Ok(());
        }
    }
    let n = points.len();
    let p = r.sub().map_err(|e| e.at_index(n).in_field(name))?;
    let mut v = [0.0; 3];
    merge_point(p, budget, &mut v).map_err(|e| e.at_index(n).in_field(name))?;
    points.push(v);
    Ok(())
}

/// A run of `MapPoint` fields with the one-byte key `key`, the first key already read.
#[inline(always)]
fn push_points(
    r: &mut Reader,
    key: u8,
    budget: u32,
    points: &mut Vec<[f64; 3]>,
    name: &'static str,
) -> WireResult<()> {
    loop {
        push_point(r, budget, points, name)?;
        if !r.take_key_byte(key) {
            return Ok(());
        }
    }
}

/// The `feature_data` oneof as it is being merged.
enum Data {
    None,
    Lane(Lane),
    RoadLine(i32),
    RoadEdge(i32),
    StopSign(Vec<i64>),
    Crosswalk,
    SpeedBump,
    Driveway,
}

/// A decoded `MapFeature`, before its semantic checks.
struct FeatureParts {
    id: Option<i64>,
    data: Data,
    points: Vec<[f64; 3]>,
    /// For a stop sign: whether `position` was present (its point).
    position: Option<[f64; 3]>,
}

impl FeatureParts {
    fn finish(self, i: usize, loc: &RecordLocation) -> Result<MapFeature> {
        let id = self
            .id
            .ok_or_else(|| invalid(loc, format!("map_features[{i}].id"), "missing"))?;
        let mut points = self.points;
        let kind = match self.data {
            Data::None => {
                return Err(invalid(
                    loc,
                    format!("map_features[{i}]"),
                    "no feature data (lane, road_line, ...)",
                ))
            }
            Data::Lane(l) => FeatureKind::Lane(l),
            Data::RoadLine(line_type) => FeatureKind::RoadLine { line_type },
            Data::RoadEdge(edge_type) => FeatureKind::RoadEdge { edge_type },
            Data::StopSign(lanes) => {
                points = self.position.into_iter().collect();
                FeatureKind::StopSign { lanes }
            }
            Data::Crosswalk => FeatureKind::Crosswalk,
            Data::SpeedBump => FeatureKind::SpeedBump,
            Data::Driveway => FeatureKind::Driveway,
        };
        Ok(MapFeature { id, kind, points })
    }
}

fn new_lane() -> Lane {
    Lane {
        lane_type: 0,
        speed_limit_mph: None,
        interpolating: false,
        entry_lanes: Some(Vec::new()),
        exit_lanes: Some(Vec::new()),
        left_neighbors: Vec::new(),
        right_neighbors: Vec::new(),
        left_boundaries: Vec::new(),
        right_boundaries: Vec::new(),
    }
}

fn map_feature(mut r: Reader, budget: u32) -> WireResult<FeatureParts> {
    let mut f = FeatureParts {
        id: None,
        data: Data::None,
        points: Vec::new(),
        position: None,
    };
    while !r.at_end() {
        let at = r.offset();
        let key = r.key()?;
        // A variant other than the current one starts afresh; the same one merges.
        let variant = match key {
            0x08 => {
                f.id = Some(r.varint().map_err(|e| e.in_field("id"))? as i64);
                continue;
            }
            0x1a => 3,
            0x22 => 4,
            0x2a => 5,
            0x3a => 7,
            0x42 => 8,
            0x4a => 9,
            0x52 => 10,
            k => {
                r.other_field(k, at, MAP_FEATURE, budget)?;
                continue;
            }
        };
        let name = MAP_FEATURE
            .iter()
            .find(|k| k.0 == variant)
            .map_or("feature_data", |k| k.1);
        let sub = r.sub().map_err(|e| e.in_field(name))?;
        let same = matches!(
            (&f.data, variant),
            (Data::Lane(_), 3)
                | (Data::RoadLine(_), 4)
                | (Data::RoadEdge(_), 5)
                | (Data::StopSign(_), 7)
                | (Data::Crosswalk, 8)
                | (Data::SpeedBump, 9)
                | (Data::Driveway, 10)
        );
        if !same {
            f.points = if variant == 7 {
                Vec::new()
            } else {
                Vec::with_capacity(sub.remaining().len() / POINT_FIELD_BYTES)
            };
            f.position = None;
            f.data = match variant {
                3 => Data::Lane(new_lane()),
                4 => Data::RoadLine(0),
                5 => Data::RoadEdge(0),
                7 => Data::StopSign(Vec::new()),
                8 => Data::Crosswalk,
                9 => Data::SpeedBump,
                _ => Data::Driveway,
            };
        }
        let b = budget - 1;
        let points = &mut f.points;
        match &mut f.data {
            Data::Lane(l) => lane(sub, b, l, points),
            Data::RoadLine(ty) | Data::RoadEdge(ty) => line(sub, b, ty, points),
            Data::StopSign(lanes) => stop_sign(sub, b, lanes, &mut f.position),
            _ => polygon(sub, b, points),
        }
        .map_err(|e| e.in_field(name))?;
    }
    Ok(f)
}

fn lane(mut r: Reader, budget: u32, l: &mut Lane, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x42 => push_points(&mut r, 0x42, budget - 1, points, "polyline")?,
            0x09 => l.speed_limit_mph = Some(r.f64().map_err(|e| e.in_field("speed_limit_mph"))?),
            0x10 => l.lane_type = i32_of(r.varint().map_err(|e| e.in_field("type"))?),
            0x18 => l.interpolating = r.varint().map_err(|e| e.in_field("interpolating"))? != 0,
            k @ (0x48 | 0x4a | 0x50 | 0x52) => {
                let (list, name) = if k >> 3 == 9 {
                    (l.entry_lanes.get_or_insert_with(Vec::new), "entry_lanes")
                } else {
                    (l.exit_lanes.get_or_insert_with(Vec::new), "exit_lanes")
                };
                int64s(&mut r, k, list).map_err(|e| e.in_field(name))?
            }
            0x5a => l.left_neighbors.push(neighbor_field(
                &mut r,
                budget,
                l.left_neighbors.len(),
                "left_neighbors",
            )?),
            0x62 => l.right_neighbors.push(neighbor_field(
                &mut r,
                budget,
                l.right_neighbors.len(),
                "right_neighbors",
            )?),
            0x6a => l.left_boundaries.push(boundary_field(
                &mut r,
                budget,
                l.left_boundaries.len(),
                "left_boundaries",
            )?),
            0x72 => l.right_boundaries.push(boundary_field(
                &mut r,
                budget,
                l.right_boundaries.len(),
                "right_boundaries",
            )?),
            k => r.other_field(k, at, LANE, budget)?,
        }
    }
    Ok(())
}

/// A repeated int64 field, packed or not, by the wire type of its key.
fn int64s(r: &mut Reader, key: u32, out: &mut Vec<i64>) -> WireResult<()> {
    if key & 7 == 2 {
        packed_varints(r, |v| out.push(v as i64))
    } else {
        out.push(r.varint()? as i64);
        Ok(())
    }
}

fn neighbor_field(
    r: &mut Reader,
    budget: u32,
    i: usize,
    name: &'static str,
) -> WireResult<LaneNeighbor> {
    let sub = r.sub().map_err(|e| e.at_index(i).in_field(name))?;
    neighbor(sub, budget - 1).map_err(|e| e.at_index(i).in_field(name))
}

fn boundary_field(
    r: &mut Reader,
    budget: u32,
    i: usize,
    name: &'static str,
) -> WireResult<BoundarySegment> {
    let sub = r.sub().map_err(|e| e.at_index(i).in_field(name))?;
    boundary(sub, budget - 1).map_err(|e| e.at_index(i).in_field(name))
}

fn neighbor(mut r: Reader, budget: u32) -> WireResult<LaneNeighbor> {
    let mut n = LaneNeighbor {
        feature_id: 0,
        self_start_index: 0,
        self_end_index: 0,
        neighbor_start_index: 0,
        neighbor_end_index: 0,
        boundaries: Vec::new(),
    };
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => n.feature_id = r.varint().map_err(|e| e.in_field("feature_id"))? as i64,
            0x10 => {
                n.self_start_index = i32_of(r.varint().map_err(|e| e.in_field("self_start_index"))?)
            }
            0x18 => {
                n.self_end_index = i32_of(r.varint().map_err(|e| e.in_field("self_end_index"))?)
            }
            0x20 => {
                n.neighbor_start_index =
                    i32_of(r.varint().map_err(|e| e.in_field("neighbor_start_index"))?)
            }
            0x28 => {
                n.neighbor_end_index =
                    i32_of(r.varint().map_err(|e| e.in_field("neighbor_end_index"))?)
            }
            0x32 => n.boundaries.push(boundary_field(
                &mut r,
                budget,
                n.boundaries.len(),
                "boundaries",
            )?),
            k => r.other_field(k, at, NEIGHBOR, budget)?,
        }
    }
    Ok(n)
}

fn boundary(mut r: Reader, budget: u32) -> WireResult<BoundarySegment> {
    let mut b = BoundarySegment {
        lane_start_index: 0,
        lane_end_index: 0,
        boundary_feature_id: 0,
        boundary_type: 0,
    };
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => {
                b.lane_start_index = i32_of(r.varint().map_err(|e| e.in_field("lane_start_index"))?)
            }
            0x10 => {
                b.lane_end_index = i32_of(r.varint().map_err(|e| e.in_field("lane_end_index"))?)
            }
            0x18 => {
                b.boundary_feature_id =
                    r.varint().map_err(|e| e.in_field("boundary_feature_id"))? as i64
            }
            0x20 => b.boundary_type = i32_of(r.varint().map_err(|e| e.in_field("boundary_type"))?),
            k => r.other_field(k, at, BOUNDARY, budget)?,
        }
    }
    Ok(b)
}

/// `RoadLine` or `RoadEdge` (same shape).
fn line(mut r: Reader, budget: u32, ty: &mut i32, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x12 => push_points(&mut r, 0x12, budget - 1, points, "polyline")?,
            0x08 => *ty = i32_of(r.varint().map_err(|e| e.in_field("type"))?),
            k => r.other_field(k, at, LINE, budget)?,
        }
    }
    Ok(())
}

fn stop_sign(
    mut r: Reader,
    budget: u32,
    lanes: &mut Vec<i64>,
    position: &mut Option<[f64; 3]>,
) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            k @ (0x08 | 0x0a) => int64s(&mut r, k, lanes).map_err(|e| e.in_field("lane"))?,
            0x12 => {
                let p = r.sub().map_err(|e| e.in_field("position"))?;
                let pos = position.get_or_insert([0.0; 3]);
                merge_point(p, budget - 1, pos).map_err(|e| e.in_field("position"))?
            }
            k => r.other_field(k, at, STOP_SIGN, budget)?,
        }
    }
    Ok(())
}

/// `Crosswalk`, `SpeedBump` or `Driveway`.
fn polygon(mut r: Reader, budget: u32, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x0a => push_points(&mut r, 0x0a, budget - 1, points, "polygon")?,
            k => r.other_field(k, at, POLYGON, budget)?,
        }
    }
    Ok(())
}
