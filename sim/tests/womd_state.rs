//! The state built from the decoded WOMD records (`womd` decoder → `convert`) matches
//! the golden `inputs` Waymax held, and reproduces every golden expected field.

mod common;

use std::path::Path;
use std::sync::Arc;

use sim::convert::{scene_from_scenario, ConvertOptions};
use sim::golden::{inputs, json, read_json};
use sim::state::Scene;

fn decode_one(path: &Path) -> womd::Scenario {
    let mut reader = womd::read_scenarios(&[path.to_path_buf()], womd::ReadOptions::default());
    let (_, s) = reader.next().expect("one record").expect("record decodes");
    s
}

fn golden_scene(path: &Path) -> (Scene, serde_json::Value) {
    let v = read_json(path).expect("golden json");
    let file = path.display().to_string();
    let r = json::root(&file, &v);
    let scene = inputs::scene(&r.get("inputs").expect("inputs"), "golden").expect("golden scene");
    (scene, v)
}

fn rel_close(a: f32, b: f32, rel: f32) -> bool {
    a == b || (a - b).abs() <= rel * b.abs().max(1e-6)
}

/// Field-by-field comparison of a decoded scene with the golden one.
fn compare(decoded: &Scene, golden: &Scene, slot_exact: bool) {
    let (d, g) = (&decoded.log, &golden.log);
    assert_eq!((d.num_objects, d.num_steps), (g.num_objects, g.num_steps));
    let mut yaw_worst = 0f32;
    for i in 0..g.x.len() {
        let at = (i / g.num_steps, i % g.num_steps);
        assert_eq!(d.valid[i], g.valid[i], "valid at {at:?}");
        assert_eq!(d.x[i], g.x[i], "x at {at:?}");
        assert_eq!(d.y[i], g.y[i], "y at {at:?}");
        assert_eq!(d.z[i], g.z[i], "z at {at:?}");
        assert_eq!(d.vel_x[i], g.vel_x[i], "vel_x at {at:?}");
        assert_eq!(d.vel_y[i], g.vel_y[i], "vel_y at {at:?}");
        yaw_worst = yaw_worst.max((d.yaw[i] - g.yaw[i]).abs());
        assert!(
            (d.yaw[i] - g.yaw[i]).abs() <= 1e-6,
            "yaw at {at:?}: {} vs {}",
            d.yaw[i],
            g.yaw[i]
        );
        for (name, a, b) in [
            ("length", d.length[i], g.length[i]),
            ("width", d.width[i], g.width[i]),
            ("height", d.height[i], g.height[i]),
        ] {
            assert!(rel_close(a, b, 2e-6), "{name} at {at:?}: {a} vs {b}");
        }
    }
    println!("worst yaw difference {yaw_worst:e}");
    let (dm, gm) = (&decoded.metadata, &golden.metadata);
    assert_eq!(dm.id, gm.id);
    assert_eq!(dm.object_type, gm.object_type);
    assert_eq!(dm.is_sdc, gm.is_sdc);
    assert_eq!(dm.sdc_index, gm.sdc_index);
    assert_eq!(dm.is_valid, gm.is_valid);
    assert_eq!(dm.is_modeled, gm.is_modeled);
    assert_eq!(dm.objects_of_interest, gm.objects_of_interest);
    let (dr, gr) = (&decoded.roadgraph, &golden.roadgraph);
    assert_eq!(dr.len(), gr.len());
    assert_eq!(dr.kind, gr.kind);
    assert_eq!(dr.id, gr.id);
    assert_eq!(dr.valid, gr.valid);
    assert_eq!((&dr.x, &dr.y, &dr.z), (&gr.x, &gr.y, &gr.z));
    let mut dir_worst = 0f32;
    for i in 0..gr.len() {
        for (a, b) in [
            (dr.dir_x[i], gr.dir_x[i]),
            (dr.dir_y[i], gr.dir_y[i]),
            (dr.dir_z[i], gr.dir_z[i]),
        ] {
            dir_worst = dir_worst.max((a - b).abs());
        }
    }
    println!("worst dir difference {dir_worst:e}");
    assert!(dir_worst <= 1e-6, "dir differs by {dir_worst}");
    // Traffic lights: the same valid (lane, state, stop point) entries at every step.
    // Slots are signals matched by lane id, which need not be the payload's per-step
    // slot order (the tf.Example's differs), so compare per step as sorted sets.
    let (dt, gt) = (&decoded.traffic_lights, &golden.traffic_lights);
    assert_eq!(dt.num_steps, gt.num_steps);
    let entries = |tl: &sim::state::TrafficLights, t: usize| {
        let mut v: Vec<(i64, i32, [u32; 3])> = (0..tl.num_lights)
            .map(|l| tl.idx(l, t))
            .filter(|&i| tl.valid[i])
            .map(|i| {
                (
                    tl.lane_id[i],
                    tl.state[i],
                    [
                        tl.stop_x[i].to_bits(),
                        tl.stop_y[i].to_bits(),
                        tl.stop_z[i].to_bits(),
                    ],
                )
            })
            .collect();
        v.sort_unstable();
        v
    };
    for t in 0..gt.num_steps {
        assert_eq!(entries(dt, t), entries(gt, t), "traffic lights at step {t}");
    }
    if slot_exact {
        assert_eq!(dt.valid, gt.valid);
        assert_eq!(dt.lane_id, gt.lane_id);
    }
}

fn run(record: &str, golden: &str, slot_exact: bool) {
    let (Some(rec), Some(gold)) = (
        common::shared_file(&format!("data/womd/{record}")),
        common::shared_file(&format!("golden/{golden}")),
    ) else {
        return;
    };
    let scenario = decode_one(&rec);
    let decoded = scene_from_scenario(&scenario, &ConvertOptions::default()).expect("convert");
    let (golden_scene, _) = golden_scene(&gold);
    compare(&decoded, &golden_scene, slot_exact);
    // Every golden expected field from the decoded state.
    let report = sim::check_golden_file_with_scene(&gold, Arc::new(decoded)).expect("check");
    println!("{report}");
    assert!(report.passed(), "{report}");
}

#[test]
fn scenario_record_matches_golden_inputs() {
    // The Scenario record's signals keep one order at every step, so slots match exactly.
    run(
        "motion_data_one_scenario.tfrecord",
        "womd_one_scenario.json",
        true,
    );
}

#[test]
fn tf_example_record_matches_golden_inputs() {
    run(
        "motion_data_one_example.tfrecord",
        "womd_example_log.json",
        false,
    );
}
