//! The schema-specific Scenario wire decoder (the default) against the prost
//! reference path: the real record, random scenarios re-encoded with shuffled field
//! order, unknown fields of every wire type, packed/unpacked runs, earlier duplicates
//! of singular fields and split singular messages, and random or mutated bytes.

mod common;

use common::*;
use proptest::prelude::*;
use womd::decode::{decode_scenario_prost, decode_scenario_proto};
use womd::*;

fn loc() -> RecordLocation {
    RecordLocation::memory(0)
}

/// Both decoders agree: equal values, or errors of the same kind (for a semantic
/// error, the same field). Returns the common value.
fn agree(bytes: &[u8]) -> Option<Scenario> {
    let wire = decode_scenario_proto(bytes, &loc());
    let prost = decode_scenario_prost(bytes, &loc());
    match (wire, prost) {
        (Ok(w), Ok(p)) => {
            // A mutated double can be NaN, which is unequal to itself: fall back to
            // comparing the printed values (NaN prints alike).
            if w != p && format!("{w:?}") != format!("{p:?}") {
                panic!("decoders disagree on {}", first_difference(&w, &p));
            }
            Some(w)
        }
        (Err(w), Err(p)) => {
            match (&w, &p) {
                (WomdError::Protobuf { .. }, WomdError::Protobuf { .. }) => {}
                (
                    WomdError::InvalidField { field: a, .. },
                    WomdError::InvalidField { field: b, .. },
                ) => assert_eq!(a, b, "wire: {w}\nprost: {p}"),
                _ => panic!("error kinds differ\nwire: {w}\nprost: {p}"),
            }
            None
        }
        (w, p) => panic!(
            "one decoder failed\nwire: {:?}\nprost: {:?}",
            w.err().map(|e| e.to_string()),
            p.err().map(|e| e.to_string())
        ),
    }
}

/// Names the first part where two scenarios differ, with both values (short).
fn first_difference(w: &Scenario, p: &Scenario) -> String {
    let o = (&w.objects, &p.objects);
    let parts: [(&str, String, String); 9] = [
        ("id", format!("{:?}", w.id), format!("{:?}", p.id)),
        (
            "timestamps",
            format!("{:?}", w.timestamps_seconds),
            format!("{:?}", p.timestamps_seconds),
        ),
        (
            "indices",
            format!("{:?}", (w.current_time_index, w.sdc_index)),
            format!("{:?}", (p.current_time_index, p.sdc_index)),
        ),
        (
            "objects (shape, id, type)",
            format!(
                "{:?}",
                (o.0.num_objects, o.0.num_steps, &o.0.id, &o.0.object_type)
            ),
            format!(
                "{:?}",
                (o.1.num_objects, o.1.num_steps, &o.1.id, &o.1.object_type)
            ),
        ),
        (
            "objects (per step)",
            format!("{:?}", (&o.0.x, &o.0.y, &o.0.z, &o.0.yaw, &o.0.valid)),
            format!("{:?}", (&o.1.x, &o.1.y, &o.1.z, &o.1.yaw, &o.1.valid)),
        ),
        (
            "objects (sizes, velocities)",
            format!(
                "{:?}",
                (&o.0.length, &o.0.width, &o.0.height, &o.0.vel_x, &o.0.vel_y)
            ),
            format!(
                "{:?}",
                (&o.1.length, &o.1.width, &o.1.height, &o.1.vel_x, &o.1.vel_y)
            ),
        ),
        (
            "predictions, objects of interest",
            format!("{:?}", (&w.tracks_to_predict, &w.objects_of_interest)),
            format!("{:?}", (&p.tracks_to_predict, &p.objects_of_interest)),
        ),
        (
            "signals",
            format!("{:?}", w.signals),
            format!("{:?}", p.signals),
        ),
        (
            "map feature count",
            w.map_features.len().to_string(),
            p.map_features.len().to_string(),
        ),
    ];
    let short = |s: &str| s.chars().take(600).collect::<String>();
    for (name, a, b) in parts {
        if a != b {
            return format!("{name}\nwire:  {}\nprost: {}", short(&a), short(&b));
        }
    }
    for (i, (a, b)) in w.map_features.iter().zip(&p.map_features).enumerate() {
        if a != b {
            return format!(
                "map_features[{i}]\nwire:  {}\nprost: {}",
                short(&format!("{a:?}")),
                short(&format!("{b:?}"))
            );
        }
    }
    "nothing visible".into()
}

#[test]
fn real_record_decodes_equal_to_the_prost_path() {
    let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
        return;
    };
    let bytes = std::fs::read(&path).unwrap();
    let payload = first_payload(&bytes);
    let wire = decode_scenario_proto(payload, &loc()).unwrap();
    let prost = decode_scenario_prost(payload, &loc()).unwrap();
    // Field by field first, so a failure names the part that differs.
    assert_eq!(wire.id, prost.id);
    assert_eq!(wire.timestamps_seconds, prost.timestamps_seconds);
    assert_eq!(
        (wire.current_time_index, wire.sdc_index),
        (prost.current_time_index, prost.sdc_index)
    );
    assert_eq!(wire.objects, prost.objects);
    assert_eq!(wire.tracks_to_predict, prost.tracks_to_predict);
    assert_eq!(wire.objects_of_interest, prost.objects_of_interest);
    assert_eq!(wire.map_features.len(), prost.map_features.len());
    for (i, (w, p)) in wire
        .map_features
        .iter()
        .zip(&prost.map_features)
        .enumerate()
    {
        assert_eq!(w, p, "map feature {i}");
    }
    assert_eq!(wire.signals, prost.signals);
    assert_eq!(wire, prost);
    // And the same through the reader, whose default path is the wire decoder.
    let read: Vec<_> = read_scenarios(&[path], ReadOptions::default())
        .collect::<Result<_>>()
        .unwrap();
    assert_eq!(read[0].1, prost);
}

#[test]
fn errors_name_the_field_path_and_the_record() {
    // tracks[0].states[0] holds center_x with 3 of its 8 bytes.
    let b = [0x12, 0x06, 0x1a, 0x04, 0x11, 0x01, 0x02, 0x03];
    let e = decode_scenario_proto(&b, &RecordLocation::memory(4)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "<memory>: record 4 at byte 0: Scenario protobuf decode failed: \
         tracks[0].states[0].center_x: needs 8 bytes, only 3 left in the message (payload byte 5)"
    );
    // A state of track 1 whose `valid` varint is cut.
    let b = [0x12, 0x00, 0x12, 0x04, 0x1a, 0x02, 0x58, 0x80];
    let e = decode_scenario_proto(&b, &loc()).unwrap_err();
    assert!(
        e.to_string()
            .contains("tracks[1].states[0].valid: truncated varint (payload byte 7)"),
        "{e}"
    );
    // A known field with the wrong wire type, and a stray end-group key.
    let e = decode_scenario_proto(&[0x2d, 0, 0, 0, 0], &loc()).unwrap_err();
    assert!(
        e.to_string()
            .contains("scenario_id: wire type 5, expected length-delimited"),
        "{e}"
    );
    let e = decode_scenario_proto(&[0x42, 0x03, 0x1a, 0x01, 0x3c], &loc()).unwrap_err();
    assert!(
        e.to_string()
            .contains("map_features[0].lane.#7: end-group key of field 7"),
        "{e}"
    );
    // Feature 0 lacks its id (a semantic error, reported only if the bytes parse);
    // feature 1's lane holds a point cut short: the wire error wins and names index 1.
    let b = [
        0x42, 0x02, 0x22, 0x00, // map_features[0] = { road_line {} }
        0x42, 0x07, 0x1a, 0x05, 0x42, 0x03, 0x09, 0x00,
        0x00, // map_features[1].lane.polyline[0].x
    ];
    let e = decode_scenario_proto(&b, &loc()).unwrap_err();
    assert!(
        e.to_string()
            .contains("map_features[1].lane.polyline[0].x: needs 8 bytes"),
        "{e}"
    );
    assert!(agree(&b).is_none());
    for b in [
        &[0x12, 0x06, 0x1a, 0x04, 0x11, 0x01, 0x02, 0x03][..],
        &[0x2d, 0, 0, 0, 0],
        &[0x42, 0x03, 0x1a, 0x01, 0x3c],
    ] {
        assert!(agree(b).is_none());
    }
}

#[test]
fn merge_rules_match_protobuf() {
    // Two `lane` occurrences in one map feature merge (points appended, the later
    // type wins); a `road_line` in between would start afresh.
    let point = |x: f64| {
        let mut p = vec![0x09];
        p.extend_from_slice(&x.to_le_bytes());
        p
    };
    let lane = |x: f64, ty: u8| {
        let p = point(x);
        let mut l = vec![0x10, ty, 0x42, p.len() as u8];
        l.extend(p);
        l
    };
    let feature = |parts: &[(u8, Vec<u8>)]| {
        let mut f = vec![0x08, 0x05];
        for (key, body) in parts {
            f.push(*key);
            f.push(body.len() as u8);
            f.extend_from_slice(body);
        }
        let mut s = vec![0x42, f.len() as u8];
        s.extend(f);
        s
    };
    let merged = agree(&feature(&[(0x1a, lane(1.0, 1)), (0x1a, lane(2.0, 2))])).unwrap();
    let f = &merged.map_features[0];
    assert_eq!(f.points, vec![[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    assert!(matches!(&f.kind, FeatureKind::Lane(l) if l.lane_type == 2));
    let road_line = vec![0x08, 0x03];
    let reset = agree(&feature(&[
        (0x1a, lane(1.0, 1)),
        (0x22, road_line),
        (0x1a, lane(2.0, 2)),
    ]))
    .unwrap();
    assert_eq!(reset.map_features[0].points, vec![[2.0, 0.0, 0.0]]);
    // Crosswalk then speed bump: same message type, different variant, so a reset.
    let poly = point(3.0);
    let mut body = vec![0x0a, poly.len() as u8];
    body.extend(poly);
    let swapped = agree(&feature(&[(0x42, body.clone()), (0x4a, body)])).unwrap();
    assert_eq!(swapped.map_features[0].kind, FeatureKind::SpeedBump);
    assert_eq!(swapped.map_features[0].points.len(), 1);
}

#[test]
fn nesting_budget_matches_prost_at_every_level() {
    // An unknown group (field 20) nested n deep, inside the message wrapped by `wrap`.
    let groups = |n: usize| {
        let mut g = [0xa3, 0x01].repeat(n); // key of field 20, wire 3
        g.extend([0xa4, 0x01].repeat(n)); // its end key
        g
    };
    let wrap = |key: u8, body: Vec<u8>| {
        let mut out = vec![key];
        put_varint(&mut out, body.len() as u64);
        out.extend(body);
        out
    };
    // Per level: whether each depth failed on the budget (a Protobuf error).
    let mut over = [[false; 7]; 4];
    for n in 95..=101 {
        let top = groups(n);
        let in_track = wrap(0x12, groups(n));
        let in_state = wrap(0x12, wrap(0x1a, groups(n)));
        let in_boundary = wrap(0x42, wrap(0x1a, wrap(0x5a, wrap(0x32, groups(n)))));
        for (level, b) in [top, in_track, in_state, in_boundary].iter().enumerate() {
            let r = decode_scenario_proto(b, &loc());
            over[level][n - 95] = matches!(r, Err(WomdError::Protobuf { .. }));
            agree(b);
        }
    }
    // The budget is 100 at the top and one less per message level (track 99, state 98,
    // boundary segment 96): within budget the groups are skipped, one deeper fails.
    let edge = |keep: usize| (95..=101).map(|n| n > keep).collect::<Vec<_>>();
    for (level, keep) in [100, 99, 98, 96].into_iter().enumerate() {
        assert_eq!(over[level].to_vec(), edge(keep), "level {level}");
    }
}

/// A small xorshift stream: the property tests draw a seed, everything else comes from it.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }
    fn f64(&mut self) -> f64 {
        (self.below(2_000_001) as f64 - 1_000_000.0) / 997.0
    }
    fn f32(&mut self) -> f32 {
        self.f64() as f32
    }
}

/// A random scenario the writer accepts.
fn random_scenario(r: &mut Rng) -> Scenario {
    let a = r.below(4) as usize;
    let t = 1 + r.below(5) as usize;
    let n = a * t;
    let fl = |r: &mut Rng| (0..n).map(|_| r.f32()).collect::<Vec<_>>();
    let objects = Objects {
        num_objects: a,
        num_steps: t,
        id: (0..a).map(|_| r.below(1000) as i64 - 10).collect(),
        object_type: (0..a)
            .map(|_| ObjectType::from_i32(r.below(5) as i32))
            .collect(),
        x: (0..n).map(|_| r.f64()).collect(),
        y: (0..n).map(|_| r.f64()).collect(),
        z: (0..n).map(|_| r.f64()).collect(),
        yaw: (0..n).map(|_| wrap_angle_f32(r.f32())).collect(),
        length: fl(r),
        width: fl(r),
        height: fl(r),
        vel_x: fl(r),
        vel_y: fl(r),
        valid: (0..n).map(|_| r.chance(0.7)).collect(),
    };
    let points = |r: &mut Rng, k: u64| {
        (0..r.below(k))
            .map(|_| [r.f64(), r.f64(), r.f64()])
            .collect::<Vec<_>>()
    };
    let boundary = |r: &mut Rng| BoundarySegment {
        lane_start_index: r.below(9) as i32,
        lane_end_index: r.below(9) as i32 - 1,
        boundary_feature_id: r.below(300) as i64,
        boundary_type: r.below(9) as i32,
    };
    let mut map_features = Vec::new();
    for _ in 0..r.below(6) {
        let kind = match r.below(7) {
            0 => FeatureKind::Lane(Lane {
                lane_type: r.below(4) as i32,
                speed_limit_mph: r.chance(0.5).then(|| r.f64()),
                interpolating: r.chance(0.5),
                entry_lanes: Some((0..r.below(3)).map(|_| r.below(500) as i64).collect()),
                exit_lanes: Some((0..r.below(3)).map(|_| r.below(500) as i64 - 3).collect()),
                left_neighbors: (0..r.below(2))
                    .map(|_| LaneNeighbor {
                        feature_id: r.below(500) as i64,
                        self_start_index: r.below(5) as i32,
                        self_end_index: r.below(5) as i32,
                        neighbor_start_index: r.below(5) as i32,
                        neighbor_end_index: r.below(5) as i32,
                        boundaries: (0..r.below(2)).map(|_| boundary(r)).collect(),
                    })
                    .collect(),
                right_neighbors: Vec::new(),
                left_boundaries: (0..r.below(2)).map(|_| boundary(r)).collect(),
                right_boundaries: (0..r.below(2)).map(|_| boundary(r)).collect(),
            }),
            1 => FeatureKind::RoadLine {
                line_type: r.below(9) as i32,
            },
            2 => FeatureKind::RoadEdge {
                edge_type: r.below(3) as i32,
            },
            3 => FeatureKind::StopSign {
                lanes: (0..r.below(3)).map(|_| r.below(500) as i64).collect(),
            },
            4 => FeatureKind::Crosswalk,
            5 => FeatureKind::SpeedBump,
            _ => FeatureKind::Driveway,
        };
        let pts = if matches!(kind, FeatureKind::StopSign { .. }) {
            points(r, 2)
        } else {
            points(r, 5)
        };
        map_features.push(MapFeature {
            id: r.below(1000) as i64,
            kind,
            points: pts,
        });
    }
    let l = r.below(3) as usize;
    let valid: Vec<bool> = (0..l * t).map(|_| r.chance(0.6)).collect();
    let signals = Signals {
        num_steps: t,
        lane_ids: (0..l).map(|_| r.below(400) as i64).collect(),
        state: (0..l * t)
            .map(|_| SignalState::from_i32(r.below(9) as i32))
            .collect(),
        stop_point: (0..l * t).map(|_| [r.f64(), r.f64(), 0.0]).collect(),
        valid,
    };
    Scenario {
        id: format!("random-{}", r.below(1 << 20)),
        payload: Payload::Scenario,
        timestamps_seconds: (0..t).map(|i| i as f64 * 0.1 + 3.0).collect(),
        current_time_index: r.below(t as u64) as usize,
        sdc_index: r.below(a as u64) as usize,
        objects,
        tracks_to_predict: (0..r.below(3).min(a as u64))
            .map(|_| RequiredPrediction {
                track_index: r.below(a as u64) as usize,
                difficulty: r.below(3) as i32,
            })
            .collect(),
        objects_of_interest: (0..a as u64)
            .filter(|_| r.chance(0.3))
            .map(|i| i as i64)
            .collect(),
        map_features,
        roadgraph_samples: None,
        signals,
    }
}

/// Message types of the Scenario schema, for the re-encoder.
#[derive(Clone, Copy, PartialEq)]
enum Msg {
    Scenario,
    Track,
    State,
    Prediction,
    DynamicState,
    LaneState,
    Point,
    Feature,
    Lane,
    Neighbor,
    Boundary,
    Line,
    StopSign,
    Polygon,
}

/// What a field of a message holds.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// A repeated embedded message.
    Repeated(Msg),
    /// A singular embedded message (or a oneof variant): occurrences merge.
    Singular(Msg),
    /// A repeated scalar: wire type of one unpacked element.
    RepeatedScalar(u64),
    /// A singular scalar or string.
    Scalar,
    Unknown,
}

fn kind_of(m: Msg, num: u64) -> Kind {
    use Kind::*;
    use Msg as M;
    match (m, num) {
        (M::Scenario, 1) => RepeatedScalar(1),
        (M::Scenario, 2) => Repeated(M::Track),
        (M::Scenario, 4) => RepeatedScalar(0),
        (M::Scenario, 7) => Repeated(M::DynamicState),
        (M::Scenario, 8) => Repeated(M::Feature),
        (M::Scenario, 11) => Repeated(M::Prediction),
        (M::Scenario, 5 | 6 | 10) => Scalar,
        (M::Track, 3) => Repeated(M::State),
        (M::Track, 1 | 2) => Scalar,
        (M::State, 2..=11) => Scalar,
        (M::Prediction, 1 | 2) => Scalar,
        (M::DynamicState, 1) => Repeated(M::LaneState),
        (M::LaneState, 1 | 2) => Scalar,
        (M::LaneState, 3) => Singular(M::Point),
        (M::Point, 1..=3) => Scalar,
        (M::Feature, 1) => Scalar,
        (M::Feature, 3) => Singular(M::Lane),
        (M::Feature, 4 | 5) => Singular(M::Line),
        (M::Feature, 7) => Singular(M::StopSign),
        (M::Feature, 8..=10) => Singular(M::Polygon),
        (M::Lane, 1..=3) => Scalar,
        (M::Lane, 8) => Repeated(M::Point),
        (M::Lane, 9 | 10) => RepeatedScalar(0),
        (M::Lane, 11 | 12) => Repeated(M::Neighbor),
        (M::Lane, 13 | 14) => Repeated(M::Boundary),
        (M::Neighbor, 1..=5) => Scalar,
        (M::Neighbor, 6) => Repeated(M::Boundary),
        (M::Boundary, 1..=4) => Scalar,
        (M::Line, 1) => Scalar,
        (M::Line, 2) => Repeated(M::Point),
        (M::StopSign, 1) => RepeatedScalar(0),
        (M::StopSign, 2) => Singular(M::Point),
        (M::Polygon, 1) => Repeated(M::Point),
        _ => Unknown,
    }
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A varint with `extra` redundant continuation bytes (still at most 10 bytes):
/// a non-canonical form protobuf decoders must accept.
fn put_varint_padded(out: &mut Vec<u8>, v: u64, extra: usize) {
    let mut b = Vec::new();
    put_varint(&mut b, v);
    if extra > 0 && b.len() + extra <= 10 {
        let last = b.len() - 1;
        b[last] |= 0x80;
        b.extend(std::iter::repeat_n(0x80, extra - 1));
        b.push(0);
    }
    out.extend(b);
}

fn is_bool(m: Msg, num: u64) -> bool {
    matches!((m, num), (Msg::State, 11) | (Msg::Lane, 3))
}

/// A singular scalar in a random equivalent form: padded key and varints, any
/// non-zero value for a true bool.
fn noisy_scalar(r: &mut Rng, m: Msg, f: &Field) -> Vec<u8> {
    let mut out = Vec::new();
    put_varint_padded(&mut out, f.num << 3 | f.wire, r.below(3) as usize);
    match f.wire {
        0 => {
            let v = if is_bool(m, f.num) && f.varint != 0 {
                1 + r.below(1000)
            } else {
                f.varint
            };
            put_varint_padded(&mut out, v, r.below(4) as usize);
        }
        2 => {
            put_varint_padded(&mut out, f.bytes.len() as u64, r.below(3) as usize);
            out.extend_from_slice(f.bytes);
        }
        _ => out.extend_from_slice(f.bytes),
    }
    out
}

fn put_key(out: &mut Vec<u8>, num: u64, wire: u64) {
    put_varint(out, num << 3 | wire);
}

fn put_len(out: &mut Vec<u8>, num: u64, body: &[u8]) {
    put_key(out, num, 2);
    put_varint(out, body.len() as u64);
    out.extend_from_slice(body);
}

/// One field re-encoded as wire bytes (key included).
fn encode_field(f: &Field, body: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    match f.wire {
        0 => {
            put_key(&mut out, f.num, 0);
            put_varint(&mut out, f.varint);
        }
        2 => put_len(&mut out, f.num, body),
        w => {
            put_key(&mut out, f.num, w);
            out.extend_from_slice(f.bytes);
        }
    }
    out
}

/// A random unknown field of wire type `wire` (a group holds a few more unknown fields).
fn unknown_field(r: &mut Rng, m: Msg, wire: u64, depth: u32) -> Vec<u8> {
    let num = loop {
        let n = match r.below(3) {
            0 => 1 + r.below(40),
            1 => 1000 + r.below(1000),
            _ => (1 << 29) - 1 - r.below(3),
        };
        if kind_of(m, n) == Kind::Unknown {
            break n;
        }
    };
    let mut out = Vec::new();
    match wire {
        0 => {
            put_key(&mut out, num, 0);
            put_varint(&mut out, r.next() >> r.below(64));
        }
        1 => {
            put_key(&mut out, num, 1);
            out.extend_from_slice(&r.next().to_le_bytes());
        }
        2 => {
            let body: Vec<u8> = (0..r.below(12)).map(|_| r.next() as u8).collect();
            put_len(&mut out, num, &body);
        }
        5 => {
            put_key(&mut out, num, 5);
            out.extend_from_slice(&(r.next() as u32).to_le_bytes());
        }
        _ => {
            put_key(&mut out, num, 3);
            for _ in 0..r.below(3) {
                let w = [0, 1, 2, 5, 3][r.below(if depth < 3 { 5 } else { 4 }) as usize];
                // Inner fields of a group are not checked against any schema.
                out.extend(unknown_field(r, Msg::Point, w, depth + 1));
            }
            put_key(&mut out, num, 4);
        }
    }
    out
}

/// Re-encodes a message of type `m` in an equivalent form: fields interleaved at
/// random (order within one field number kept), nested messages re-encoded the same
/// way, repeated scalars in random packed/unpacked runs, earlier duplicates of
/// singular scalars, singular messages split in two occurrences, unknown fields of
/// every wire type scattered in.
fn reencode(r: &mut Rng, m: Msg, b: &[u8]) -> Vec<u8> {
    let fs = fields(b);
    // Repeated scalars are pooled per field number, then cut into runs.
    let mut pieces: Vec<(u64, Vec<u8>)> = Vec::new();
    let mut scalars: Vec<(u64, u64, Vec<Vec<u8>>)> = Vec::new();
    for f in &fs {
        match kind_of(m, f.num) {
            Kind::RepeatedScalar(w) => {
                let vals: Vec<Vec<u8>> = if f.wire == 2 {
                    let mut v = Vec::new();
                    if w == 1 {
                        v.extend(f.bytes.chunks(8).map(<[u8]>::to_vec));
                    } else {
                        let mut p = Vec::new();
                        for &byte in f.bytes {
                            p.push(byte);
                            if byte < 0x80 {
                                v.push(std::mem::take(&mut p));
                            }
                        }
                    }
                    v
                } else {
                    let mut one = Vec::new();
                    if w == 0 {
                        put_varint(&mut one, f.varint);
                    } else {
                        one.extend_from_slice(f.bytes);
                    }
                    vec![one]
                };
                match scalars.iter_mut().find(|s| s.0 == f.num) {
                    Some(s) => s.2.extend(vals),
                    None => scalars.push((f.num, w, vals)),
                }
            }
            Kind::Repeated(sub) => {
                pieces.push((f.num, encode_field(f, &reencode(r, sub, f.bytes))))
            }
            Kind::Singular(sub) => {
                let inner = fields(f.bytes);
                let cut = r.below(inner.len() as u64 + 1) as usize;
                let part = |r: &mut Rng, fs: &[Field]| {
                    let raw: Vec<u8> = fs.iter().flat_map(|g| encode_field(g, g.bytes)).collect();
                    let mut out = Vec::new();
                    put_len(&mut out, f.num, &reencode(r, sub, &raw));
                    out
                };
                if r.chance(0.5) && !inner.is_empty() {
                    // Split: both parts must stay in this order, so one piece.
                    let mut both = part(r, &inner[..cut]);
                    both.extend(part(r, &inner[cut..]));
                    pieces.push((f.num, both));
                } else {
                    pieces.push((f.num, part(r, &inner)));
                }
            }
            Kind::Scalar => {
                let mut piece = Vec::new();
                if r.chance(0.3) {
                    // An earlier occurrence with another value: the last one wins.
                    let mut dup = *f;
                    let noise: Vec<u8> = (0..f.bytes.len())
                        .map(|_| b'a' + r.below(26) as u8)
                        .collect();
                    dup.varint = r.below(1 << 20);
                    dup.bytes = &noise;
                    piece.extend(encode_field(&dup, &noise));
                }
                if r.chance(0.25) {
                    piece.extend(noisy_scalar(r, m, f));
                } else {
                    piece.extend(encode_field(f, f.bytes));
                }
                pieces.push((f.num, piece));
            }
            Kind::Unknown => pieces.push((f.num, encode_field(f, f.bytes))),
        }
    }
    for (num, w, vals) in scalars {
        let mut i = 0;
        while i < vals.len() {
            let run = 1 + r.below((vals.len() - i) as u64) as usize;
            let chunk = &vals[i..i + run];
            let mut out = Vec::new();
            if r.chance(0.5) {
                put_len(&mut out, num, &chunk.concat());
            } else {
                for v in chunk {
                    put_key(&mut out, num, w);
                    out.extend_from_slice(v);
                }
            }
            pieces.push((num, out));
            i += run;
        }
    }
    for _ in 0..r.below(3) {
        let w = [0, 1, 2, 3, 5][r.below(5) as usize];
        pieces.push((0, unknown_field(r, m, w, 0)));
    }
    // Random interleaving that keeps the order of pieces of one field number.
    let mut slots: Vec<u64> = pieces.iter().map(|p| p.0).collect();
    for i in (1..slots.len()).rev() {
        slots.swap(i, r.below(i as u64 + 1) as usize);
    }
    let mut used = vec![false; pieces.len()];
    let mut out = Vec::new();
    for s in slots {
        let k = (0..pieces.len())
            .find(|&k| !used[k] && pieces[k].0 == s)
            .unwrap();
        used[k] = true;
        out.extend_from_slice(&pieces[k].1);
    }
    out
}

fn mutate(r: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + r.below(4) {
        if b.is_empty() {
            break;
        }
        let i = r.below(b.len() as u64) as usize;
        match r.below(4) {
            0 => b[i] ^= 1 << r.below(8),
            1 => b[i] = r.next() as u8,
            2 => {
                let n = r.below(4) as usize;
                b.splice(i..i, (0..n).map(|_| r.next() as u8));
            }
            _ => {
                b.remove(i);
            }
        }
    }
    if r.chance(0.2) {
        let n = b.len() as u64;
        b.truncate(r.below(n + 1) as usize);
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn reencoded_random_scenarios_decode_alike(seed in 1u64..) {
        let mut r = Rng(seed);
        let s = random_scenario(&mut r);
        let plain = encode_scenario(&s).unwrap();
        let base = agree(&plain).expect("the writer's bytes decode");
        for _ in 0..3 {
            let b = reencode(&mut r, Msg::Scenario, &plain);
            let got = agree(&b);
            prop_assert!(got.as_ref() == Some(&base), "re-encoded form decodes differently");
        }
    }

    #[test]
    fn mutated_scenarios_decode_alike(seed in 1u64..) {
        let mut r = Rng(seed);
        let s = random_scenario(&mut r);
        let plain = encode_scenario(&s).unwrap();
        let b = reencode(&mut r, Msg::Scenario, &plain);
        agree(&mutate(&mut r, b));
        agree(&mutate(&mut r, plain));
    }

    #[test]
    fn random_bytes_decode_alike(b in proptest::collection::vec(any::<u8>(), 0..512)) {
        agree(&b);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn mutated_real_record_decodes_alike(seed in 1u64..) {
        let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
            return Ok(());
        };
        static PAYLOAD: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        let p = PAYLOAD.get_or_init(|| first_payload(&std::fs::read(path).unwrap()).to_vec());
        let mut r = Rng(seed);
        agree(&mutate(&mut r, p.clone()));
    }
}
