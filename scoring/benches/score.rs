//! Scoring throughput, single thread.
//!
//! `cargo bench -p scoring --bench score` prints, for the heuristic, scenarios and
//! transitions scored per second on the real WOMD scenario (when `../shared` has it) and
//! on synthetic scenarios, next to the same scoring with the spatial grid disabled (one
//! cell = brute-force nearest-segment search) as the baseline ratio; for rarity and the
//! ensemble, nanoseconds per transition over a synthetic-sized action set, next to a sort
//! of the same number of floats (the quantile's own floor). Times are the thread's on-CPU
//! time from `/proc/thread-self/schedstat` (wall time on a shared machine is noisier).

use std::hint::black_box;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scoring::heuristic::{score_scenario, HeuristicConfig};
use scoring::rarity::actions_from_scenario;
use scoring::*;
use womd::Scenario;

/// This thread's on-CPU nanoseconds (falls back to wall time where schedstat is missing).
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or_else(|| {
            static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
            START.get_or_init(Instant::now).elapsed().as_nanos() as u64
        })
}

/// Seconds per call of `f`, repeated for about `secs` of CPU time (at least 3 calls).
fn per_call<F: FnMut()>(secs: f64, mut f: F) -> f64 {
    f();
    let t0 = cpu_ns();
    let mut n = 0u64;
    while n < 3 || ((cpu_ns() - t0) as f64) < secs * 1e9 {
        f();
        n += 1;
    }
    (cpu_ns() - t0) as f64 / 1e9 / n as f64
}

fn real_scenario() -> Option<Scenario> {
    features::testing::shared_file("data/womd/motion_data_one_scenario.tfrecord")
        .map(|path| features::testing::read_one(&path))
}

fn heuristic_line(label: &str, scenarios: &[Scenario]) {
    let grid = HeuristicConfig::default();
    let brute = HeuristicConfig {
        grid_cell_m: 1e7,
        ..Default::default()
    };
    let steps: usize = scenarios.iter().map(|s| s.num_steps()).sum();
    let run = |cfg: &HeuristicConfig| {
        per_call(2.0, || {
            for s in scenarios {
                black_box(score_scenario(black_box(s), cfg).ok());
            }
        })
    };
    let (tg, tb) = (run(&grid), run(&brute));
    let per = scenarios.len() as f64;
    println!(
        "heuristic {label}: {:.3} ms/scenario = {:.0} scenarios/s = {:.0} steps/s; brute force {:.3} ms/scenario; grid = {:.1}x brute force",
        1e3 * tg / per,
        per / tg,
        steps as f64 / tg,
        1e3 * tb / per,
        tb / tg
    );
}

fn main() {
    if let Some(s) = real_scenario() {
        let segs = s.map_features.iter().map(|f| f.points.len()).sum::<usize>();
        heuristic_line(
            &format!(
                "real WOMD {} ({} objects, {} map points)",
                s.id, s.objects.num_objects, segs
            ),
            std::slice::from_ref(&s),
        );
    }
    let cfg = synth::SynthConfig {
        scenarios: 24,
        seed: 11,
        ..Default::default()
    };
    let synth: Vec<Scenario> = (0..cfg.scenarios)
        .filter_map(|i| synth::generate_scenario(&cfg, i).ok().map(|g| g.scenario))
        .collect();
    let objs = synth.iter().map(|s| s.objects.num_objects).sum::<usize>() / synth.len().max(1);
    let pts = synth
        .iter()
        .map(|s| s.map_features.iter().map(|f| f.points.len()).sum::<usize>())
        .sum::<usize>()
        / synth.len().max(1);
    heuristic_line(
        &format!(
            "{} synthetic (mean {objs} objects, {pts} map points)",
            synth.len()
        ),
        &synth,
    );

    // Rarity and ensemble: the synthetic corpus' actions replicated under fresh keys to 200k rows.
    let base: Vec<ActionRow> = synth
        .iter()
        .flat_map(|s| actions_from_scenario(s).unwrap_or_default())
        .collect();
    let copies = 200_000 / base.len().max(1) + 1;
    let mut keys = TransitionKeys::new();
    let mut actions = Vec::with_capacity(copies * base.len());
    for c in 0..copies {
        for s in &synth {
            let steps = scoring::keys::sdc_transition_steps(s).unwrap_or_default();
            let id = format!("{}-{c}", s.id);
            keys.insert(&id, c % 5 != 0, steps).ok();
        }
        actions.extend(base.iter().map(|a| ActionRow {
            scenario_id: format!("{}-{c}", a.scenario_id),
            t: a.t,
            action: a.action,
        }));
    }
    let n = actions.len();
    let tr = per_call(3.0, || {
        black_box(score_rarity(&actions, &keys, &RarityConfig::default()).ok());
    });
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let floats: Vec<f64> = (0..n).map(|_| rng.gen()).collect();
    let ts = per_call(1.0, || {
        let mut v = floats.clone();
        v.sort_by(f64::total_cmp);
        black_box(v);
    });
    println!(
        "rarity: {n} transitions in {:.1} ms = {:.0} ns/transition ({:.2} M transitions/s); sort of {n} f64 = {:.0} ns/element; rarity = {:.1}x the sort",
        1e3 * tr,
        1e9 * tr / n as f64,
        n as f64 / tr / 1e6,
        1e9 * ts / n as f64,
        tr / ts
    );
    let rows: Vec<(String, usize)> = actions
        .iter()
        .map(|a| (a.scenario_id.clone(), a.t))
        .collect();
    let preds = ScoutPredictions {
        rows,
        num_scouts: 5,
        actions: (0..5 * n * 2).map(|_| rng.gen_range(-1.0..1.0)).collect(),
    };
    let te = per_call(3.0, || {
        black_box(score_ensemble(&preds, &keys, None, &EnsembleConfig::default()).ok());
    });
    println!(
        "ensemble (K = 5): {:.0} ns/transition ({:.2} M transitions/s) = {:.1}x the sort",
        1e9 * te / n as f64,
        n as f64 / te / 1e6,
        te / ts
    );
}
