//! The two real WOMD records: counts from the format notes, values checked against an
//! independent wire walk of the same bytes and against the golden Waymax states.

mod common;

use common::*;
use womd::*;

fn read_one(path: &std::path::Path) -> (RecordLocation, Scenario) {
    let mut items: Vec<_> = read_scenarios(&[path.to_path_buf()], ReadOptions::default())
        .collect::<Result<_>>()
        .unwrap();
    assert_eq!(items.len(), 1);
    items.pop().unwrap()
}

#[test]
fn scenario_record_has_the_documented_counts() {
    let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
        return;
    };
    let (loc, s) = read_one(&path);
    assert_eq!((loc.index, loc.offset), (0, 0));
    assert_eq!(s.id, "637f20cafde22ff8");
    assert_eq!(s.payload, Payload::Scenario);
    assert_eq!(s.num_steps(), 91);
    assert_eq!(s.timestamps_seconds.len(), 91);
    assert_eq!(s.current_time_index, 10);
    assert_eq!(s.objects.num_objects, 83);
    assert_eq!(s.tracks_by_type(), [0, 70, 10, 3, 0]);
    assert_eq!(s.sdc_index, 82);
    assert_eq!(s.tracks_to_predict.len(), 3);
    assert_eq!(s.map_features.len(), 301);
    assert_eq!(s.features_by_kind(), [199, 59, 28, 8, 4, 3, 0]);
    assert_eq!(s.signals.max_valid_per_step(), 12);
    assert!(s.has_lane_connectivity());
    assert!(s.roadgraph_samples.is_none());
    for y in &s.objects.yaw {
        assert!(
            (-std::f32::consts::PI..std::f32::consts::PI).contains(y),
            "{y}"
        );
    }

    let sum = summarize_file(&path, ReadOptions::default());
    assert_eq!((sum.records_ok, sum.records_bad), (1, 0));
    let j = serde_json::to_value(&sum).unwrap();
    assert_eq!(j["scenarios"][0]["tracks_by_type"]["vehicle"], 70);
    assert_eq!(j["scenarios"][0]["map_features_by_kind"]["speed_bump"], 3);
    assert_eq!(j["scenarios"][0]["max_signals_per_step"], 12);
    assert!(sum.to_string().contains("637f20cafde22ff8"));
}

#[test]
fn scenario_values_match_an_independent_wire_walk() {
    let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
        return;
    };
    let bytes = std::fs::read(&path).unwrap();
    let payload = first_payload(&bytes);
    let (_, s) = read_one(&path);

    let id = last(payload, 5).unwrap().bytes;
    assert_eq!(id, s.id.as_bytes());
    let tracks = repeated(payload, 2);
    assert_eq!(tracks.len(), s.objects.num_objects);
    assert_eq!(last(payload, 6).unwrap().varint, 82);

    // Every state of the SDC and of a few other tracks, field by field.
    for a in [0usize, 41, 82] {
        let track = tracks[a];
        assert_eq!(last(track, 1).unwrap().varint as i64, s.objects.id[a]);
        let states = repeated(track, 3);
        assert_eq!(states.len(), 91);
        for (t, st) in states.iter().enumerate() {
            let i = s.objects.idx(a, t);
            let d = |n| last(st, n).map_or(0.0, as_f64);
            let f = |n| last(st, n).map_or(0.0, as_f32);
            assert_eq!(s.objects.x[i], d(2), "x track {a} step {t}");
            assert_eq!(s.objects.y[i], d(3));
            assert_eq!(s.objects.z[i], d(4));
            assert_eq!(s.objects.length[i], f(5));
            assert_eq!(s.objects.width[i], f(6));
            assert_eq!(s.objects.height[i], f(7));
            assert_eq!(s.objects.yaw[i], wrap_angle_f32(f(8)));
            assert_eq!(s.objects.vel_x[i], f(9));
            assert_eq!(s.objects.vel_y[i], f(10));
            assert_eq!(
                s.objects.valid[i],
                last(st, 11).is_some_and(|v| v.varint == 1)
            );
        }
    }
    // The SDC at t = 10, printed for the record of what was compared.
    let i = s.objects.idx(82, 10);
    println!(
        "SDC t=10: x {} y {} yaw {} valid {}",
        s.objects.x[i], s.objects.y[i], s.objects.yaw[i], s.objects.valid[i]
    );
    assert!(s.objects.valid[i]);

    // Map feature kinds by oneof field number, and the first lane's polyline.
    let features = repeated(payload, 8);
    assert_eq!(features.len(), 301);
    let mut by_tag = std::collections::BTreeMap::new();
    for f in &features {
        let tag = fields(f).iter().map(|g| g.num).find(|&n| n != 1).unwrap();
        *by_tag.entry(tag).or_insert(0) += 1;
    }
    assert_eq!(by_tag.get(&3), Some(&199));
    assert_eq!(by_tag.get(&7), Some(&8));
    let lane_idx = s
        .map_features
        .iter()
        .position(|f| f.kind.ordinal() == 0)
        .unwrap();
    let lane = last(features[lane_idx], 3).unwrap().bytes;
    let pts = repeated(lane, 8);
    assert_eq!(pts.len(), s.map_features[lane_idx].points.len());
    let p0 = pts[0];
    assert_eq!(
        s.map_features[lane_idx].points[0][0],
        last(p0, 1).map_or(0.0, as_f64)
    );
    assert_eq!(
        s.map_features[lane_idx].points[0][1],
        last(p0, 2).map_or(0.0, as_f64)
    );

    // Signals at step 0: lane ids in proto order (the record keeps one order throughout).
    let dms = repeated(payload, 7);
    assert_eq!(dms.len(), 91);
    let lanes0: Vec<i64> = repeated(dms[0], 1)
        .iter()
        .map(|ls| last(ls, 1).unwrap().varint as i64)
        .collect();
    assert_eq!(&s.signals.lane_ids[..lanes0.len()], &lanes0[..]);
}

#[test]
fn scenario_matches_the_golden_waymax_state() {
    let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
        return;
    };
    let Some(g) = golden("womd_one_scenario.json") else {
        return;
    };
    let (_, s) = read_one(&path);
    let o = &g["inputs"]["objects"];
    let mut max_yaw_diff = 0f32;
    assert_eq!(o["sdc_index"].as_u64(), Some(s.sdc_index as u64));
    for a in 0..s.objects.num_objects {
        assert_eq!(o["id"][a].as_i64(), Some(s.objects.id[a]));
        assert_eq!(
            o["object_type"][a].as_i64(),
            Some(s.objects.object_type[a].as_i32() as i64)
        );
        for t in 0..91 {
            let i = s.objects.idx(a, t);
            assert_eq!(o["valid"][a][t].as_bool(), Some(s.objects.valid[i]));
            if !s.objects.valid[i] {
                continue;
            }
            let gv = |k: &str| o[k][a][t].as_f64().unwrap() as f32;
            assert_eq!(s.objects.x[i] as f32, gv("x"));
            assert_eq!(s.objects.y[i] as f32, gv("y"));
            assert_eq!(s.objects.vel_x[i], gv("vel_x"));
            // Waymax wraps in float32 arithmetic (in-range headings move by up to
            // 2 ulp, out-of-range ones round differently from our f64 wrap).
            let d = (s.objects.yaw[i] - gv("yaw")).abs();
            max_yaw_diff = max_yaw_diff.max(d);
            assert_eq!(
                o["timestamp_micros"][a][t].as_i64(),
                Some((s.timestamps_seconds[t] * 1e6).round() as i64)
            );
        }
    }
    println!("max |yaw - golden yaw| = {max_yaw_diff:e}");
    assert!(max_yaw_diff <= 1e-6, "{max_yaw_diff}");
}

#[test]
fn example_record_decodes_with_consistent_shapes() {
    let Some(path) = real_record("motion_data_one_example.tfrecord") else {
        return;
    };
    let (_, s) = read_one(&path);
    assert_eq!(s.payload, Payload::TfExample);
    assert_eq!(s.objects.num_objects, 128);
    assert_eq!(s.num_steps(), 91);
    assert_eq!(s.objects.x.len(), 128 * 91);
    assert_eq!(s.current_time_index, 10);
    assert_eq!(s.sdc_index, 8);
    assert_eq!(s.timestamps_seconds.len(), 91);
    assert!(s.timestamps_seconds.windows(2).all(|w| w[1] > w[0]));
    let rg = s.roadgraph_samples.as_ref().unwrap();
    assert_eq!(rg.kind.len(), 20000);
    assert_eq!(rg.xyz.len(), 20000);
    assert!(rg.valid.iter().all(|&v| v));
    // 254 polylines in the sample (golden README), each one contiguous run.
    assert_eq!(s.map_features.len(), 254);
    assert_eq!(
        s.map_features.iter().map(|f| f.points.len()).sum::<usize>(),
        20000
    );
    assert!(!s.has_lane_connectivity());
    for f in &s.map_features {
        if let FeatureKind::Lane(l) = &f.kind {
            assert!(l.entry_lanes.is_none() && l.speed_limit_mph.is_none());
        }
    }
    assert!(s.signals.max_valid_per_step() <= 16);
    assert!(s.tracks_to_predict.iter().all(|r| r.difficulty == 0));
}

#[test]
fn example_values_match_an_independent_walk_and_golden() {
    let Some(path) = real_record("motion_data_one_example.tfrecord") else {
        return;
    };
    let bytes = std::fs::read(&path).unwrap();
    let payload = first_payload(&bytes);
    let (_, s) = read_one(&path);

    let (kind, list) = example_feature(payload, "state/is_sdc");
    assert_eq!(kind, 3);
    let is_sdc = int64_list(list);
    assert_eq!(is_sdc.iter().position(|&v| v == 1), Some(8));
    let cx = float_list(example_feature(payload, "state/current/x").1);
    let fy = float_list(example_feature(payload, "state/future/y").1);
    let yaw = float_list(example_feature(payload, "state/past/bbox_yaw").1);
    for a in [0usize, 8, 127] {
        assert_eq!(s.objects.x[s.objects.idx(a, 10)], f64::from(cx[a]));
        assert_eq!(
            s.objects.y[s.objects.idx(a, 11 + 37)],
            f64::from(fy[a * 80 + 37])
        );
        assert_eq!(
            s.objects.yaw[s.objects.idx(a, 3)],
            wrap_angle_f32(yaw[a * 10 + 3])
        );
    }
    let ids = float_list(example_feature(payload, "state/id").1);
    assert_eq!(s.objects.id[8], ids[8] as i64);
    let rg_type = int64_list(example_feature(payload, "roadgraph_samples/type").1);
    assert_eq!(s.roadgraph_samples.as_ref().unwrap().kind, rg_type);

    let Some(g) = golden("womd_example_log.json") else {
        return;
    };
    let o = &g["inputs"]["objects"];
    let mut max_yaw_diff = 0f32;
    assert_eq!(o["sdc_index"].as_u64(), Some(8));
    for a in 0..128 {
        assert_eq!(o["id"][a].as_i64(), Some(s.objects.id[a]));
        assert_eq!(
            o["object_type"][a].as_i64(),
            Some(s.objects.object_type[a].as_i32() as i64)
        );
        assert_eq!(
            o["objects_of_interest"][a].as_bool(),
            Some(s.is_object_of_interest(a))
        );
        assert_eq!(o["is_modeled"][a].as_bool(), Some(s.is_track_to_predict(a)));
        for t in 0..91 {
            let i = s.objects.idx(a, t);
            assert_eq!(o["valid"][a][t].as_bool(), Some(s.objects.valid[i]));
            if s.objects.valid[i] {
                // serde_json's default float parse can be 1 ulp off in f64; f32 is exact.
                assert_eq!(
                    o["x"][a][t].as_f64().map(|v| v as f32),
                    Some(s.objects.x[i] as f32)
                );
                assert_eq!(
                    o["vel_y"][a][t].as_f64().map(|v| v as f32),
                    Some(s.objects.vel_y[i])
                );
                let gy = o["yaw"][a][t].as_f64().unwrap() as f32;
                max_yaw_diff = max_yaw_diff.max((s.objects.yaw[i] - gy).abs());
            }
        }
    }
    println!("max |yaw - golden yaw| = {max_yaw_diff:e}");
    assert!(max_yaw_diff <= 1e-6, "{max_yaw_diff}");
    let tl = &g["inputs"]["traffic_lights"];
    // Golden lights are per slot; every valid (slot, step) must be our signal of that lane.
    for j in 0..16 {
        for t in 0..91 {
            if tl["valid"][j][t].as_bool() != Some(true) {
                continue;
            }
            let lane = tl["lane_id"][j][t].as_i64().unwrap();
            let k = s.signals.lane_ids.iter().position(|&l| l == lane).unwrap();
            let i = s.signals.idx(k, t);
            assert!(s.signals.valid[i]);
            assert_eq!(
                Some(s.signals.state[i].as_i32() as i64),
                tl["state"][j][t].as_i64()
            );
        }
    }
}

#[test]
fn real_scenario_round_trips_through_the_writer() {
    let Some(path) = real_record("motion_data_one_scenario.tfrecord") else {
        return;
    };
    let (_, s) = read_one(&path);
    let out = temp_path("real-roundtrip.tfrecord");
    assert_eq!(write_scenarios(&out, [&s, &s]).unwrap(), 2);
    let back: Vec<_> = read_scenarios(std::slice::from_ref(&out), ReadOptions::default())
        .collect::<Result<_>>()
        .unwrap();
    std::fs::remove_file(&out).unwrap();
    assert_eq!(back.len(), 2);
    assert_eq!(back[0].1, s);
    assert_eq!(back[1].1, s);
    assert_eq!(back[1].0.index, 1);
}
