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

mod map;
mod objects;
mod signals;

use crate::decode::{index_in, invalid, SignalBuilder, STEP_SECONDS};
use crate::error::{Result, WomdError};
use crate::scenario::*;
use crate::tfrecord::RecordLocation;
use crate::wire::{Reader, WireError, WireProblem, WireResult, RECURSION_LIMIT};

use map::map_feature;
use objects::{track, TRACK};
use signals::dynamic_map_state;

/// `(field number, name, expected wire type)` of each message, for errors about a
/// known field with the wrong wire type. Repeated scalars also accept length-delimited.
pub(super) type Known = [(u32, &'static str, &'static str)];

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
const REQUIRED_PREDICTION: &Known = &[(1, "track_index", "varint"), (2, "difficulty", "varint")];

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
pub(super) fn i32_of(v: u64) -> i32 {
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

pub(super) fn packed_varints(r: &mut Reader, mut f: impl FnMut(u64)) -> WireResult<()> {
    let mut p = r.sub()?;
    while !p.at_end() {
        f(p.varint()?);
    }
    Ok(())
}

/// Deferred semantic errors, first of each group, reported in the prost path's order
/// once the whole payload has parsed.
#[derive(Default)]
pub(super) struct Deferred {
    pub(super) tracks: Option<WomdError>,
    pub(super) predictions: Option<WomdError>,
    pub(super) signals: Option<WomdError>,
    pub(super) features: Option<WomdError>,
}

pub(super) fn note(slot: &mut Option<WomdError>, e: impl FnOnce() -> WomdError) {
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
    let (mut i_track, mut i_step, mut i_feature, mut i_pred) = (0, 0, 0, 0);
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
                let i = i_feature;
                let feature =
                    map_feature(f, budget).map_err(|e| e.at_index(i).in_field("map_features"))?;
                match feature.finish(i, loc) {
                    Ok(f) => map_features.push(f),
                    Err(e) => note(&mut deferred.features, || e),
                }
                i_feature += 1;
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

/// Little-endian values at fixed offsets of a slice whose length the caller checked.
#[inline(always)]
pub(super) fn f64_at(b: &[u8], i: usize) -> f64 {
    f64::from_le_bytes(b[i..i + 8].try_into().unwrap_or([0; 8]))
}

#[inline(always)]
pub(super) fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes(b[i..i + 4].try_into().unwrap_or([0; 4]))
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
