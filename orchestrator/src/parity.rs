//! `orchestrator parity`: the same episodes and driver on the native simulator and on the
//! real Waymax, the other objects on log replay or IDM (`--sim-agents`); writes the per-step
//! and per-object differences (`parity_steps.csv`, `parity_objects.csv`) and the verdict
//! with each backend's speed (`parity.json`), prints a summary, exits 1 beyond tolerance.

use std::process::ExitCode;

use anyhow::Context;
use eval::parity::{
    run_parity, write_objects_csv, write_steps_csv, ObjectDiff, LOG_DIVERGENCE_TOL_M, POSE_TOL_M,
    VEL_TOL_MPS, YAW_TOL_RAD,
};
use eval::{EvalConfig, NativeBackend, SdcDriver, StepBackend};

use crate::cli::ParityArgs;
use crate::policy::CqlPolicy;

/// Objects listed in the printed summary, largest pose difference first.
const OBJECTS_PRINTED: usize = 5;

fn controlled_text(c: Option<bool>) -> &'static str {
    match c {
        Some(true) => "controlled",
        Some(false) => "not controlled",
        None => "control not reported",
    }
}

fn print_object(d: &ObjectDiff, backends: &[String; 2]) {
    println!(
        "  {} object {}{}: max {:.3e} m / {:.3e} rad / {:.3e} m/s over {} steps, {} validity mismatches; {} {}, {} {}{}",
        d.scenario_id,
        d.object,
        if d.is_sdc { " (SDC)" } else { "" },
        d.max_pos_m,
        d.max_yaw_rad,
        d.max_vel_mps,
        d.steps_valid,
        d.valid_mismatch_steps,
        backends[0],
        controlled_text(d.controlled[0]),
        backends[1],
        controlled_text(d.controlled[1]),
        d.first_step_beyond
            .map_or(String::new(), |t| format!("; beyond tolerance from step {t}")),
    );
}

pub fn run(args: &ParityArgs) -> anyhow::Result<ExitCode> {
    let sim_agents = args.sim_agents;
    let mut waymax =
        crate::backend::make(eval::backend::BackendKind::Waymax, args.python.as_deref())?;
    let files = womd::expand_paths(&args.data)?;
    let scenarios = crate::stages::data::sample_scenarios(&files, args.episodes, args.seed)?;
    let mut native = NativeBackend;
    let cfg = EvalConfig {
        batch_size: args.batch_size,
        seed: args.seed,
        sim_agents,
        ..EvalConfig::default()
    };
    let mut policy;
    let (driver, driver_name) = match &args.agent {
        Some(spec) => {
            let (name, dir) = spec
                .split_once('=')
                .with_context(|| format!("--agent {spec}: expected NAME=DIR"))?;
            let device = learn::device::select(args.device)?;
            let agent = learn::train::load_agent(std::path::Path::new(dir), device)
                .with_context(|| format!("loading {dir}"))?;
            policy = CqlPolicy::new(agent, name);
            (SdcDriver::Policy(&mut policy), name.to_string())
        }
        None => (args.driver.driver(), args.driver.name().to_string()),
    };
    eprintln!(
        "parity: {} episodes, driver {driver_name}, sim agents {}, batches of {}",
        scenarios.len(),
        args.sim_agents,
        args.batch_size
    );
    let report = run_parity(&scenarios, driver, &cfg, &mut native, waymax.as_mut())
        .context("running both backends")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_steps_csv(&args.out.join("parity_steps.csv"), &report.steps)?;
    write_objects_csv(
        &args.out.join("parity_objects.csv"),
        &report.objects,
        &report.backends,
    )?;
    let doc = serde_json::json!({
        "data": args.data,
        "episodes": scenarios.iter().map(|s| s.id.as_str()).collect::<Vec<_>>(),
        "seed": args.seed,
        "driver": driver_name,
        "sim_agents": args.sim_agents,
        "batch_size": args.batch_size,
        "tolerances": {"pose_m": POSE_TOL_M, "yaw_rad": YAW_TOL_RAD, "vel_mps": VEL_TOL_MPS, "log_divergence_m": LOG_DIVERGENCE_TOL_M, "flags": "exact"},
        "summary": report.summary,
        "timings": report.timings,
        "skipped": report.skipped,
        "backends": [native.describe(), waymax.describe()],
    });
    let json_path = args.out.join("parity.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    let s = &report.summary;
    println!(
        "{} episodes, {} steps compared ({} vs {})",
        s.episodes, s.steps, report.backends[0], report.backends[1]
    );
    println!(
        "pose: SDC max {:.3e} m / {:.3e} rad / {:.3e} m/s; all objects max {:.3e} m / {:.3e} rad / {:.3e} m/s; validity mismatches {}",
        s.max_sdc_pos_m,
        s.max_sdc_yaw_rad,
        s.max_sdc_vel_mps,
        s.max_pos_m,
        s.max_yaw_rad,
        s.max_vel_mps,
        s.valid_mismatches
    );
    println!(
        "metrics: overlap {} / offroad {} / kinematic_infeasibility {} object-step mismatches; log_divergence max |diff| {:.3e} m ({} validity mismatches); SDC flag mismatch at {} steps",
        s.overlap_mismatches,
        s.offroad_mismatches,
        s.kinematic_infeasibility_mismatches,
        s.max_log_divergence_abs,
        s.log_divergence_valid_mismatches,
        s.sdc_flag_mismatch_steps
    );
    let count = |c: Option<usize>| c.map_or("not reported".to_string(), |n| n.to_string());
    println!(
        "sim agents {}: objects controlled {} {} / {} {}, {} control mismatches; {} objects beyond tolerance",
        args.sim_agents,
        report.backends[0],
        count(s.controlled[0]),
        report.backends[1],
        count(s.controlled[1]),
        s.controlled_mismatches,
        s.objects_beyond_tolerance
    );
    if s.injected_controlled_objects > 0 {
        println!(
            "objects the log brings in after reset while controlled (Waymax places them at (-1, -1); reported, left out of the verdict): {}, max {:.3e} m / {:.3e} m/s",
            s.injected_controlled_objects, s.injected_max_pos_m, s.injected_max_vel_mps
        );
    }
    // Objects that differ at all, or that the sim agents control on either backend.
    let mut worst: Vec<&ObjectDiff> = report
        .objects
        .iter()
        .filter(|d| {
            d.max_pos_m > 0.0
                || d.max_vel_mps > 0.0
                || d.valid_mismatch_steps > 0
                || d.controlled.contains(&Some(true))
        })
        .collect();
    worst.sort_by(|a, b| {
        (b.beyond_tolerance(), b.max_pos_m)
            .partial_cmp(&(a.beyond_tolerance(), a.max_pos_m))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    if !worst.is_empty() {
        println!("largest per-object differences:");
        for d in worst.into_iter().take(OBJECTS_PRINTED) {
            print_object(d, &report.backends);
        }
    }
    for t in &report.timings {
        println!(
            "speed: {:<6} metrics {:<4} {:>10.1} scenario-steps/s ({:.2} s, compile {:.1} s)",
            t.backend, t.metrics, t.scenario_steps_per_s, t.seconds, t.compile_seconds
        );
    }
    for (id, why) in &report.skipped {
        println!("skipped {id}: {why}");
    }
    println!(
        "{} (pose {POSE_TOL_M:e} m, {YAW_TOL_RAD:e} rad, {VEL_TOL_MPS:e} m/s; 0/1 metrics and control exact); details in {}",
        if s.within_tolerance {
            "within tolerance"
        } else {
            "BEYOND TOLERANCE"
        },
        args.out.display()
    );
    Ok(if s.within_tolerance {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
