//! Hand-built episodes with known metric values, for every metric of both protocols.
//! The SDC replays a hand-made log (the `Expert (log)` driver), so the simulated
//! trajectory is exactly the log and every value can be worked out by hand.

mod common;

use common::*;
use eval::{evaluate, EpisodeRecord, EvalConfig, Metric, Protocol, SdcDriver};
use features::testing::SceneBuilder;
use womd::{FeatureKind, ObjectType, Scenario, SignalState};

fn run(s: &Scenario, driver: SdcDriver) -> (EpisodeRecord, EpisodeRecord) {
    let out = evaluate(std::slice::from_ref(s), driver, &EvalConfig::default()).unwrap();
    assert_eq!(out.records.len(), 2);
    let w = out.records[0].clone();
    let st = out.records[1].clone();
    assert_eq!(
        (w.protocol, st.protocol),
        (Protocol::Waymax, Protocol::Study)
    );
    (w, st)
}

fn v(r: &EpisodeRecord, m: Metric) -> f64 {
    r.value(m)
        .unwrap_or_else(|| panic!("{m:?} undefined in {r:?}"))
}

fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b}");
}

#[test]
fn straight_constant_speed_is_clean_under_both_protocols() {
    let s = build_road("straight", straight(10.0));
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    for r in [&w, &st] {
        assert_eq!(v(r, Metric::CollisionRate), 0.0);
        assert_eq!(v(r, Metric::OffroadRate), 0.0);
        assert_eq!(v(r, Metric::SuccessRate), 1.0);
        assert_eq!(v(r, Metric::RedLightViolation), 0.0);
        // 8 s at 10 m/s.
        close(v(r, Metric::Progression), 80.0, 1e-3);
        close(v(r, Metric::DistToGoal), 0.0, 1e-3);
        close(v(r, Metric::RouteAdherence), 0.0, 1e-6);
        close(v(r, Metric::MaxJerk), 0.0, 1e-2);
        close(v(r, Metric::MaxLatAccel), 0.0, 1e-6);
        assert!(r.failure.is_none());
    }
}

#[test]
fn jerk_seeding_differs_between_protocols() {
    // Constant 2 m/s² from t = 0: the log-seeded jerk is 0, the study's a_10 = 0 seed gives
    // |2 − 0| / 0.1 = 20 m/s³ at t = 11.
    let s = build_road("accel", along_x(|t| 5.0 + 0.2 * t as f64));
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    close(v(&w, Metric::MaxJerk), 0.0, 1e-2);
    close(v(&st, Metric::MaxJerk), 20.0, 1e-2);
    // A step from 0 to 3 m/s² at t = 11: 30 m/s³ under both.
    let s = build_road(
        "step",
        along_x(|t| {
            if t <= 10 {
                10.0
            } else {
                10.0 + 0.3 * (t - 10) as f64
            }
        }),
    );
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    close(v(&w, Metric::MaxJerk), 30.0, 1e-2);
    close(v(&st, Metric::MaxJerk), 30.0, 1e-2);
}

#[test]
fn circle_gives_v_squared_over_r() {
    // Radius 50 m at 10 m/s: yaw rate 0.2 rad/s, lateral acceleration 2 m/s².
    let (r, spd, w) = (50.0f64, 10.0f64, 0.2f64);
    let sdc = poses(|t| {
        let th = -std::f64::consts::FRAC_PI_2 + w * 0.1 * t as f64;
        let yaw = th + std::f64::consts::FRAC_PI_2;
        (
            X0 + r * th.cos(),
            Y0 + r + r * th.sin(),
            yaw as f32,
            (spd * yaw.cos()) as f32,
            (spd * yaw.sin()) as f32,
        )
    });
    let mut b = road_scene("circle", sdc);
    b.lane(1, line([X0 - 50.0, Y0], [X0 + 150.0, Y0], 0.5), vec![]);
    let s = b.build();
    let (wm, st) = run(&s, SdcDriver::ExpertLog);
    close(v(&wm, Metric::MaxLatAccel), 2.0, 2e-3);
    close(v(&st, Metric::MaxLatAccel), 2.0, 2e-3);
    // Progression along the logged arc (8 s × 10 m/s) versus the study's chord
    // 2R·sin(θ/2) with θ = 1.6 rad.
    close(v(&wm, Metric::Progression), 80.0, 1e-2);
    close(v(&st, Metric::Progression), 2.0 * r * (0.8f64).sin(), 1e-2);
}

#[test]
fn drifting_over_the_edge_is_off_road_under_both() {
    // Drifts left 0.2 m per step after t = 40: the box's left corners pass the edge at
    // Y0 + 5 when the centre passes Y0 + 4 (t > 60).
    let sdc = poses(|t| {
        let y = Y0 + 0.2 * (t.saturating_sub(40)) as f64;
        (X0 + t as f64, y, 0.0, 10.0, 0.0)
    });
    let s = build_road("drift", sdc);
    let out = evaluate(
        std::slice::from_ref(&s),
        SdcDriver::ExpertLog,
        &EvalConfig {
            keep_rollouts: vec!["drift".into()],
            ..EvalConfig::default()
        },
    )
    .unwrap();
    let (w, st) = (&out.records[0], &out.records[1]);
    assert_eq!(v(w, Metric::OffroadRate), 1.0);
    assert_eq!(v(st, Metric::OffroadRate), 1.0);
    assert_eq!(v(w, Metric::SuccessRate), 0.0);
    assert_eq!(v(st, Metric::SuccessRate), 0.0);
    assert_eq!(v(w, Metric::CollisionRate), 0.0);
    // Waymax per step: on-road while the centre is below Y0 + 4, off-road after.
    let steps = &out.rollouts[0].waymax.steps.offroad;
    assert!(!steps[55], "y = Y0 + 3 is on-road");
    assert!(steps[65], "y = Y0 + 5 is off-road");
    // Study rule (a)/(c) trips before the edge: corners > 2.5 m from the lane once the
    // centre is ~1.5 m off it (t ≥ 48).
    let study = &out.rollouts[0].study.steps.offroad;
    assert!(!study[45] && study[50]);
    // Which clause fired first when (the box is 2 m wide, the edge at Y0 + 5, lane centre at Y0):
    // (c) a corner passes 2.5 m from the lane centre when the centre passes 1.5 m (t = 48);
    // (b) the centre comes within 0.5 m of the edge past 4.5 m (t = 63); (a) the centre
    // passes 5 m from the lane centre (t = 66: 5 m exactly at t = 65 is not farther).
    let c = st.offroad_clauses.expect("study records carry the clauses");
    assert_eq!(c.corner_far, Some(48), "{c:?}");
    assert_eq!(c.edge_near, Some(63), "{c:?}");
    assert_eq!(c.lane_far, Some(66), "{c:?}");
    assert_eq!(w.offroad_clauses, None, "Waymax's rule has one clause");
}

#[test]
fn touching_a_solid_line_is_off_road_only_in_the_study() {
    let mut s = build_road("solid", straight(10.0));
    // SOLID_SINGLE_WHITE (line type 2 → Waymax 7) 0.3 m left of the SDC's path.
    push_feature(
        &mut s,
        950,
        FeatureKind::RoadLine { line_type: 2 },
        line([X0 - 50.0, Y0 + 0.3], [X0 + 150.0, Y0 + 0.3], 1.0),
    );
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    assert_eq!(v(&w, Metric::OffroadRate), 0.0);
    assert_eq!(v(&st, Metric::OffroadRate), 1.0);
    assert_eq!(v(&st, Metric::SuccessRate), 0.0);
    // Clause (b) alone, from the first simulated step (t = 11, as the other study metrics).
    let c = st.offroad_clauses.unwrap();
    assert_eq!(
        (c.lane_far, c.edge_near, c.corner_far),
        (None, Some(11), None),
        "{c:?}"
    );
    let rows = eval::offroad_clauses::clause_rows(&[w, st]);
    assert_eq!(rows.len(), 1);
    assert_eq!(
        (rows[0].episodes, rows[0].offroad, rows[0].edge_only),
        (1, 1, 1)
    );
    assert_eq!(rows[0].fired, [0, 1, 0]);
    let md = eval::offroad_clauses::clause_markdown(&rows);
    assert!(
        md.contains("The logged expert is flagged in 1 of 1 episodes (100.0 %)"),
        "{md}"
    );
}

#[test]
fn driving_through_a_parked_car_is_a_collision() {
    let mut b = road_scene("crash", straight(10.0));
    add_lane(&mut b);
    b.static_object(
        ObjectType::Vehicle,
        4.5,
        1.9,
        (X0 + 50.0, Y0, 0.0, 0.0, 0.0),
    );
    let mut s = b.build();
    add_edges(&mut s);
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    for r in [&w, &st] {
        assert_eq!(v(r, Metric::CollisionRate), 1.0);
        assert_eq!(v(r, Metric::SuccessRate), 0.0);
        assert_eq!(v(r, Metric::OffroadRate), 0.0);
    }
}

#[test]
fn study_misses_overlaps_with_far_centres() {
    // A 60 m trailer from X0 + 90 to X0 + 150, 1.5 m left: the SDC's nose enters it from
    // t = 88, but its centre stays ≥ 30 m away, beyond the study's 10 m radius.
    let mut b = road_scene("trailer", straight(10.0));
    add_lane(&mut b);
    b.static_object(
        ObjectType::Vehicle,
        60.0,
        2.0,
        (X0 + 120.0, Y0 + 1.5, 0.0, 0.0, 0.0),
    );
    let mut s = b.build();
    add_edges(&mut s);
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    assert_eq!(v(&w, Metric::CollisionRate), 1.0);
    assert_eq!(v(&st, Metric::CollisionRate), 0.0);
}

fn signal_scene(id: &str, state: SignalState) -> Scenario {
    let mut b = SceneBuilder::new(id, T);
    let row = b.object(ObjectType::Vehicle, 4.8, 2.0, straight(10.0));
    b.sdc(row);
    // Lane 1 ends at the stop line X0 + 40; lane 2 (controlled by the signal) starts there.
    b.lane(1, line([X0 - 50.0, Y0], [X0 + 40.0, Y0], 0.5), vec![2]);
    b.lane(2, line([X0 + 40.0, Y0], [X0 + 150.0, Y0], 0.5), vec![]);
    b.signal(2, vec![Some((state, [X0 + 40.0, Y0])); T]);
    let mut s = b.build();
    add_edges(&mut s);
    s
}

#[test]
fn crossing_the_stop_line_on_red_is_a_violation() {
    let (w, st) = run(
        &signal_scene("red", SignalState::Stop),
        SdcDriver::ExpertLog,
    );
    assert_eq!(v(&w, Metric::RedLightViolation), 1.0);
    assert_eq!(v(&st, Metric::RedLightViolation), 1.0);
    // A red-light violation is not a safety failure.
    assert_eq!(v(&w, Metric::SuccessRate), 1.0);
    for state in [SignalState::Go, SignalState::Caution] {
        let (w, st) = run(&signal_scene("green", state), SdcDriver::ExpertLog);
        assert_eq!(v(&w, Metric::RedLightViolation), 0.0, "{state:?}");
        assert_eq!(v(&st, Metric::RedLightViolation), 0.0, "{state:?}");
    }
}

#[test]
fn stopping_before_the_line_is_no_violation() {
    let mut s = signal_scene("stop", SignalState::ArrowStop);
    // Brake at 2 m/s² from 10 m/s at t = 10 (x = X0 + 10): stops after 25 m at X0 + 35.
    let row = s.sdc_index;
    let o = &mut s.objects;
    let mut x = X0 + 10.0;
    let mut spd = 10.0f64;
    for t in 11..T {
        let next = (spd - 0.2).max(0.0);
        x += 0.05 * (spd + next);
        spd = next;
        let i = o.idx(row, t);
        o.x[i] = x;
        o.vel_x[i] = spd as f32;
    }
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    assert_eq!(v(&w, Metric::RedLightViolation), 0.0);
    assert_eq!(v(&st, Metric::RedLightViolation), 0.0);
    close(v(&w, Metric::Progression), 25.0, 1e-3);

    // Constant velocity ignores the light: crosses on red, overshoots the logged stop.
    let (w, st) = run(&s, SdcDriver::ConstantVelocity);
    assert_eq!(v(&w, Metric::RedLightViolation), 1.0);
    assert_eq!(v(&st, Metric::RedLightViolation), 1.0);
    // Progression along the logged path saturates at its end (25 m); the study's is the
    // straight-line 80 m. Distance to goal: 80 − 25 = 55 m under both.
    close(v(&w, Metric::Progression), 25.0, 2e-2);
    close(v(&st, Metric::Progression), 80.0, 2e-2);
    close(v(&w, Metric::DistToGoal), 55.0, 2e-2);
    close(v(&st, Metric::DistToGoal), 55.0, 2e-2);
    // Past the logged path's end the deviation is the distance to its last point:
    // mean over t = 11..=90 of max(0, t − 35) = (55·56/2) / 80 = 19.25 m.
    close(v(&w, Metric::RouteAdherence), 19.25, 2e-2);
}

#[test]
fn route_adherence_is_the_mean_lateral_offset() {
    // Logged path along Y0; constant velocity with a small heading error at t = 10
    // drifts away from it linearly.
    let mut s = build_road("offset", straight(10.0));
    // Rotate the SDC's velocity and heading at t = 10 by atan(0.05): CV then moves
    // 0.05 m sideways per metre, reaching (t − 10)·0.05·1 m at step t (v·dt ≈ 1 m).
    let row = s.sdc_index;
    let i = s.objects.idx(row, 10);
    let ang = 0.05f64.atan();
    s.objects.yaw[i] = ang as f32;
    s.objects.vel_x[i] = (10.0 * ang.cos()) as f32;
    s.objects.vel_y[i] = (10.0 * ang.sin()) as f32;
    let (w, st) = run(&s, SdcDriver::ConstantVelocity);
    // Offsets k · 10·sin(ang)·0.1 for k = 1..=80; mean = 40.5 · sin(ang).
    let want = 40.5 * ang.sin();
    close(v(&w, Metric::RouteAdherence), want, 2e-3);
    close(v(&st, Metric::RouteAdherence), want, 2e-3);
}

#[test]
fn crossing_beside_a_red_lane_is_no_violation() {
    // The SDC drives in a parallel lane 3.7 m left of the red-controlled lane: it crosses
    // the (infinite) stop line but never occupies the controlled lane or its predecessor.
    let mut b = SceneBuilder::new("beside", T);
    let row = b.object(
        ObjectType::Vehicle,
        4.8,
        2.0,
        poses(|t| (X0 + t as f64, Y0 + 3.7, 0.0, 10.0, 0.0)),
    );
    b.sdc(row);
    b.lane(1, line([X0 - 50.0, Y0], [X0 + 40.0, Y0], 0.5), vec![2]);
    b.lane(2, line([X0 + 40.0, Y0], [X0 + 150.0, Y0], 0.5), vec![]);
    b.lane(
        3,
        line([X0 - 50.0, Y0 + 3.7], [X0 + 150.0, Y0 + 3.7], 0.5),
        vec![],
    );
    b.signal(2, vec![Some((SignalState::Stop, [X0 + 40.0, Y0])); T]);
    let s = b.build();
    let (w, st) = run(&s, SdcDriver::ExpertLog);
    assert_eq!(v(&w, Metric::RedLightViolation), 0.0);
    assert_eq!(v(&st, Metric::RedLightViolation), 0.0);
}
