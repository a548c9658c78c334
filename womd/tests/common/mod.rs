//! Test helpers: finding the shared data, an independent protobuf wire walker (it
//! shares no code with the crate's decoders), and small hand-built inputs.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::PathBuf;

use womd::proto;
use womd::*;

/// The shared folder: `$WOMD_SHARED`, else `../shared` beside the workspace root.
pub fn shared_dir() -> PathBuf {
    match std::env::var_os("WOMD_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    }
}

/// A real record file, or `None` after printing why the test is skipped.
pub fn real_record(name: &str) -> Option<PathBuf> {
    let p = shared_dir().join("data/womd").join(name);
    if p.is_file() {
        Some(p)
    } else {
        println!(
            "SKIPPED: real WOMD record {name} not found at {}",
            p.display()
        );
        None
    }
}

pub fn golden(name: &str) -> Option<serde_json::Value> {
    let p = shared_dir().join("golden").join(name);
    match std::fs::read(&p) {
        Ok(b) => Some(serde_json::from_slice(&b).expect("golden JSON parses")),
        Err(_) => {
            println!("SKIPPED: golden file {name} not found at {}", p.display());
            None
        }
    }
}

/// The payload of the first frame of a TFRecord file, cut out by hand (no CRC check).
pub fn first_payload(bytes: &[u8]) -> &[u8] {
    let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    &bytes[12..12 + len]
}

/// One field as the wire holds it: number, wire type, and the raw value
/// (varint value in `varint`, the bytes for fixed and length-delimited types).
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    pub num: u64,
    pub wire: u64,
    pub varint: u64,
    pub bytes: &'a [u8],
}

fn read_varint(b: &[u8], pos: &mut usize) -> u64 {
    let mut v = 0u64;
    let mut shift = 0;
    loop {
        let byte = b[*pos];
        *pos += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return v;
        }
        shift += 7;
    }
}

/// All top-level fields of a message, in order.
pub fn fields(b: &[u8]) -> Vec<Field<'_>> {
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < b.len() {
        let key = read_varint(b, &mut pos);
        let (num, wire) = (key >> 3, key & 7);
        let mut f = Field {
            num,
            wire,
            varint: 0,
            bytes: &[],
        };
        match wire {
            0 => f.varint = read_varint(b, &mut pos),
            1 => {
                f.bytes = &b[pos..pos + 8];
                pos += 8;
            }
            2 => {
                let n = read_varint(b, &mut pos) as usize;
                f.bytes = &b[pos..pos + n];
                pos += n;
            }
            5 => {
                f.bytes = &b[pos..pos + 4];
                pos += 4;
            }
            w => panic!("wire type {w} in test data"),
        }
        out.push(f);
    }
    out
}

/// Sub-messages (or other length-delimited values) of field `num`, in order.
pub fn repeated(b: &[u8], num: u64) -> Vec<&[u8]> {
    fields(b)
        .into_iter()
        .filter(|f| f.num == num)
        .map(|f| f.bytes)
        .collect()
}

/// The last occurrence of field `num`.
pub fn last<'a>(b: &'a [u8], num: u64) -> Option<Field<'a>> {
    fields(b).into_iter().rev().find(|f| f.num == num)
}

pub fn as_f64(f: Field) -> f64 {
    f64::from_le_bytes(f.bytes.try_into().unwrap())
}

pub fn as_f32(f: Field) -> f32 {
    f32::from_le_bytes(f.bytes.try_into().unwrap())
}

/// The feature with key `key` in a tf.Example payload: (list field number, list bytes).
pub fn example_feature<'a>(example: &'a [u8], key: &str) -> (u64, &'a [u8]) {
    let features = repeated(example, 1)[0];
    for entry in repeated(features, 1) {
        let k = last(entry, 1).unwrap().bytes;
        if k == key.as_bytes() {
            let feature = last(entry, 2).unwrap().bytes;
            let list = fields(feature)[0];
            return (list.num, list.bytes);
        }
    }
    panic!("key {key} not in example");
}

/// Packed floats of a FloatList (field 1, packed or not).
pub fn float_list(list: &[u8]) -> Vec<f32> {
    let mut out = Vec::new();
    for f in fields(list) {
        match f.wire {
            2 => out.extend(
                f.bytes
                    .chunks(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap())),
            ),
            5 => out.push(as_f32(f)),
            w => panic!("float list wire {w}"),
        }
    }
    out
}

/// Values of an Int64List (field 1, packed or not).
pub fn int64_list(list: &[u8]) -> Vec<i64> {
    let mut out = Vec::new();
    for f in fields(list) {
        match f.wire {
            2 => {
                let mut pos = 0;
                while pos < f.bytes.len() {
                    out.push(read_varint(f.bytes, &mut pos) as i64);
                }
            }
            0 => out.push(f.varint as i64),
            w => panic!("int64 list wire {w}"),
        }
    }
    out
}

/// A small hand-built Scenario-payload scenario touching every field the writer writes.
pub fn small_scenario() -> Scenario {
    let (a, t) = (3, 5);
    let n = a * t;
    let f = |k: f32| (0..n).map(|i| k + i as f32 * 0.25).collect::<Vec<f32>>();
    let d = |k: f64| (0..n).map(|i| k + i as f64 * 1.5).collect::<Vec<f64>>();
    let objects = Objects {
        num_objects: a,
        num_steps: t,
        id: vec![11, 12, 13],
        object_type: vec![
            ObjectType::Vehicle,
            ObjectType::Pedestrian,
            ObjectType::Cyclist,
        ],
        x: d(100.0),
        y: d(-50.0),
        z: d(2.0),
        yaw: (0..n).map(|i| wrap_angle_f32(i as f32 * 0.9)).collect(),
        length: f(4.5),
        width: f(2.0),
        height: f(1.5),
        vel_x: f(-3.0),
        vel_y: f(1.0),
        valid: (0..n).map(|i| i % 4 != 3).collect(),
    };
    let lane = Lane {
        lane_type: 2,
        speed_limit_mph: Some(25.0),
        interpolating: true,
        entry_lanes: Some(vec![7, 8]),
        exit_lanes: Some(vec![]),
        left_neighbors: vec![LaneNeighbor {
            feature_id: 9,
            self_start_index: 0,
            self_end_index: 1,
            neighbor_start_index: 2,
            neighbor_end_index: 3,
            boundaries: vec![BoundarySegment {
                lane_start_index: 0,
                lane_end_index: 1,
                boundary_feature_id: 20,
                boundary_type: 6,
            }],
        }],
        right_neighbors: vec![],
        left_boundaries: vec![BoundarySegment {
            lane_start_index: 0,
            lane_end_index: 1,
            boundary_feature_id: 20,
            boundary_type: 6,
        }],
        right_boundaries: vec![],
    };
    let map_features = vec![
        MapFeature {
            id: 1,
            kind: FeatureKind::Lane(lane),
            points: vec![[0.0, 0.0, 0.0], [0.5, 0.0, 0.1]],
        },
        MapFeature {
            id: 20,
            kind: FeatureKind::RoadLine { line_type: 6 },
            points: vec![[0.0, 1.0, 0.0], [0.5, 1.0, 0.0]],
        },
        MapFeature {
            id: 21,
            kind: FeatureKind::RoadEdge { edge_type: 1 },
            points: vec![[0.0, 2.0, 0.0]],
        },
        MapFeature {
            id: 22,
            kind: FeatureKind::StopSign { lanes: vec![1] },
            points: vec![[0.4, 0.0, 0.0]],
        },
        MapFeature {
            id: 23,
            kind: FeatureKind::Crosswalk,
            points: vec![[1.0, 1.0, 0.0], [2.0, 1.0, 0.0], [2.0, 2.0, 0.0]],
        },
        MapFeature {
            id: 24,
            kind: FeatureKind::SpeedBump,
            points: vec![[3.0, 1.0, 0.0]],
        },
        MapFeature {
            id: 25,
            kind: FeatureKind::Driveway,
            points: vec![[4.0, 1.0, 0.0]],
        },
    ];
    // Signals in the reader's canonical order: lane 1 first valid at step 0, lane 30
    // at step 2; invalid entries hold the reader's fillers (Unknown, origin).
    let valid = vec![
        true, true, true, true, false, false, false, true, true, false,
    ];
    let signals = Signals {
        num_steps: t,
        lane_ids: vec![1, 30],
        state: vec![
            SignalState::Go,
            SignalState::Caution,
            SignalState::Stop,
            SignalState::Stop,
            SignalState::Unknown,
            SignalState::Unknown,
            SignalState::Unknown,
            SignalState::ArrowGo,
            SignalState::FlashingStop,
            SignalState::Unknown,
        ],
        stop_point: (0..2 * t)
            .map(|i| {
                if valid[i] {
                    [i as f64, 1.0, 0.5]
                } else {
                    [0.0; 3]
                }
            })
            .collect(),
        valid,
    };
    Scenario {
        id: "small-scenario".into(),
        payload: Payload::Scenario,
        timestamps_seconds: (0..t).map(|i| i as f64 * 0.1).collect(),
        current_time_index: 2,
        sdc_index: 1,
        objects,
        tracks_to_predict: vec![RequiredPrediction {
            track_index: 0,
            difficulty: 2,
        }],
        objects_of_interest: vec![13],
        map_features,
        roadgraph_samples: None,
        signals,
    }
}

fn floats(v: Vec<f32>) -> proto::Feature {
    proto::Feature {
        kind: Some(proto::FeatureKind::FloatList(proto::FloatList { value: v })),
    }
}

fn ints(v: Vec<i64>) -> proto::Feature {
    proto::Feature {
        kind: Some(proto::FeatureKind::Int64List(proto::Int64List { value: v })),
    }
}

/// A small hand-built tf.Example in the WOMD layout: 3 object rows (the last is
/// padding), 4 roadgraph samples (2 lane, 1 stop sign, 1 invalid padding), one signal.
/// Values encode their position: x = 100·row + step, y = −step, valid except row 1 at
/// steps ≥ 50, timestamps 100 000 µs per step.
pub fn small_example() -> proto::Example {
    let rows = 3usize;
    let mut m: HashMap<String, proto::Feature> = HashMap::new();
    m.insert(
        "scenario/id".into(),
        proto::Feature {
            kind: Some(proto::FeatureKind::BytesList(proto::BytesList {
                value: vec![b"small-example".to_vec()],
            })),
        },
    );
    m.insert("state/id".into(), floats(vec![5.0, 6.0, -1.0]));
    m.insert("state/type".into(), floats(vec![1.0, 2.0, -1.0]));
    m.insert("state/is_sdc".into(), ints(vec![0, 1, -1]));
    m.insert("state/tracks_to_predict".into(), ints(vec![1, 0, -1]));
    m.insert("state/objects_of_interest".into(), ints(vec![0, 1, -1]));
    let mut step0 = 0;
    for (group, steps) in [("past", 10usize), ("current", 1), ("future", 80)] {
        let val = |f: &dyn Fn(usize, usize) -> f32| {
            (0..rows * steps)
                .map(|i| f(i / steps, step0 + i % steps))
                .collect::<Vec<f32>>()
        };
        let key = |n: &str| format!("state/{group}/{n}");
        m.insert(key("x"), floats(val(&|r, t| (100 * r + t) as f32)));
        m.insert(key("y"), floats(val(&|_, t| -(t as f32))));
        m.insert(key("z"), floats(val(&|_, _| 0.5)));
        m.insert(
            key("bbox_yaw"),
            floats(val(&|_, t| if t == 0 { 4.0 } else { 0.1 })),
        );
        for n in [
            "length",
            "width",
            "height",
            "velocity_x",
            "velocity_y",
            "vel_yaw",
            "speed",
        ] {
            m.insert(key(n), floats(val(&|r, _| r as f32 + 1.0)));
        }
        let valid = (0..rows * steps)
            .map(|i| {
                let (r, t) = (i / steps, step0 + i % steps);
                i64::from(r == 0 || (r == 1 && t < 50))
            })
            .collect();
        m.insert(key("valid"), ints(valid));
        let micros = (0..rows * steps)
            .map(|i| ((step0 + i % steps) * 100_000) as i64)
            .collect();
        m.insert(key("timestamp_micros"), ints(micros));
        let tl = |n: &str| format!("traffic_light_state/{group}/{n}");
        let slots = 16;
        m.insert(
            tl("state"),
            ints(
                (0..steps * slots)
                    .map(|i| if i % slots == 0 { 4 } else { -1 })
                    .collect(),
            ),
        );
        m.insert(
            tl("valid"),
            ints(
                (0..steps * slots)
                    .map(|i| i64::from(i % slots == 0))
                    .collect(),
            ),
        );
        m.insert(
            tl("id"),
            ints(
                (0..steps * slots)
                    .map(|i| if i % slots == 0 { 77 } else { -1 })
                    .collect(),
            ),
        );
        for n in ["x", "y", "z"] {
            m.insert(tl(n), floats(vec![3.0; steps * slots]));
        }
        m.insert(
            tl("timestamp_micros"),
            ints((0..steps).map(|s| ((step0 + s) * 100_000) as i64).collect()),
        );
        step0 += steps;
    }
    m.insert(
        "roadgraph_samples/xyz".into(),
        floats(vec![
            0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 3.0, 3.0, 0.0, -1.0, -1.0, -1.0,
        ]),
    );
    m.insert(
        "roadgraph_samples/dir".into(),
        floats(vec![
            1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0, -1.0,
        ]),
    );
    m.insert("roadgraph_samples/type".into(), ints(vec![2, 2, 17, -1]));
    m.insert("roadgraph_samples/id".into(), ints(vec![77, 77, 90, -1]));
    m.insert("roadgraph_samples/valid".into(), ints(vec![1, 1, 1, 0]));
    proto::Example {
        features: Some(proto::Features { feature: m }),
    }
}

/// A file under the system temp dir unique to this process and `name`.
pub fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("womd-test-{}-{name}", std::process::id()))
}
