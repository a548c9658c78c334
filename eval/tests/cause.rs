//! Failure causes (`eval::cause`): the log's shape on hand-built logs, and on a synthetic
//! corpus every flagged episode has exactly one known cause and every clean one none.

mod common;

use common::*;
use eval::cause::{Cause, LogShape};
use eval::metrics::EpisodeView;
use eval::{evaluate, EvalConfig, Metric, SdcDriver};

fn shape(sdc: Vec<Option<features::testing::Pose>>) -> LogShape {
    let s = build_road("shape", sdc);
    let cfg = EvalConfig {
        keep_rollouts: vec![s.id.clone()],
        ..EvalConfig::default()
    };
    let out = evaluate(std::slice::from_ref(&s), SdcDriver::ExpertLog, &cfg).unwrap();
    let r = &out.rollouts[0];
    LogShape::of(&EpisodeView {
        scene: &r.scene,
        sim: &r.sim,
        map: &r.map,
    })
}

#[test]
fn the_log_shape_tells_stationary_reversed_and_turning_logs() {
    let parked = shape(straight(0.0));
    assert!(parked.stationary && !parked.reversed && !parked.turns);
    let backing = shape(along_x(|_| -2.0));
    assert!(backing.reversed && !backing.stationary && !backing.turns);
    let cruising = shape(straight(10.0));
    assert_eq!(cruising, LogShape::default());
    // A quarter circle of radius 30 m over the scored steps: 90° of heading change.
    let turning = shape(poses(|t| {
        let a = std::f64::consts::FRAC_PI_2 * t.saturating_sub(10) as f64 / 80.0;
        (
            X0 + 30.0 * a.sin(),
            Y0 + 30.0 * (1.0 - a.cos()),
            a as f32,
            0.0,
            0.0,
        )
    }));
    assert!(turning.turns && !turning.stationary && !turning.reversed);
}

#[test]
fn every_flagged_synthetic_episode_has_one_cause_and_every_clean_one_none() {
    let cfg = synth::SynthConfig {
        scenarios: 60,
        seed: 11,
        ..synth::SynthConfig::default()
    };
    let scenarios: Vec<womd::Scenario> = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).unwrap().scenario)
        .collect();
    let mut seen = std::collections::BTreeSet::new();
    for driver in [SdcDriver::ConstantVelocity, SdcDriver::ExpertLog] {
        let out = evaluate(&scenarios, driver, &EvalConfig::default()).unwrap();
        for r in &out.records {
            let flagged = [
                Metric::CollisionRate,
                Metric::OffroadRate,
                Metric::RedLightViolation,
            ]
            .iter()
            .any(|&m| r.value(m) == Some(1.0));
            let cause = r
                .failure_cause
                .as_deref()
                .map(|c| Cause::from_name(c).expect(c));
            assert_eq!(cause.is_some(), flagged, "{r:?}");
            seen.extend(cause);
            // A collision with no other flag is named by its contact (or by the log).
            let only_collision = r.value(Metric::CollisionRate) == Some(1.0)
                && r.value(Metric::RedLightViolation) == Some(0.0)
                && r.value(Metric::OffroadRate) == Some(0.0);
            if only_collision {
                assert!(
                    !matches!(
                        cause,
                        Some(
                            Cause::LeftRoadInTurn | Cause::LeftRoadOnStraight | Cause::RanRedLight
                        )
                    ),
                    "{r:?}"
                );
            }
        }
    }
    // Constant velocity on synthetic events rear-ends leaders among other things.
    assert!(seen.contains(&Cause::RearEndedLeader), "{seen:?}");
}
