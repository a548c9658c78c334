//! Collision attribution on hand-built episodes, one per case, and on a synthetic corpus:
//! a log-replay follower running into an SDC slower than its log is not the SDC's
//! fault; driving into a stopped car or side-swiping during a lane change is.

mod common;

use std::collections::HashSet;

use common::*;
use eval::metrics::attribution::{self, Excuse};
use eval::metrics::{waymax, EpisodeView};
use eval::{
    evaluate, EpisodeRecord, EvalConfig, EvalOutput, Metric, ObservationPolicy, PolicyError,
    Protocol, SdcDriver, SimAgentsChoice,
};
use features::testing::Pose;
use features::Observation;
use womd::{ObjectType, Scenario};

/// Evaluates `s` under both protocols, keeping the rollout.
fn run(s: &Scenario, driver: SdcDriver) -> EvalOutput {
    let cfg = EvalConfig {
        keep_rollouts: vec![s.id.clone()],
        ..EvalConfig::default()
    };
    let out = evaluate(std::slice::from_ref(s), driver, &cfg).unwrap();
    assert_eq!(out.records.len(), 2);
    assert!(out.records.iter().all(|r| r.failure.is_none()));
    out
}

/// The attribution of both protocols' records, which must agree.
fn at_fault(out: &EvalOutput) -> Option<bool> {
    let (w, st) = (&out.records[0], &out.records[1]);
    assert_eq!(
        (w.protocol, st.protocol),
        (Protocol::Waymax, Protocol::Study)
    );
    assert_eq!(w.collision_at_fault, st.collision_at_fault);
    assert_eq!(
        w.value(Metric::CollisionRate),
        Some(f64::from(w.collision_at_fault.is_some()))
    );
    w.collision_at_fault
}

/// The excuse of every object overlapping the SDC at its first `waymax` collision step.
fn excuses(out: &EvalOutput) -> Vec<Option<Excuse>> {
    let r = &out.rollouts[0];
    let view = EpisodeView {
        scene: &r.scene,
        sim: &r.sim,
        map: &r.map,
    };
    let t = r.waymax.steps.collision.iter().position(|&c| c).unwrap();
    let sdc = r.scene.sdc_index();
    for o in waymax::sdc_colliders(&view, t) {
        eprintln!(
            "t={t} {:?} {:?} sdc={:?} o={:?}",
            attribution::RearEnd::at(&r.sim, sdc, o, t),
            attribution::Trail::at(&r.sim, &r.scene.log, sdc, t),
            r.sim.kinematic(sdc, t),
            r.sim.kinematic(o, t)
        );
    }
    waymax::sdc_colliders(&view, t)
        .map(|o| attribution::excuse(&r.sim, &r.scene.log, sdc, o, t))
        .collect()
}

/// The failure cause both protocols' records name (`eval::cause`).
fn causes(out: &EvalOutput) -> Vec<Option<&str>> {
    out.records
        .iter()
        .map(|r| r.failure_cause.as_deref())
        .collect()
}

/// `poses` moved by `dx` along x and `dy` across.
fn shifted(poses: &[Option<Pose>], dx: f64, dy: f64) -> Vec<Option<Pose>> {
    poses
        .iter()
        .map(|p| p.map(|(x, y, yaw, vx, vy)| (x + dx, y + dy, yaw, vx, vy)))
        .collect()
}

/// The SDC logs the speed profile `v`; a car of the same size follows it `gap` metres
/// (centre to centre) behind on the same profile.
fn followed(id: &str, v: impl Fn(usize) -> f64, gap: f64) -> Scenario {
    let sdc = along_x(v);
    let mut b = road_scene(id, sdc.clone());
    add_lane(&mut b);
    b.object(ObjectType::Vehicle, 4.8, 2.0, shifted(&sdc, -gap, 0.0));
    let mut s = b.build();
    add_edges(&mut s);
    s
}

/// 10 m/s, then 2 m/s² from t = 10.
fn accelerating(t: usize) -> f64 {
    10.0 + 0.2 * t.saturating_sub(10) as f64
}

#[test]
fn rear_ended_while_slower_than_the_log_is_not_at_fault() {
    // The human accelerates and the follower 8 m behind keeps pace; constant velocity
    // keeps 10 m/s and falls 0.01·(t − 10)² m behind its log, so the follower closes the
    // 3.2 m gap at t ≈ 28.
    let s = followed("rear", accelerating, 8.0);
    let out = run(&s, SdcDriver::ConstantVelocity);
    assert_eq!(at_fault(&out), Some(false));
    assert_eq!(excuses(&out), vec![Some(Excuse::RearEndedWhileTrailing)]);
    assert_eq!(out.records[0].at_fault_collision(), Some(0.0));
    assert_eq!(causes(&out), vec![Some("struck_from_behind"); 2]);
}

#[test]
fn a_stopped_sdc_rear_ended_when_the_human_drove_off_is_not_at_fault() {
    // Both wait 7 m apart until t = 10, then drive off at 2 m/s²; constant velocity
    // stays put.
    let s = followed("stopped", |t| 0.2 * t.saturating_sub(10) as f64, 7.0);
    let out = run(&s, SdcDriver::ConstantVelocity);
    assert_eq!(at_fault(&out), Some(false));
    assert_eq!(excuses(&out), vec![Some(Excuse::RearEndedWhileTrailing)]);
}

#[test]
fn driving_into_a_stopped_car_ahead_is_at_fault() {
    // The human brakes at 2 m/s² from t = 10 and stops at X0 + 35, 2.35 m short of a
    // parked car; constant velocity keeps 10 m/s into it.
    let sdc = along_x(|t| (10.0 - 0.2 * t.saturating_sub(10) as f64).max(0.0));
    let mut b = road_scene("parked", sdc);
    add_lane(&mut b);
    b.static_object(
        ObjectType::Vehicle,
        4.5,
        1.9,
        (X0 + 42.0, Y0, 0.0, 0.0, 0.0),
    );
    let mut s = b.build();
    add_edges(&mut s);
    assert_eq!(at_fault(&run(&s, SdcDriver::ExpertLog)), None);
    let out = run(&s, SdcDriver::ConstantVelocity);
    assert_eq!(at_fault(&out), Some(true));
    assert_eq!(excuses(&out), vec![None]);
    assert_eq!(out.records[0].at_fault_collision(), Some(1.0));
    assert_eq!(causes(&out), vec![Some("rear_ended_leader"); 2]);
}

/// Steers left at κ = 0.01 1/m for 2 s, then right for 2 s (a 4 m lane change at 10 m/s).
struct LaneChange {
    calls: usize,
}

impl ObservationPolicy for LaneChange {
    fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        let curvature = match self.calls {
            0..20 => 0.01,
            20..40 => -0.01,
            _ => 0.0,
        };
        self.calls += 1;
        Ok(vec![[0.0, curvature]; obs.len()])
    }
    fn name(&self) -> &str {
        "lane change"
    }
}

#[test]
fn side_swipe_during_a_lane_change_is_at_fault() {
    // The human speeds up at 0.5 m/s² from t = 10, so the SDC, keeping 10 m/s, trails
    // its log. A car overtakes at 12 m/s in the lane to the left (3.5 m over) while the
    // SDC changes into it: it closes in and its heading agrees, but it is beside the
    // SDC, not behind.
    let sdc = along_x(|t| 10.0 + 0.05 * t.saturating_sub(10) as f64);
    let mut b = road_scene("swipe", sdc);
    add_lane(&mut b);
    b.object(
        ObjectType::Vehicle,
        4.8,
        2.0,
        shifted(&straight(12.0), -5.0, 3.5),
    );
    let mut s = b.build();
    add_edges(&mut s);
    assert_eq!(at_fault(&run(&s, SdcDriver::ExpertLog)), None);
    let mut policy = LaneChange { calls: 0 };
    let out = run(&s, SdcDriver::Policy(&mut policy));
    excuses(&out);
    assert_eq!(at_fault(&out), Some(true));
    assert_eq!(excuses(&out), vec![None]);
    // Beside it, heading the same way and behind its centre: the overtaker runs into the
    // SDC's flank, which the heading rule reads as a same-way contact from behind.
    assert!(
        causes(&out)
            .iter()
            .all(|c| matches!(c, Some("struck_from_behind" | "rear_ended_leader"))),
        "{:?}",
        causes(&out)
    );
}

#[test]
fn no_collision_has_no_attribution() {
    let s = followed("clean", accelerating, 8.0);
    let out = run(&s, SdcDriver::ExpertLog);
    assert_eq!(at_fault(&out), None);
    for r in &out.records {
        assert_eq!(r.value(Metric::CollisionRate), Some(0.0));
        assert_eq!(r.at_fault_collision(), Some(0.0));
        // No contact to name (the study rule's off-road may still flag the log here).
        let contact = [
            "rear_ended_leader",
            "struck_from_behind",
            "side_impact",
            "head_on",
        ];
        assert!(
            !contact.contains(&r.failure_cause.as_deref().unwrap_or("")),
            "{r:?}"
        );
    }
}

#[test]
fn records_without_attribution_still_read() {
    let mut r = run(
        &followed("old", accelerating, 8.0),
        SdcDriver::ConstantVelocity,
    )
    .records[0]
        .clone();
    let mut json: serde_json::Value = serde_json::to_value(&r).unwrap();
    json.as_object_mut().unwrap().remove("collision_at_fault");
    let old: EpisodeRecord = serde_json::from_value(json).unwrap();
    assert_eq!(old.collision_at_fault, None);
    // It collided, but nothing says whose fault it was.
    assert_eq!(old.at_fault_collision(), None);
    r.collision_at_fault = None;
    assert_eq!(old, r);
}

/// (collisions, not at fault) among `p`'s records of the scenarios `keep` accepts.
fn collisions(recs: &[EpisodeRecord], p: Protocol, keep: impl Fn(&str) -> bool) -> (usize, usize) {
    let collided: Vec<&EpisodeRecord> = recs
        .iter()
        .filter(|r| r.protocol == p && keep(&r.scenario_id))
        .filter(|r| r.value(Metric::CollisionRate) == Some(1.0))
        .collect();
    let excused = collided
        .iter()
        .filter(|r| r.collision_at_fault == Some(false))
        .count();
    (collided.len(), excused)
}

#[test]
fn constant_velocity_collisions_on_a_synthetic_corpus_are_mostly_its_own_fault() {
    let cfg = synth::SynthConfig {
        scenarios: 200,
        seed: 11,
        ..synth::SynthConfig::default()
    };
    let generated: Vec<synth::GeneratedScenario> = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).unwrap())
        .collect();
    let mundane: HashSet<String> = generated
        .iter()
        .filter(|g| g.event == synth::Event::None)
        .map(|g| g.scenario.id.clone())
        .collect();
    let scenarios: Vec<Scenario> = generated.into_iter().map(|g| g.scenario).collect();
    for sim_agents in [SimAgentsChoice::LogReplay, SimAgentsChoice::Idm] {
        let ecfg = EvalConfig {
            sim_agents,
            ..EvalConfig::default()
        };
        let expert = evaluate(&scenarios, SdcDriver::ExpertLog, &ecfg).unwrap();
        let cv = evaluate(&scenarios, SdcDriver::ConstantVelocity, &ecfg).unwrap();
        for r in expert.records.iter().chain(&cv.records) {
            assert_eq!(
                r.collision_at_fault.is_some(),
                r.value(Metric::CollisionRate) == Some(1.0),
                "{r:?}"
            );
        }
        // The logged expert is where the human was, so every contact it has, the log
        // (or, with IDM, the reacting object) explains.
        assert!(expert
            .records
            .iter()
            .all(|r| r.collision_at_fault != Some(true)));
        // Records come in (waymax, study) pairs per scenario.
        let disagree = cv
            .records
            .chunks(2)
            .filter(|w| w[0].collision_at_fault != w[1].collision_at_fault)
            .count();
        println!("{sim_agents:?}: the protocols' attributions differ in {disagree} episodes");
        for p in Protocol::ALL {
            for (subset, size, keep) in [
                (
                    "all",
                    scenarios.len(),
                    &(|_: &str| true) as &dyn Fn(&str) -> bool,
                ),
                ("mundane", mundane.len(), &|id: &str| mundane.contains(id)),
            ] {
                let (n, excused) = collisions(&cv.records, p, keep);
                println!(
                    "{sim_agents:?} {} {subset}: constant velocity collides in {n} of {size} \
                     scenarios, {excused} not at fault ({:.1} %)",
                    p.name(),
                    100.0 * excused as f64 / n.max(1) as f64
                );
            }
            let (n, excused) = collisions(&cv.records, p, |_| true);
            let (expert_n, _) = collisions(&expert.records, p, |_| true);
            println!(
                "{sim_agents:?} {}: the expert collides in {expert_n}",
                p.name()
            );
            // Measured on the recalibrated corpus (parked, waiting and congested SDCs): 45
            // collisions, 13 of them rear-ends of an SDC trailing its log (28.9 %; 1.7 % on
            // the free-flowing corpus before); the rest it drives into (slower cars ahead,
            // oncoming traffic through curves). Most collisions stay its own.
            if sim_agents == SimAgentsChoice::LogReplay {
                assert!(n >= 20, "{n} collisions");
                assert!(
                    excused > 0,
                    "a waiting SDC is rear-ended by log-replay traffic"
                );
                assert!(excused * 2 < n, "{excused} of {n} not at fault");
            }
        }
    }
}
