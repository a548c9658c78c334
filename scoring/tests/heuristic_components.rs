//! The heuristic components on hand-built scenes with known answers (method §6.1).

mod common;

use common::{add_road_edge, driving, sdc_scene};
use scoring::heuristic::components::{
    density, interaction, lane_deviation, offroad, volatility, MapGrids,
};
use scoring::heuristic::{aggregate, combine, score_scenario, HeuristicConfig};
use womd::ObjectType;

fn cfg() -> HeuristicConfig {
    HeuristicConfig::default()
}

#[test]
fn jerk_spike() {
    // Constant 10 m/s, then a speed step to 10.04 m/s at t = 5: j_5 = 0.04/0.01 = 4 m/s³,
    // j_6 = −4 m/s³, then 0. Volatility = |j|/8 = 0.5 at t = 5, 6.
    let mut v = vec![10.0f32; 10];
    for x in v.iter_mut().skip(5) {
        *x = 10.04;
    }
    let (b, _) = sdc_scene("jerk", driving(&v, &[0.0; 10]));
    let s = b.build();
    let vol: Vec<f64> = (0..10).map(|t| volatility(&s, t, &cfg())).collect();
    for (t, v) in vol.iter().enumerate() {
        let want = if t == 5 || t == 6 { 0.5 } else { 0.0 };
        assert!((v - want).abs() < 2e-3, "t {t}: {v} vs {want}");
    }
    // A bigger spike saturates at 1.
    let mut v2 = vec![10.0f32; 6];
    v2[5] = 11.0;
    let (b, _) = sdc_scene("jerk2", driving(&v2, &[0.0; 6]));
    assert_eq!(volatility(&b.build(), 5, &cfg()), 1.0);
}

#[test]
fn yaw_acceleration_across_the_seam() {
    // Yaw steps by +0.015 rad at t = 4 (α = 1.5 rad/s² → 0.5), starting just below π so the
    // logged yaw wraps to −π: the unwrapped difference must be used.
    let base = std::f32::consts::PI - 0.005;
    let mut yaw = vec![base; 8];
    for y in yaw.iter_mut().skip(4) {
        *y = womd::wrap_angle_f32(base + 0.015);
    }
    assert!(yaw[5] < 0.0, "wrapped");
    let (b, _) = sdc_scene("yaw", driving(&[5.0; 8], &yaw));
    let s = b.build();
    assert!((volatility(&s, 4, &cfg()) - 0.5).abs() < 2e-3);
    assert!((volatility(&s, 5, &cfg()) - 0.5).abs() < 2e-3);
    assert!(volatility(&s, 6, &cfg()) < 1e-3);
}

#[test]
fn volatility_needs_three_valid_steps() {
    let mut p = driving(&[10.0, 10.0, 13.0, 10.0, 10.0], &[0.0; 5]);
    p[1] = None;
    let (b, _) = sdc_scene("gap", p);
    let s = b.build();
    assert_eq!(volatility(&s, 2, &cfg()), 0.0);
    assert_eq!(volatility(&s, 3, &cfg()), 0.0);
    assert_eq!(volatility(&s, 4, &cfg()), 1.0);
}

#[test]
fn two_agents_on_a_collision_course() {
    let (mut b, _) = sdc_scene("inter", vec![Some((0.0, 0.0, 0.0, 10.0, 0.0)); 2]);
    // Stationary car 5 m ahead: Δp = (5, 0), Δv = (−10, 0), Δp·Δv = −50 → 50/200 = 0.25.
    b.static_object(ObjectType::Vehicle, 4.0, 2.0, (5.0, 0.0, 0.0, 0.0, 0.0));
    // A stationary car behind is receding: Δp·Δv = +50 → 0.
    b.static_object(ObjectType::Vehicle, 4.0, 2.0, (-5.0, 0.0, 0.0, 0.0, 0.0));
    // A head-on car only valid at step 1: Δp = (20, 0), Δv = (−20, 0) → 400/200 → 1.
    b.object(
        ObjectType::Vehicle,
        4.0,
        2.0,
        vec![None, Some((20.0, 0.0, 3.0, -10.0, 0.0))],
    );
    let s = b.build();
    assert_eq!(interaction(&s, 0, &cfg()), 0.25);
    assert_eq!(interaction(&s, 1, &cfg()), 1.0);
    // A perpendicular crossing: agent at (0, 10) moving −y at 5 m/s: Δp·Δv = (0,10)·(−10,−5) = −50.
    let (mut b, _) = sdc_scene("cross", vec![Some((0.0, 0.0, 0.0, 10.0, 0.0))]);
    b.static_object(ObjectType::Cyclist, 2.0, 1.0, (0.0, 10.0, -1.57, 0.0, -5.0));
    assert_eq!(interaction(&b.build(), 0, &cfg()), 0.25);
}

#[test]
fn a_box_near_an_edge() {
    // SDC 4 m × 2 m at the origin heading +x: its corners lie at y = ±1. A road edge along
    // y = 2 is 1 m from the nearest corner → 1 − 1/2 = 0.5.
    let (b, _) = sdc_scene(
        "edge",
        vec![
            Some((0.0, 0.0, 0.0, 0.0, 0.0)),
            Some((0.0, 0.0, std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
        ],
    );
    let mut s = b.build();
    let grids = MapGrids::new(&s, 5.0);
    assert_eq!(offroad(&s, 0, &grids, &cfg()), 0.0, "no road edge");
    add_road_edge(&mut s, 7, &[[-50.0, 2.0], [0.0, 2.0], [50.0, 2.0]]);
    let grids = MapGrids::new(&s, 5.0);
    assert!((offroad(&s, 0, &grids, &cfg()) - 0.5).abs() < 1e-12);
    // Turned by 90°: the front corners reach y = 2, touching the edge → 1.
    assert!((offroad(&s, 1, &grids, &cfg()) - 1.0).abs() < 1e-6);
    // An edge 3.5 m away is past d_t = 2 m → 0.
    let mut far = s.clone();
    far.map_features.clear();
    add_road_edge(&mut far, 8, &[[-50.0, -4.5], [50.0, -4.5]]);
    let g = MapGrids::new(&far, 5.0);
    assert_eq!(offroad(&far, 0, &g, &cfg()), 0.0);
}

#[test]
fn an_offset_from_the_lane() {
    let (mut b, _) = sdc_scene(
        "lane",
        vec![
            Some((0.0, 0.0, 0.0, 5.0, 0.0)),
            Some((0.5, 3.0, 0.0, 5.0, 0.0)),
        ],
    );
    b.lane(1, vec![[-30.0, 0.6], [0.0, 0.6], [30.0, 0.6]], vec![]);
    let s = b.build();
    let grids = MapGrids::new(&s, 5.0);
    // 0.6 m off the centreline → 0.6 / 1.5 = 0.4; 2.4 m off → clipped to 1.
    assert!((lane_deviation(&s, 0, &grids, &cfg()) - 0.4).abs() < 1e-12);
    assert_eq!(lane_deviation(&s, 1, &grids, &cfg()), 1.0);
    // Without lanes the component is 0 (undefined, not maximal).
    let (b, _) = sdc_scene("nolane", vec![Some((0.0, 0.0, 0.0, 5.0, 0.0))]);
    let s = b.build();
    assert_eq!(lane_deviation(&s, 0, &MapGrids::new(&s, 5.0), &cfg()), 0.0);
}

#[test]
fn a_crowd() {
    let (mut b, _) = sdc_scene("crowd", vec![Some((0.0, 0.0, 0.0, 0.0, 0.0)); 2]);
    for k in 0..10 {
        b.static_object(
            ObjectType::Pedestrian,
            0.5,
            0.5,
            (10.0 + k as f64, 5.0, 0.0, 0.0, 0.0),
        );
    }
    for _ in 0..3 {
        b.object(
            ObjectType::Vehicle,
            4.0,
            2.0,
            vec![None, Some((30.0, 0.0, 0.0, 0.0, 0.0))],
        );
    }
    let s = b.build();
    assert_eq!(density(&s, 0, &cfg()), 0.5);
    assert_eq!(density(&s, 1, &cfg()), 0.65);
    for _ in 0..20 {
        b.static_object(ObjectType::Vehicle, 4.0, 2.0, (50.0, 50.0, 0.0, 0.0, 0.0));
    }
    assert_eq!(density(&b.build(), 0, &cfg()), 1.0);
}

#[test]
fn combined_and_scenario_scores() {
    // Components (0.5, 0.25, 0.5, 0.4, 0.5) → 0.4·0.5 + 0.05·0.25 + 0.05·0.5 + 0.47·0.4 + 0.03·0.5.
    let c = [0.5, 0.25, 0.5, 0.4, 0.5];
    let want = 0.2 + 0.0125 + 0.025 + 0.188 + 0.015;
    assert!((combine(&c, &cfg().weights) - want).abs() < 1e-12);
    assert_eq!(combine(&[1.0; 5], &cfg().weights), 1.0);
    // Aggregates over valid steps only: P99 of [0, 1] = 0.99; std of lane [0.2, 0.6] = 0.2.
    let steps = vec![
        Some([0.0, 0.0, 0.0, 0.2, 0.1]),
        None,
        Some([1.0, 0.5, 0.0, 0.6, 0.3]),
    ];
    let a = aggregate(&steps, &cfg());
    assert!((a[0] - 0.99).abs() < 1e-12 && (a[1] - 0.495).abs() < 1e-12 && a[2] == 0.0);
    assert!((a[3] - 0.2).abs() < 1e-12 && (a[4] - 0.2).abs() < 1e-12);
    // Invalid SDC steps score 0 and carry no components.
    let mut p = driving(&[10.0, 10.0, 12.0, 10.0], &[0.0; 4]);
    p[3] = None;
    let (b, _) = sdc_scene("inv", p);
    let h = score_scenario(&b.build(), &cfg()).unwrap();
    assert_eq!(h.steps[3], None);
    assert_eq!(h.step_scores[3], 0.0);
    // t = 2: jerk = 2/0.01 = 200 → volatility 1 → score ≥ 0.40.
    assert!(h.step_scores[2] >= 0.4);
}
