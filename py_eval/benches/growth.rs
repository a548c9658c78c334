//! The real Waymax's step cost at the sizes of the native growth bench
//! (`cargo bench -p sim --bench growth`): reset + 80 steps of `sim::grid_scene` scenes,
//! N ∈ {32, 128, 512} objects × P ∈ {5k, 20k, 80k} roadgraph points, all four metrics,
//! batch 1, through the Waymax backend's session (the code path of `orchestrator parity`'s
//! timing), compilation excluded (`compile_seconds`). One timed rollout per size after the
//! compiling one; the largest size (minutes a rollout on 2 cores) only with
//! WAYMAX_GROWTH_ALL=1. Prints ms per step, each against the smallest scene, and the
//! fitted exponents.
//!
//! Needs a venv with the real Waymax (`PY_EVAL_PYTHON`, else ./.venv); without it the
//! bench prints SKIPPED and exits.

use std::sync::Arc;
use std::time::Instant;

use eval::backend::{rollout_batch, StepBackend};
use py_eval::{PyEvalError, PythonChoice, WaymaxBackend};
use sim::grid_scene::{
    grid_scene, steady_policy, GROWTH_OBJECTS as OBJECTS, GROWTH_POINTS as POINTS,
};
use sim::metrics::MetricSet;
use sim::rollout::RolloutConfig;

/// ms per step of one rollout, compilation left out.
fn time_step(backend: &mut WaymaxBackend, n: usize, p: usize, cfg: &RolloutConfig) -> f64 {
    let scene = [Arc::new(grid_scene(n, p).expect("grid scene"))];
    let compile0 = backend.compile_seconds();
    let t0 = Instant::now();
    rollout_batch(backend, &scene, &mut steady_policy(), cfg).expect("Waymax rollout");
    let wall = t0.elapsed().as_secs_f64() - (backend.compile_seconds() - compile0);
    1e3 * wall / cfg.num_steps as f64
}

fn fit(points: &[(f64, f64)]) -> String {
    plot::log_log_slope(points).map_or("n/a".to_string(), |b| format!("{b:.2}"))
}

fn main() {
    let mut backend = match WaymaxBackend::new(&PythonChoice::resolve(None)) {
        Ok(b) => b,
        Err(e @ PyEvalError::MissingWaymax { .. }) => {
            let e = e.to_string();
            let first = e.lines().next().unwrap_or_default();
            println!("SKIPPED: needs the real Waymax (PY_EVAL_PYTHON): {first}");
            return;
        }
        Err(e) => panic!("starting the Waymax backend: {e}"),
    };
    let all = std::env::var("WAYMAX_GROWTH_ALL").is_ok_and(|v| v == "1");
    let cfg = RolloutConfig {
        metrics: MetricSet::ALL,
        ..RolloutConfig::default()
    };
    println!("real Waymax step growth: grid scenes, batch 1, all metrics, compilation excluded");
    println!(
        "{:>6} {:>7} {:>12} {:>10}",
        "N", "P", "ms/step", "÷ smallest"
    );
    let mut rows: Vec<(usize, usize, f64)> = Vec::new();
    for &p in &POINTS {
        for &n in &OBJECTS {
            if n == 512 && p == 80_000 && !all {
                println!("{n:>6} {p:>7} {:>12} (WAYMAX_GROWTH_ALL=1)", "skipped");
                continue;
            }
            // The first rollout of a shape compiles; the second is timed.
            time_step(&mut backend, n, p, &cfg);
            let ms = time_step(&mut backend, n, p, &cfg);
            let base = rows.first().map_or(ms, |r| r.2);
            println!("{n:>6} {p:>7} {ms:>12.2} {:>10.2}", ms / base);
            rows.push((n, p, ms));
        }
    }
    println!("fitted exponents (least squares of ln ms/step):");
    for &p in &POINTS {
        let pts: Vec<_> = rows
            .iter()
            .filter(|r| r.1 == p)
            .map(|r| (r.0 as f64, r.2))
            .collect();
        println!("  in N at P={p}: {}", fit(&pts));
    }
    for &n in &OBJECTS {
        let pts: Vec<_> = rows
            .iter()
            .filter(|r| r.0 == n)
            .map(|r| (r.1 as f64, r.2))
            .collect();
        println!("  in P at N={n}: {}", fit(&pts));
    }
}
