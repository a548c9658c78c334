//! The extractor on a hand-built scene: known positions and headings give known ego-frame numbers.

use std::f32::consts::{FRAC_PI_2, PI};

use features::extract::{current_lane, nearest_lanes};
use features::geometry::EgoFrame;
use features::layout::{AGENTS, EGO, GOAL, MAP, NUM_AGENTS, TRAFFIC_LIGHTS};
use features::testing::SceneBuilder;
use features::{extract, LogView, SceneContext};
use womd::{ObjectType, Scenario, SignalState};

const T: usize = 91;

/// SDC heading north at 5 m/s along x = 100, at y = 195 + 0.5 t (so y = 200 at t = 10).
fn scene(tf_example: bool) -> Scenario {
    let mut b = SceneBuilder::new("hand", T);
    if tf_example {
        b = b.tf_example();
    }
    let sdc = b.object(
        ObjectType::Vehicle,
        4.8,
        2.0,
        (0..T)
            .map(|t| Some((100.0, 195.0 + 0.5 * t as f64, FRAC_PI_2, 0.0, 5.0)))
            .collect(),
    );
    b.sdc(sdc);
    // A vehicle 10 m ahead and 3 m left, heading west at 2 m/s.
    b.static_object(
        ObjectType::Vehicle,
        4.0,
        2.0,
        (97.0, 210.0, PI - 1e-6, -2.0, 0.0),
    );
    // A pedestrian behind right, an invalid cyclist right next to the SDC.
    b.static_object(
        ObjectType::Pedestrian,
        0.6,
        0.7,
        (101.0, 199.0, 0.0, 0.0, 0.0),
    );
    b.object(ObjectType::Cyclist, 1.8, 0.6, vec![None; T]);
    // 20 far vehicles at 30 + k metres east: only the nearest 14 of them fit.
    for k in 0..20 {
        b.static_object(
            ObjectType::Vehicle,
            4.5,
            1.9,
            (130.0 + k as f64, 200.0, 0.0, 0.0, 0.0),
        );
    }
    let north = |x: f64, y0: f64, y1: f64| -> Vec<[f64; 2]> {
        let n = ((y1 - y0) / 0.5).round() as usize;
        (0..=n).map(|k| [x, y0 + 0.5 * k as f64]).collect()
    };
    b.lane(1, north(100.0, 190.0, 235.0), vec![2]);
    b.lane(2, north(100.0, 235.0, 260.0), vec![]);
    b.lane(
        3,
        (0..=60).map(|k| [90.0 + 0.5 * k as f64, 205.0]).collect(),
        vec![],
    );
    // Lane 2 red from t = 5 on; lane 3 green with a stop point straight ahead at 15 m.
    b.signal(
        2,
        (0..T)
            .map(|t| {
                Some((
                    if t >= 5 {
                        SignalState::Stop
                    } else {
                        SignalState::Go
                    },
                    [100.0, 235.0],
                ))
            })
            .collect(),
    );
    b.signal(3, vec![Some((SignalState::Go, [100.0, 215.0])); T]);
    b.build()
}

fn close(a: &[f32], b: &[f32], tol: f32) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn ego_agents_goal_in_the_ego_frame() {
    let s = scene(false);
    let ctx = SceneContext::new(&s).unwrap();
    let obs = extract(&ctx, &LogView::new(&s), 10).unwrap();
    assert_eq!(obs.key(EGO), &[5.0]);
    assert_eq!(obs.key_mask(EGO), &[1.0]);

    // Row 0: the pedestrian at ego (-1, -1); row 1: the vehicle at ego (10, 3), moving +y at 2 m/s,
    // relative heading +π/2.
    let ped = obs.row(AGENTS, 0);
    assert!(
        close(
            ped,
            &[-1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.6, 0.7, 0.0, 1.0],
            1e-5
        ),
        "{ped:?}"
    );
    let car = obs.row(AGENTS, 1);
    assert!(
        close(
            car,
            &[10.0, 3.0, 0.0, 2.0, 0.0, 1.0, 4.0, 2.0, 1.0, 0.0],
            1e-4
        ),
        "{car:?}"
    );
    // Rows 2..16: the far vehicles in order of distance (30, 31, … m east = ego y −30, −31, …).
    for r in 2..NUM_AGENTS {
        let a = obs.row(AGENTS, r);
        assert!(
            (a[1] + (30.0 + (r - 2) as f32)).abs() < 1e-4 && a[0].abs() < 1e-4,
            "row {r}: {a:?}"
        );
    }
    assert!(obs.key_mask(AGENTS).iter().all(|&m| m == 1.0));

    // Goal: 5, 10, …, 25 m straight ahead.
    for k in 0..5 {
        assert!(
            close(obs.row(GOAL, k), &[5.0 * (k + 1) as f32, 0.0], 1e-4),
            "goal {k}: {:?}",
            obs.row(GOAL, k)
        );
    }
    assert_eq!(obs.key_mask(GOAL), &[1.0; 5]);
}

#[test]
fn map_lanes_nearest_first_resampled() {
    let s = scene(false);
    let ctx = SceneContext::new(&s).unwrap();
    let obs = extract(&ctx, &LogView::new(&s), 10).unwrap();
    // Lane 1 (distance 0), lane 3 (5 m), lane 2 (35 m); the rest padding.
    let ids: Vec<i64> = nearest_lanes(&ctx, [100.0, 200.0])
        .iter()
        .map(|&i| ctx.lanes[i].id)
        .collect();
    assert_eq!(ids, [1, 3, 2]);
    assert_eq!(&obs.key_mask(MAP)[..4], &[1.0, 1.0, 1.0, 0.0]);
    // Lane 1: 45 m long → points every 5 m from ego x = −10 to 35 on y = 0.
    let l1 = obs.row(MAP, 0);
    for k in 0..10 {
        assert!(
            (l1[2 * k] - (-10.0 + 5.0 * k as f32)).abs() < 1e-4 && l1[2 * k + 1].abs() < 1e-4,
            "{l1:?}"
        );
    }
    // Lane 3 runs east (ego −y) at ego x = 5, from ego y = 10 to −20.
    let l3 = obs.row(MAP, 1);
    for k in 0..10 {
        let want = [5.0, 10.0 - 30.0 * k as f32 / 9.0];
        assert!(close(&l3[2 * k..2 * k + 2], &want, 1e-4), "{l3:?}");
    }
    assert!(obs.row(MAP, 3).iter().all(|&v| v == 0.0));
}

#[test]
fn traffic_light_follows_lane_connectivity() {
    let s = scene(false);
    let ctx = SceneContext::new(&s).unwrap();
    let view = LogView::new(&s);
    // t = 10: lane 2 (successor of the current lane 1) is red at ego x 35; lane 3's green
    // stop point 15 m ahead does not control the SDC's lanes.
    let obs = extract(&ctx, &view, 10).unwrap();
    assert!(
        close(obs.key(TRAFFIC_LIGHTS), &[1.0, 35.0], 1e-4),
        "{:?}",
        obs.key(TRAFFIC_LIGHTS)
    );
    assert_eq!(obs.key_mask(TRAFFIC_LIGHTS), &[1.0]);
    // t = 2: the same signal is green → [0, 0], still present.
    let obs = extract(&ctx, &view, 2).unwrap();
    assert_eq!(obs.key(TRAFFIC_LIGHTS), &[0.0, 0.0]);
    assert_eq!(obs.key_mask(TRAFFIC_LIGHTS), &[1.0]);
    // t = 90: the SDC is at y = 240, past the stop point (ego x = −5) → no signal.
    let obs = extract(&ctx, &view, 90).unwrap();
    assert_eq!(obs.key(TRAFFIC_LIGHTS), &[0.0, 0.0]);
    assert_eq!(obs.key_mask(TRAFFIC_LIGHTS), &[0.0]);
}

#[test]
fn traffic_light_without_connectivity_takes_nearest_stop_point_in_corridor() {
    // tf.Example form: the nearest stop point with ego x in (−1, 50] and |y| < 3 is lane 3's
    // green one at 15 m → [0, 0] with the mask set.
    let s = scene(true);
    let ctx = SceneContext::new(&s).unwrap();
    assert!(!ctx.has_connectivity);
    let obs = extract(&ctx, &LogView::new(&s), 10).unwrap();
    assert_eq!(obs.key(TRAFFIC_LIGHTS), &[0.0, 0.0]);
    assert_eq!(obs.key_mask(TRAFFIC_LIGHTS), &[1.0]);
    // At t = 50 the SDC is at y = 220, past lane 3's stop point: lane 2's red one at 15 m.
    let obs = extract(&ctx, &LogView::new(&s), 50).unwrap();
    assert!(
        close(obs.key(TRAFFIC_LIGHTS), &[1.0, 15.0], 1e-4),
        "{:?}",
        obs.key(TRAFFIC_LIGHTS)
    );
}

#[test]
fn current_lane_needs_matching_heading() {
    // A lane crossing right under the SDC but running east loses to a northbound lane 2 m away.
    let mut b = SceneBuilder::new("heading", 3);
    let sdc = b.static_object(
        ObjectType::Vehicle,
        4.0,
        2.0,
        (0.0, 0.0, FRAC_PI_2, 0.0, 1.0),
    );
    b.sdc(sdc);
    b.lane(7, vec![[-10.0, 0.0], [10.0, 0.0]], vec![]);
    b.lane(8, vec![[2.0, -10.0], [2.0, 10.0]], vec![]);
    let s = b.build();
    let ctx = SceneContext::new(&s).unwrap();
    let lane = current_lane(&ctx, &EgoFrame::new(0.0, 0.0, std::f64::consts::FRAC_PI_2)).unwrap();
    assert_eq!(ctx.lanes[lane].id, 8);
}

#[test]
fn goal_masked_past_the_end() {
    let s = scene(false);
    let ctx = SceneContext::new(&s).unwrap();
    let view = LogView::new(&s);
    assert_eq!(
        extract(&ctx, &view, 80).unwrap().key_mask(GOAL),
        &[1.0, 0.0, 0.0, 0.0, 0.0]
    );
    for t in 81..T {
        let obs = extract(&ctx, &view, t).unwrap();
        assert_eq!(obs.key_mask(GOAL), &[0.0; 5], "t = {t}");
        assert_eq!(obs.key(GOAL), &[0.0; 10]);
    }
    assert!(extract(&ctx, &view, T).is_err());
}

#[test]
fn invalid_sdc_is_an_error() {
    let mut b = SceneBuilder::new("gap", 3);
    let sdc = b.object(
        ObjectType::Vehicle,
        4.0,
        2.0,
        vec![Some((0.0, 0.0, 0.0, 1.0, 0.0)), None, None],
    );
    b.sdc(sdc);
    let s = b.build();
    let ctx = SceneContext::new(&s).unwrap();
    let err = extract(&ctx, &LogView::new(&s), 1).unwrap_err();
    assert!(
        err.to_string().contains("SDC is not valid at step 1"),
        "{err}"
    );
}
