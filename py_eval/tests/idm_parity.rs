//! Reactive traffic against the real Waymax: the native `idm` sim agents and Waymax's
//! own `IDMRoutePolicy` (through the Waymax backend) roll the same episodes out, and
//! `eval::parity` compares every object at every step (pose, speed, validity, which
//! objects are controlled), on the real WOMD records and on synthetic scenes.
//!
//! Needs a venv with Waymax (`--python`'s default chain: `PY_EVAL_PYTHON`, else the
//! project `.venv`); without Waymax there (CI), or without the shared records, each test
//! prints a SKIPPED line and passes.

use std::path::PathBuf;

use eval::parity::{run_parity, ParityReport};
use eval::{EvalConfig, NativeBackend, SdcDriver, SimAgentsChoice};
use py_eval::{PyEvalError, PythonChoice, WaymaxBackend};
use womd::{read_scenarios, ReadOptions, Scenario};

/// The Waymax backend, or `None` after a SKIPPED line when Waymax is not importable.
fn waymax() -> Option<WaymaxBackend> {
    let choice = PythonChoice::resolve(None);
    match WaymaxBackend::new(&choice) {
        Ok(b) => Some(b),
        Err(e @ PyEvalError::MissingWaymax { .. }) => {
            let first = e.to_string();
            let first = first.lines().next().unwrap_or_default();
            println!(
                "SKIPPED: IDM parity needs the real Waymax; set PY_EVAL_PYTHON to a venv with it \
                 (docs/waymax-backend.md). {first}"
            );
            None
        }
        Err(e) => panic!("starting the Waymax backend: {e}"),
    }
}

fn shared_dir() -> PathBuf {
    match std::env::var_os("WOMD_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    }
}

/// The real records of the shared data, or `None` after a SKIPPED line.
fn real_scenarios() -> Option<Vec<Scenario>> {
    let mut out = Vec::new();
    for name in [
        "motion_data_one_example.tfrecord",
        "motion_data_one_scenario.tfrecord",
    ] {
        let p = shared_dir().join("data/womd").join(name);
        if !p.exists() {
            println!(
                "SKIPPED: real WOMD record {name} not found at {}",
                p.display()
            );
            return None;
        }
        for item in read_scenarios(std::slice::from_ref(&p), ReadOptions::default()) {
            let (_, s) = item.unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
            out.push(s);
        }
    }
    Some(out)
}

fn synthetic_scenarios(n: usize) -> Vec<Scenario> {
    let cfg = synth::SynthConfig {
        scenarios: n,
        seed: 0,
        ..synth::SynthConfig::default()
    };
    (0..n)
        .map(|i| synth::generate_scenario(&cfg, i).unwrap().scenario)
        .collect()
}

fn idm_parity(
    scenarios: &[Scenario],
    driver: SdcDriver,
    waymax: &mut WaymaxBackend,
) -> ParityReport {
    let cfg = EvalConfig {
        sim_agents: SimAgentsChoice::Idm,
        batch_size: scenarios.len(),
        ..EvalConfig::default()
    };
    run_parity(scenarios, driver, &cfg, &mut NativeBackend, waymax).unwrap()
}

/// Asserts the verdict, printing the objects beyond tolerance first.
fn assert_within(r: &ParityReport, what: &str) {
    let s = &r.summary;
    println!(
        "{what}: {} episodes, controlled native {:?} / waymax {:?}, max {:.3e} m / {:.3e} rad / {:.3e} m/s, {} validity mismatches",
        s.episodes, s.controlled[0], s.controlled[1], s.max_pos_m, s.max_yaw_rad, s.max_vel_mps, s.valid_mismatches
    );
    println!(
        "  injected while controlled (Waymax puts them at (-1, -1), left out): {} objects, max {:.3e} m / {:.3e} m/s",
        s.injected_controlled_objects, s.injected_max_pos_m, s.injected_max_vel_mps
    );
    for d in r.objects.iter().filter(|d| d.beyond_tolerance()) {
        println!(
            "  {} object {}: {:.3e} m / {:.3e} rad / {:.3e} m/s, {} validity mismatches, controlled {:?}, from step {:?}",
            d.scenario_id, d.object, d.max_pos_m, d.max_yaw_rad, d.max_vel_mps,
            d.valid_mismatch_steps, d.controlled, d.first_step_beyond
        );
    }
    assert_eq!(
        s.controlled_mismatches, 0,
        "{what}: the backends control different objects"
    );
    assert!(
        s.controlled[0].unwrap_or(0) > 0,
        "{what}: no object controlled"
    );
    assert!(s.within_tolerance, "{what}: beyond tolerance: {s:?}");
}

#[test]
fn native_idm_matches_waymax() {
    let Some(mut waymax) = waymax() else {
        return;
    };
    if let Some(real) = real_scenarios() {
        for (driver, name) in [
            (SdcDriver::ExpertActions, "expert_actions"),
            (SdcDriver::ExpertLog, "expert_log"),
        ] {
            let r = idm_parity(&real, driver, &mut waymax);
            assert_within(&r, &format!("real records, {name}"));
        }
    }
    let synthetic = synthetic_scenarios(4);
    for (driver, name) in [
        (SdcDriver::ConstantVelocity, "constant_velocity"),
        (SdcDriver::ExpertLog, "expert_log"),
    ] {
        let r = idm_parity(&synthetic, driver, &mut waymax);
        assert_within(&r, &format!("synthetic, {name}"));
    }
}
