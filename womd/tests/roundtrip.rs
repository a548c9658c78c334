//! Writer → reader round trips of hand-built scenarios, and the hand-built tf.Example.

mod common;

use common::*;
use prost::Message;
use womd::*;

#[test]
fn small_scenario_round_trips_field_for_field() {
    let s = small_scenario();
    let bytes = encode_scenario(&s).unwrap();
    let back =
        decode::decode_record(&bytes, &RecordLocation::memory(0), PayloadChoice::Auto).unwrap();
    assert_eq!(back, s);

    let path = temp_path("small.tfrecord");
    let mut other = s.clone();
    other.id = "second".into();
    write_scenarios(&path, [&s, &other]).unwrap();
    let got: Vec<_> = read_scenarios(std::slice::from_ref(&path), ReadOptions::default())
        .collect::<Result<_>>()
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(got.len(), 2);
    assert_eq!(got[0].1, s);
    assert_eq!(got[1].1, other);
    assert_eq!(got[1].0.offset, 16 + bytes.len() as u64);
}

#[test]
fn summary_counts_a_written_file() {
    let path = temp_path("summary.tfrecord");
    let s = small_scenario();
    write_scenarios(&path, [&s]).unwrap();
    let sums = summarize_files(std::slice::from_ref(&path), ReadOptions::skip_corrupt());
    std::fs::remove_file(&path).unwrap();
    let j = serde_json::to_value(&sums).unwrap();
    let f = &j[0];
    assert_eq!(f["records_ok"], 1);
    assert_eq!(f["records_bad"], 0);
    let sc = &f["scenarios"][0];
    assert_eq!(sc["scenario_id"], "small-scenario");
    assert_eq!(sc["payload"], "Scenario");
    assert_eq!(sc["steps"], 5);
    assert_eq!(sc["tracks_by_type"]["pedestrian"], 1);
    assert_eq!(sc["sdc_index"], 1);
    assert_eq!(sc["map_features_by_kind"]["driveway"], 1);
    assert_eq!(sc["signals"], 2);
    assert_eq!(sc["max_signals_per_step"], 2);
    let text = sums[0].to_string();
    assert!(text.contains("1 records ok, 0 bad"), "{text}");
}

#[test]
fn writer_refuses_inconsistent_or_example_scenarios() {
    let mut s = small_scenario();
    s.objects.x.pop();
    assert!(matches!(
        encode_scenario(&s),
        Err(WomdError::Unwritable { .. })
    ));
    let mut s = small_scenario();
    s.payload = Payload::TfExample;
    assert!(matches!(
        encode_scenario(&s),
        Err(WomdError::Unwritable { .. })
    ));
    let mut s = small_scenario();
    s.sdc_index = 3;
    assert!(encode_scenario(&s).is_err());
}

#[test]
fn small_example_decodes_to_hand_computed_values() {
    let bytes = small_example().encode_to_vec();
    let s = decode::decode_record(&bytes, &RecordLocation::memory(0), PayloadChoice::Auto).unwrap();
    assert_eq!(s.id, "small-example");
    assert_eq!(s.payload, Payload::TfExample);
    assert_eq!(s.objects.num_objects, 2, "padding row dropped");
    assert_eq!(s.objects.id, vec![5, 6]);
    assert_eq!(
        s.objects.object_type,
        vec![ObjectType::Vehicle, ObjectType::Pedestrian]
    );
    assert_eq!(s.sdc_index, 1);
    assert_eq!(
        s.tracks_to_predict,
        vec![RequiredPrediction {
            track_index: 0,
            difficulty: 0
        }]
    );
    assert_eq!(s.objects_of_interest, vec![6]);
    let o = &s.objects;
    assert_eq!(o.x[o.idx(1, 60)], 160.0);
    assert_eq!(o.y[o.idx(0, 90)], -90.0);
    assert!(o.valid[o.idx(1, 49)] && !o.valid[o.idx(1, 50)]);
    // 4.0 rad wraps to 4 − 2π.
    assert!((o.yaw[o.idx(0, 0)] - (4.0 - std::f32::consts::TAU)).abs() < 1e-6);
    assert_eq!(s.timestamps_seconds[0], 0.0);
    assert!((s.timestamps_seconds[90] - 9.0).abs() < 1e-12);
    assert_eq!(s.map_features.len(), 2);
    assert_eq!(s.map_features[0].id, 77);
    assert_eq!(s.map_features[0].points.len(), 2);
    assert_eq!(
        s.map_features[1].kind,
        FeatureKind::StopSign { lanes: vec![] }
    );
    assert_eq!(s.roadgraph_samples.as_ref().unwrap().kind.len(), 4);
    assert_eq!(s.signals.lane_ids, vec![77]);
    assert!(s.signals.valid.iter().all(|&v| v));
    assert!(s.signals.state.iter().all(|&v| v == SignalState::Stop));
    assert_eq!(s.signals.stop_point[0], [3.0, 3.0, 3.0]);
}

#[test]
fn example_shape_errors_name_the_key() {
    let loc = RecordLocation {
        path: "shard-7".into(),
        index: 4,
        offset: 99,
    };
    let mut ex = small_example();
    ex.features
        .as_mut()
        .unwrap()
        .feature
        .remove("state/future/x");
    let e = decode::decode_tf_example(&ex.encode_to_vec(), &loc).unwrap_err();
    assert!(
        matches!(&e, WomdError::MissingKey { key, record: 4, .. } if key == "state/future/x"),
        "{e}"
    );
    assert!(e.to_string().contains("shard-7"));

    let mut ex = small_example();
    if let Some(proto::FeatureKind::FloatList(l)) = &mut ex
        .features
        .as_mut()
        .unwrap()
        .feature
        .get_mut("state/past/y")
        .unwrap()
        .kind
    {
        l.value.pop();
    }
    let e = decode::decode_tf_example(&ex.encode_to_vec(), &loc).unwrap_err();
    assert!(
        matches!(&e, WomdError::BadShape { key, expected: 30, found: 29, .. } if key == "state/past/y"),
        "{e}"
    );

    let mut ex = small_example();
    let f = ex
        .features
        .as_mut()
        .unwrap()
        .feature
        .get_mut("state/is_sdc")
        .unwrap();
    f.kind = Some(proto::FeatureKind::FloatList(proto::FloatList {
        value: vec![0.0; 3],
    }));
    let e = decode::decode_tf_example(&ex.encode_to_vec(), &loc).unwrap_err();
    assert!(
        matches!(&e, WomdError::WrongKeyType { key, .. } if key == "state/is_sdc"),
        "{e}"
    );

    let mut ex = small_example();
    let f = ex
        .features
        .as_mut()
        .unwrap()
        .feature
        .get_mut("state/is_sdc")
        .unwrap();
    f.kind = Some(proto::FeatureKind::Int64List(proto::Int64List {
        value: vec![1, 1, -1],
    }));
    let e = decode::decode_tf_example(&ex.encode_to_vec(), &loc).unwrap_err();
    assert!(
        matches!(&e, WomdError::InvalidField { field, .. } if field == "state/is_sdc"),
        "{e}"
    );
}
