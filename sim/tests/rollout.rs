//! Rollout invariants on the real WOMD samples (states from the golden inputs).

mod common;

use std::sync::Arc;

use sim::agents::{
    BatchPolicy, ConstantVelocityPolicy, ExpertActionPolicy, IdmParams, LogReplayPolicy, SimAgents,
};
use sim::dynamics::{forward, inverse_unclipped, DT, MAX_ACCEL, MAX_CURVATURE};
use sim::golden::{inputs, json, read_json};
use sim::metrics::{MetricSet, SimMetric};
use sim::rollout::{rollout_batch, rollout_sequential, RolloutConfig};
use sim::state::Scene;

const CASES: [&str; 2] = ["womd_example_log.json", "womd_one_scenario.json"];

fn load(name: &str) -> Option<(Arc<Scene>, serde_json::Value)> {
    let path = common::shared_file(&format!("golden/{name}"))?;
    let v = read_json(&path).expect("json");
    let file = path.display().to_string();
    let scene =
        inputs::scene(&json::root(&file, &v).get("inputs").expect("inputs"), name).expect("scene");
    Some((Arc::new(scene), v))
}

#[test]
fn forward_of_inverse_reproduces_log_velocity() {
    for name in CASES {
        let Some((scene, _)) = load(name) else { return };
        let log = &scene.log;
        let mut checked = 0;
        for o in 0..log.num_objects {
            for t in 0..log.num_steps - 1 {
                let (a, valid) = inverse_unclipped(log, o, t as i64);
                let (s0, s1) = (log.kinematic(o, t), log.kinematic(o, t + 1));
                if !valid || a.accel.abs() > MAX_ACCEL || a.curvature.abs() > MAX_CURVATURE {
                    continue;
                }
                if s0.speed() < 0.6 || s1.speed() < 0.6 {
                    continue;
                }
                let p = forward(&s0, a);
                let speed_err = (p.speed() - s1.speed()).abs();
                let heading_err = sim::geometry::angle_diff_abs(
                    p.vel_y.atan2(p.vel_x) as f64,
                    s1.vel_y.atan2(s1.vel_x) as f64,
                );
                assert!(
                    speed_err <= 1e-5,
                    "{name} object {o} t {t}: speed error {speed_err}"
                );
                assert!(
                    heading_err <= 1e-5,
                    "{name} object {o} t {t}: heading error {heading_err}"
                );
                checked += 1;
            }
        }
        // The README counts 1854 / 1482 such transitions.
        assert!(checked > 1000, "{name}: only {checked} transitions checked");
    }
}

#[test]
fn log_replay_has_zero_divergence_and_golden_metrics() {
    for name in CASES {
        let Some((scene, v)) = load(name) else { return };
        let cfg = RolloutConfig::default();
        let ep = rollout_batch(&[Arc::clone(&scene)], &mut LogReplayPolicy, &cfg)
            .expect("rollout")
            .remove(0);
        let lm = &v["expected"]["log_metrics"];
        let (n, log, sim) = (scene.num_objects(), &scene.log, &ep.state.sim);
        let mut z_differs = 0;
        for m in std::iter::once(&ep.initial).chain(&ep.steps) {
            let t = m.timestep;
            let ld = m[SimMetric::LogDivergence]
                .as_ref()
                .expect("log divergence");
            let ov = m[SimMetric::Overlap].as_ref().expect("overlap");
            let off = m[SimMetric::Offroad].as_ref().expect("offroad");
            for o in 0..n {
                let i = log.idx(o, t);
                assert_eq!(ld.value[o], 0.0, "{name} log divergence object {o} t {t}");
                assert_eq!(
                    sim.valid[i], log.valid[i],
                    "{name} validity object {o} t {t}"
                );
                let exp_ov = lm["overlap"]["value"][o][t].as_f64().expect("number") > 0.5;
                assert_eq!(ov.value[o] > 0.5, exp_ov, "{name} overlap object {o} t {t}");
                // Waymax carries z from the reset step, so offroad can only differ from
                // the log's where the carried z is not the logged one.
                if sim.z[i] == log.z[i] {
                    let exp_off = lm["offroad"]["value"][o][t].as_f64().expect("number") > 0.5;
                    assert_eq!(
                        off.value[o] > 0.5,
                        exp_off,
                        "{name} offroad object {o} t {t}"
                    );
                } else {
                    z_differs += 1;
                }
            }
            // The SDC is valid throughout and its z never drifts far enough to matter.
            let sdc = scene.sdc_index();
            let exp = lm["offroad"]["value"][sdc][t].as_f64().expect("number") > 0.5;
            assert_eq!(off.value[sdc] > 0.5, exp, "{name} SDC offroad t {t}");
        }
        println!("{name}: {z_differs} object-steps with carried z ≠ log z");
    }
}

#[test]
fn batched_equals_sequential() {
    let Some((a, _)) = load(CASES[0]) else { return };
    let Some((b, _)) = load(CASES[1]) else { return };
    let cfg = RolloutConfig::default();
    let scenes = [Arc::clone(&a), Arc::clone(&b), Arc::clone(&a)];
    let policies: [&mut dyn BatchPolicy; 2] =
        [&mut ExpertActionPolicy, &mut ConstantVelocityPolicy];
    for policy in policies {
        let batch = rollout_batch(&scenes, policy, &cfg).expect("batch");
        for (scene, ep) in scenes.iter().zip(&batch) {
            let seq = rollout_sequential(Arc::clone(scene), policy, &cfg).expect("sequential");
            assert_eq!(seq.state.sim, ep.state.sim);
            assert_eq!(seq.steps, ep.steps);
            assert_eq!(seq.sdc_actions, ep.sdc_actions);
        }
        assert_eq!(batch[0].state.sim, batch[2].state.sim);
    }
}

#[test]
fn first_expert_step_reproduces_log_velocity() {
    // From the reset state (= the log at step 10) the expert's bicycle action lands on
    // the log's velocity at step 11. Later steps drift: the inverse measures heading
    // change from the *log's* box yaw, which differs from the velocity heading.
    let Some((scene, _)) = load(CASES[0]) else {
        return;
    };
    let cfg = RolloutConfig {
        num_steps: 1,
        ..RolloutConfig::default()
    };
    let ep = rollout_batch(&[Arc::clone(&scene)], &mut ExpertActionPolicy, &cfg)
        .expect("rollout")
        .remove(0);
    let sdc = scene.sdc_index();
    let (got, want) = (
        ep.state.sim.kinematic(sdc, 11),
        scene.log.kinematic(sdc, 11),
    );
    assert!((got.vel_x - want.vel_x).abs() < 1e-4, "{got:?} vs {want:?}");
    assert!((got.vel_y - want.vel_y).abs() < 1e-4, "{got:?} vs {want:?}");
    // Position integrates v_t, so it is only centimetre-close.
    assert!(((got.x - want.x) as f64).hypot((got.y - want.y) as f64) < 0.2);
}

#[test]
fn sim_agents_move_as_specified() {
    let Some((scene, _)) = load(CASES[0]) else {
        return;
    };
    let cfg = RolloutConfig {
        sim_agents: SimAgents::ConstantVelocity,
        metrics: MetricSet::NONE,
        ..RolloutConfig::default()
    };
    let ep = rollout_batch(&[Arc::clone(&scene)], &mut LogReplayPolicy, &cfg)
        .expect("rollout")
        .remove(0);
    let sim = &ep.state.sim;
    let sdc = scene.sdc_index();
    for o in (0..scene.num_objects()).filter(|&o| o != sdc) {
        if !sim.valid[sim.idx(o, 10)] {
            continue;
        }
        for t in 10..90 {
            let (i, j) = (sim.idx(o, t), sim.idx(o, t + 1));
            assert!(sim.valid[j]);
            assert_eq!(sim.x[j], sim.x[i] + sim.vel_x[i] * DT);
            assert_eq!(sim.vel_x[j], sim.vel_x[i]);
            assert_eq!(sim.yaw[j], sim.yaw[i]);
        }
    }

    let cfg = RolloutConfig {
        sim_agents: SimAgents::Idm(IdmParams::default()),
        ..RolloutConfig::default()
    };
    let ep = rollout_batch(&[Arc::clone(&scene)], &mut LogReplayPolicy, &cfg)
        .expect("rollout")
        .remove(0);
    let (sim, log) = (&ep.state.sim, &scene.log);
    let controlled = cfg.sim_agents.controlled_objects(&scene);
    assert!(!controlled[sdc]);
    let mut moved_off_log = 0;
    for o in (0..scene.num_objects()).filter(|&o| o != sdc) {
        if !sim.valid[sim.idx(o, 10)] {
            continue;
        }
        let logged_yaws: Vec<f32> = (0..log.num_steps)
            .filter(|&k| log.valid[log.idx(o, k)])
            .map(|k| log.yaw[log.idx(o, k)])
            .collect();
        for t in 11..=90 {
            let i = sim.idx(o, t);
            let s = sim.kinematic(o, t);
            if !controlled[o] {
                // Objects overlapping another at step 0 are left on log replay.
                assert_eq!(s, log.kinematic(o, t), "object {o} t {t}");
                continue;
            }
            assert!(s.valid, "a controlled object valid at 10 stays valid");
            assert!(s.speed() <= 30.0 + 1e-3);
            // The heading is always the logged heading of the nearest logged point.
            assert!(
                logged_yaws.contains(&s.yaw),
                "object {o} t {t}: yaw {} is no logged yaw",
                s.yaw
            );
            let j = log.idx(o, t);
            if ((log.x[j] - sim.x[i]) as f64).hypot((log.y[j] - sim.y[i]) as f64) > 0.5 {
                moved_off_log += 1;
            }
        }
    }
    assert!(
        moved_off_log > 0,
        "IDM agents never left their log-replay positions"
    );
    // The SDC replays its log, so its divergence stays 0 whatever the agents do.
    assert!(ep
        .steps
        .iter()
        .all(|m| m[SimMetric::LogDivergence].as_ref().expect("ld").value[sdc] == 0.0));
}
