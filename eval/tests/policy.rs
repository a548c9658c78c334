//! The policy interface: batched calls, agreement with the built-in references, and
//! failures recorded (never dropped).

mod common;

use common::*;
use eval::{evaluate, EvalConfig, Metric, ObservationPolicy, PolicyError, SdcDriver};
use features::Observation;

/// Returns `action` for every observation and records, per call, how many observations it
/// got and how many of them were distinct (padding rows repeat the first observation).
struct Fixed {
    action: [f32; 2],
    calls: Vec<(usize, usize)>,
    /// (call index, observation index) that gets a NaN action.
    nan_at: Option<(usize, usize)>,
    fail_all: bool,
}

impl Fixed {
    fn new(action: [f32; 2]) -> Self {
        Self {
            action,
            calls: Vec::new(),
            nan_at: None,
            fail_all: false,
        }
    }
}

impl ObservationPolicy for Fixed {
    fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        let call = self.calls.len();
        let distinct = (0..obs.len())
            .filter(|&i| (0..i).all(|j| obs[j] != obs[i]))
            .count();
        self.calls.push((obs.len(), distinct));
        if self.fail_all {
            return Err("out of GPU memory".into());
        }
        Ok((0..obs.len())
            .map(|k| {
                if self.nan_at == Some((call, k)) {
                    [f32::NAN, 0.0]
                } else {
                    self.action
                }
            })
            .collect())
    }
    fn name(&self) -> &str {
        "CQL"
    }
}

fn scenes() -> Vec<womd::Scenario> {
    vec![
        build_road("a", straight(10.0)),
        build_road("b", straight(5.0)),
        build_road("c", along_x(|t| 3.0 + 0.1 * t as f64)),
    ]
}

#[test]
fn zero_action_policy_matches_constant_velocity_and_is_batched() {
    let s = scenes();
    let mut p = Fixed::new([0.0, 0.0]);
    let cfg = EvalConfig::default();
    let ours = evaluate(&s, SdcDriver::Policy(&mut p), &cfg).unwrap();
    let cv = evaluate(&s, SdcDriver::ConstantVelocity, &cfg).unwrap();
    // One call per step, each serving all three episodes, padded to the batch size.
    assert_eq!(p.calls, vec![(64, 3); 80]);
    assert_eq!(ours.records.len(), 6);
    for (a, b) in ours.records.iter().zip(&cv.records) {
        assert_eq!(a.values, b.values, "{}", a.scenario_id);
        assert_eq!(a.agent, "CQL");
        assert_eq!(b.agent, "Constant velocity");
        assert!(a.failure.is_none());
    }
    // Batches of 2: calls of 2 episodes, then of 1 episode padded to 2 rows.
    let mut p = Fixed::new([0.0, 0.0]);
    let cfg2 = EvalConfig {
        batch_size: 2,
        ..EvalConfig::default()
    };
    let again = evaluate(&s, SdcDriver::Policy(&mut p), &cfg2).unwrap();
    let expected: Vec<(usize, usize)> = [vec![(2, 2); 80], vec![(2, 1); 80]].concat();
    assert_eq!(p.calls, expected);
    assert_eq!(again.records, ours.records);
}

#[test]
fn a_nan_action_fails_only_its_episode() {
    let s = scenes();
    let mut p = Fixed::new([0.5, 0.0]);
    p.nan_at = Some((20, 1));
    let out = evaluate(&s, SdcDriver::Policy(&mut p), &EvalConfig::default()).unwrap();
    assert_eq!(out.failures(), 1);
    for r in &out.records {
        if r.scenario_id == "b" {
            let f = r.failure.as_ref().expect("episode b failed");
            assert_eq!(f.step, Some(30));
            assert!(f.reason.contains("non-finite"), "{}", f.reason);
            assert_eq!(r.value(Metric::SuccessRate), Some(0.0));
            // The episode was still simulated to the end and scored.
            assert!(r.value(Metric::Progression).is_some());
            assert!(!r.is_success());
        } else {
            assert!(r.failure.is_none());
        }
    }
    // After the failure, b's policy is no longer consulted: 2 episodes per call.
    assert_eq!(p.calls[20], (64, 3));
    assert_eq!(p.calls[21], (64, 2));
}

#[test]
fn a_padding_row_fails_no_episode() {
    let s = scenes();
    let mut p = Fixed::new([0.5, 0.0]);
    // Rows 3.. of a call are padding: their actions are dropped, NaN or not.
    p.nan_at = Some((20, 10));
    let out = evaluate(&s, SdcDriver::Policy(&mut p), &EvalConfig::default()).unwrap();
    assert_eq!(out.failures(), 0);
}

#[test]
fn a_policy_error_fails_every_episode_of_the_batch() {
    let s = scenes();
    let mut p = Fixed::new([0.0, 0.0]);
    p.fail_all = true;
    let out = evaluate(&s, SdcDriver::Policy(&mut p), &EvalConfig::default()).unwrap();
    assert_eq!(out.failures(), 3);
    assert_eq!(out.records.len(), 6);
    for r in &out.records {
        let f = r.failure.as_ref().unwrap();
        assert_eq!(f.step, Some(10));
        assert!(f.reason.contains("out of GPU memory"), "{}", f.reason);
    }
    // Called once, then never again.
    assert_eq!(p.calls, vec![(64, 3)]);
}

#[test]
fn a_scenario_that_cannot_be_set_up_is_recorded() {
    let mut s = scenes();
    let mut short = features::testing::SceneBuilder::new("short", 50);
    let row = short.object(
        womd::ObjectType::Vehicle,
        4.8,
        2.0,
        (0..50)
            .map(|t| Some((t as f64, 0.0, 0.0, 10.0, 0.0)))
            .collect(),
    );
    short.sdc(row);
    s.insert(1, short.build());
    let out = evaluate(&s, SdcDriver::ExpertLog, &EvalConfig::default()).unwrap();
    assert_eq!(out.records.len(), 8);
    assert_eq!(out.failures(), 1);
    let ids: Vec<&str> = out.records.iter().map(|r| r.scenario_id.as_str()).collect();
    assert_eq!(ids, ["a", "a", "short", "short", "b", "b", "c", "c"]);
    for r in out.records.iter().filter(|r| r.scenario_id == "short") {
        let f = r.failure.as_ref().unwrap();
        assert_eq!(f.step, None);
        assert!(f.reason.contains("50 steps"), "{}", f.reason);
        assert_eq!(r.value(Metric::SuccessRate), Some(0.0));
        assert_eq!(r.value(Metric::CollisionRate), None);
    }
}

#[test]
fn sample_ids_is_seeded_and_sorted() {
    let ids: Vec<String> = (0..50).map(|k| format!("s{k:02}")).rev().collect();
    let a = eval::sample_ids(&ids, 10, 7);
    assert_eq!(a, eval::sample_ids(&ids, 10, 7));
    assert_ne!(a, eval::sample_ids(&ids, 10, 8));
    assert_eq!(a.len(), 10);
    assert!(a.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(eval::sample_ids(&ids, 100, 1).len(), 50);
}
