//! The arrays handed to Waymax, from the real WOMD Scenario record through the native
//! converter, against the golden file's `inputs`: the state the real Waymax built from
//! the same record with its own factory (names, shapes, dtypes, padding, type ids, values).

use std::sync::Arc;

use py_eval::arrays::{state_arrays, Column, StateArrays};
use serde_json::Value;
use sim::convert::{scene_from_scenario, ConvertOptions};

fn flat(v: &Value) -> Vec<&Value> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        other => vec![other],
    }
}

fn check(arrays: &StateArrays, field: &str, golden: &Value, rel_tol: f64, abs_tol: f64) {
    let f = arrays
        .get(field)
        .unwrap_or_else(|| panic!("no field {field}"));
    let want = flat(golden);
    assert_eq!(f.data.len(), want.len(), "{field}: element count");
    let mut bad = 0;
    for (i, w) in want.iter().enumerate() {
        let ok = match &f.data {
            Column::F32(v) => {
                // Parsed as f32 the golden decimals are Waymax's float32 values bit for bit.
                let w = w.as_f64().unwrap();
                v[i] == w as f32 || (v[i] as f64 - w).abs() <= (rel_tol * w.abs()).max(abs_tol)
            }
            Column::I32(v) => v[i] as i64 == w.as_i64().unwrap(),
            Column::Bool(v) => match w {
                Value::Bool(b) => v[i] == *b,
                Value::Number(n) => v[i] == (n.as_i64().unwrap() != 0),
                _ => false,
            },
        };
        if !ok {
            bad += 1;
            assert!(
                bad < 5,
                "{field}[{i}]: golden {w}, got {:?}, mismatches so far {bad}",
                match &f.data {
                    Column::F32(v) => v[i] as f64,
                    Column::I32(v) => v[i] as f64,
                    Column::Bool(v) => v[i] as u8 as f64,
                }
            );
        }
    }
    assert_eq!(bad, 0, "{field}: {bad} mismatches");
}

#[test]
fn scenario_record_arrays_match_waymax_state() {
    let (Some(golden_path), Some(record)) = (
        features::testing::shared_file("golden/womd_one_scenario.json"),
        features::testing::shared_file("data/womd/motion_data_one_scenario.tfrecord"),
    ) else {
        return;
    };
    let golden: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_path).unwrap()).unwrap();
    let inputs = &golden["inputs"];
    let scenario = features::testing::read_one(&record);
    let scene = scene_from_scenario(&scenario, &ConvertOptions::default()).unwrap();
    let arrays = state_arrays(&[Arc::new(scene)]).unwrap();

    // Shapes and dtypes (batch of one): N = 128, T = 91, P = 20000, L = 16.
    for (field, shape, dtype) in [
        ("log_trajectory.x", vec![1, 128, 91], "float32"),
        ("log_trajectory.valid", vec![1, 128, 91], "bool"),
        ("log_trajectory.timestamp_micros", vec![1, 128, 91], "int32"),
        ("object_metadata.object_types", vec![1, 128], "int32"),
        ("roadgraph_points.types", vec![1, 20_000], "int32"),
        ("log_traffic_light.state", vec![1, 16, 91], "int32"),
    ] {
        let f = arrays.get(field).unwrap();
        assert_eq!((&f.shape, f.data.dtype()), (&shape, dtype), "{field}");
    }

    let o = &inputs["objects"];
    for (field, key) in [
        ("log_trajectory.x", "x"),
        ("log_trajectory.y", "y"),
        ("log_trajectory.z", "z"),
        ("log_trajectory.vel_x", "vel_x"),
        ("log_trajectory.vel_y", "vel_y"),
        ("log_trajectory.valid", "valid"),
        ("object_metadata.ids", "id"),
        ("object_metadata.object_types", "object_type"),
        ("object_metadata.is_sdc", "is_sdc"),
        ("object_metadata.is_modeled", "is_modeled"),
        ("object_metadata.is_valid", "is_valid"),
        ("object_metadata.objects_of_interest", "objects_of_interest"),
    ] {
        check(&arrays, field, &o[key], 0.0, 0.0);
    }
    // Timestamps: a scene holds none, so they are the 0.1 s step grid; the record's own
    // timestamps jitter around it by well under a millisecond. −1 at invalid steps.
    let Column::I32(ts) = &arrays.get("log_trajectory.timestamp_micros").unwrap().data else {
        panic!()
    };
    for (i, w) in flat(&o["timestamp_micros"]).iter().enumerate() {
        let w = w.as_i64().unwrap();
        let ok = if w < 0 {
            ts[i] == -1
        } else {
            (ts[i] as i64 - w).abs() < 1000
        };
        assert!(ok, "timestamp_micros[{i}]: golden {w}, got {}", ts[i]);
    }
    // The converter's float32 yaw wrap: within 1e-6 rad (sim/tests/womd_state.rs).
    check(&arrays, "log_trajectory.yaw", &o["yaw"], 0.0, 1e-6);
    // Box sizes: Waymax's masked mean; the reduction order may differ by an ulp.
    for key in ["length", "width", "height"] {
        check(
            &arrays,
            &format!("log_trajectory.{key}"),
            &o[key],
            2e-6,
            0.0,
        );
    }
    let r = &inputs["roadgraph"];
    for (field, key) in [
        ("roadgraph_points.x", "x"),
        ("roadgraph_points.y", "y"),
        ("roadgraph_points.z", "z"),
        ("roadgraph_points.dir_x", "dir_x"),
        ("roadgraph_points.dir_y", "dir_y"),
        ("roadgraph_points.dir_z", "dir_z"),
        ("roadgraph_points.types", "type"),
        ("roadgraph_points.ids", "id"),
        ("roadgraph_points.valid", "valid"),
    ] {
        check(&arrays, field, &r[key], 0.0, 0.0);
    }
    let t = &inputs["traffic_lights"];
    for (field, key) in [
        ("log_traffic_light.x", "stop_x"),
        ("log_traffic_light.y", "stop_y"),
        ("log_traffic_light.z", "stop_z"),
        ("log_traffic_light.state", "state"),
        ("log_traffic_light.lane_ids", "lane_id"),
        ("log_traffic_light.valid", "valid"),
    ] {
        check(&arrays, field, &t[key], 0.0, 0.0);
    }
    // Padding rows and points: id −1, type −1, invalid, −1 floats.
    let Column::I32(types) = &arrays.get("object_metadata.object_types").unwrap().data else {
        panic!()
    };
    let real = flat(&o["is_valid"])
        .iter()
        .filter(|v| v.as_bool() == Some(true) || v.as_i64() == Some(1))
        .count();
    assert!(
        real < 128 && types[real..].iter().all(|&t| t == -1),
        "{real} real tracks"
    );
}
