//! The reference rows on real and synthetic scenarios: the logged expert is clean under
//! the `waymax` protocol, constant velocity is not the same (and clearly worse on a
//! corpus).

mod common;

use common::*;
use eval::{
    aggregate, evaluate, BootstrapConfig, EvalConfig, Metric, Protocol, SdcDriver, SeedLabel,
};

fn print_records(out: &eval::EvalOutput) {
    for r in &out.records {
        let vals: Vec<String> = Metric::ALL
            .iter()
            .map(|&m| {
                format!(
                    "{}={:?}",
                    m.episode_column(),
                    r.value(m).map(|v| (v * 1000.0).round() / 1000.0)
                )
            })
            .collect();
        println!(
            "{} {} {}: {}",
            r.agent,
            r.scenario_id,
            r.protocol.name(),
            vals.join(" ")
        );
    }
}

#[test]
fn expert_log_is_clean_on_the_real_scenario_and_constant_velocity_differs() {
    let Some(path) = shared_file("data/womd/motion_data_one_scenario.tfrecord") else {
        return;
    };
    let scenarios = read_all(&path);
    assert_eq!(scenarios.len(), 1);
    let cfg = EvalConfig::default();
    let expert = evaluate(&scenarios, SdcDriver::ExpertLog, &cfg).unwrap();
    let actions = evaluate(&scenarios, SdcDriver::ExpertActions, &cfg).unwrap();
    let cv = evaluate(&scenarios, SdcDriver::ConstantVelocity, &cfg).unwrap();
    print_records(&expert);
    print_records(&actions);
    print_records(&cv);
    let w = &expert.records[0];
    assert_eq!(w.protocol, Protocol::Waymax);
    assert!(w.failure.is_none());
    assert_eq!(w.value(Metric::CollisionRate), Some(0.0));
    assert_eq!(w.value(Metric::OffroadRate), Some(0.0));
    assert_eq!(w.value(Metric::SuccessRate), Some(1.0));
    // Following the log exactly: no distance to the goal, no deviation from the route.
    assert!(w.value(Metric::DistToGoal).unwrap() < 1e-3);
    assert!(w.value(Metric::RouteAdherence).unwrap() < 1e-3);
    // The SDC of this record is parked (its log barely moves), so constant velocity
    // stays put too: it is just as clean, but its speed profile is not the log's.
    assert!(w.value(Metric::Progression).unwrap().abs() < 0.5);
    let cw = &cv.records[0];
    assert_eq!(cw.value(Metric::CollisionRate), Some(0.0));
    assert_ne!(cw.values, w.values);
    assert!(cw.value(Metric::MaxJerk).unwrap() < w.value(Metric::MaxJerk).unwrap());
    // The study's a_10 = 0 seed: constant velocity has zero jerk there.
    assert!(cv.records[1].value(Metric::MaxJerk).unwrap() < 1e-6);
}

#[test]
fn expert_log_is_near_clean_on_synthetic_scenarios_and_constant_velocity_is_worse() {
    let cfg = synth::SynthConfig {
        scenarios: 50,
        seed: 11,
        ..synth::SynthConfig::default()
    };
    let scenarios: Vec<womd::Scenario> = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).unwrap().scenario)
        .collect();
    let ecfg = EvalConfig::default();
    let mut recs = evaluate(&scenarios, SdcDriver::ExpertLog, &ecfg)
        .unwrap()
        .records;
    recs.extend(
        evaluate(&scenarios, SdcDriver::ConstantVelocity, &ecfg)
            .unwrap()
            .records,
    );
    let rows = aggregate(&recs, &BootstrapConfig::default());
    let get = |agent: &str, p: Protocol, m: Metric| {
        rows.iter()
            .find(|r| r.agent == agent && r.protocol == p && r.seed == SeedLabel::All)
            .and_then(|r| r.metric(m).value)
            .unwrap()
    };
    for p in Protocol::ALL {
        for m in Metric::ALL {
            if let (Some(e), Some(c)) = (
                rows.iter()
                    .find(|r| {
                        r.agent == "Expert (log)" && r.protocol == p && r.seed == SeedLabel::All
                    })
                    .and_then(|r| r.metric(m).value),
                rows.iter()
                    .find(|r| {
                        r.agent == "Constant velocity"
                            && r.protocol == p
                            && r.seed == SeedLabel::All
                    })
                    .and_then(|r| r.metric(m).value),
            ) {
                println!("{} {}: expert {e:.3} cv {c:.3}", p.name(), m.column());
            }
        }
    }
    let (w, e, c) = (Protocol::Waymax, "Expert (log)", "Constant velocity");
    assert!(get(e, w, Metric::CollisionRate) <= 2.0);
    assert!(get(e, w, Metric::OffroadRate) <= 2.0);
    let unsafe_e = get(e, w, Metric::CollisionRate) + get(e, w, Metric::OffroadRate);
    let unsafe_c = get(c, w, Metric::CollisionRate) + get(c, w, Metric::OffroadRate);
    assert!(
        unsafe_c >= unsafe_e + 10.0,
        "cv {unsafe_c} vs expert {unsafe_e}"
    );
    assert!(get(c, w, Metric::SuccessRate) < get(e, w, Metric::SuccessRate));
    assert!(get(c, w, Metric::RouteAdherence) > get(e, w, Metric::RouteAdherence) + 0.5);
}
