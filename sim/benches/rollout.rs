//! Rollout throughput on the real WOMD tf.Example sample (128 objects, 20,000
//! roadgraph points): reset + 80 steps, SDC on the bicycle model (the golden "smooth"
//! actions), others on log replay, with all four metrics on every object each step.
//! Prints scenario-steps/s single-threaded and for a rayon batch, beside the recorded
//! real-Waymax figure (docs/waymax-semantics.md: 10 scenario-steps/s with overlap +
//! offroad on all objects, CPU, 2 cores).
//!
//! Run: `cargo bench -p sim --bench rollout` (WOMD_SHARED overrides ../shared).

use std::path::PathBuf;
use std::sync::Arc;

mod common;

use common::measure;
use sim::agents::idm::IdmParams;
use sim::agents::{ScriptedPolicy, SimAgents};
use sim::convert::{scene_from_scenario, ConvertOptions};
use sim::dynamics::Action;
use sim::metrics::{MetricSet, SimMetric};
use sim::rollout::{rollout_batch, rollout_sequential, RolloutConfig};
use sim::state::Scene;

/// Real Waymax on the same scenario with overlap + offroad, batch 1 and 16.
const WAYMAX_STEPS_PER_S_METRICS: f64 = 10.0;
/// Real Waymax without metrics, batch 1.
const WAYMAX_STEPS_PER_S_NONE_B1: f64 = 66_000.0;
/// Real Waymax without metrics, batch 16.
const WAYMAX_STEPS_PER_S_NONE_B16: f64 = 32_000.0;

fn shared_dir() -> PathBuf {
    std::env::var_os("WOMD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"))
}

/// The scene of the tf.Example record via the womd decoder, else the golden inputs.
fn load_scene() -> Option<(Scene, &'static str)> {
    let shared = shared_dir();
    let rec = shared.join("data/womd/motion_data_one_example.tfrecord");
    if rec.exists() {
        let mut reader = womd::read_scenarios(&[rec], womd::ReadOptions::default());
        if let Some(Ok((_, s))) = reader.next() {
            if let Ok(scene) = scene_from_scenario(&s, &ConvertOptions::default()) {
                return Some((scene, "decoded tf.Example record"));
            }
        }
    }
    let golden = shared.join("golden/womd_example_log.json");
    sim::golden::inputs::scene_from_golden_file(&golden)
        .ok()
        .map(|s| (s, "golden JSON inputs"))
}

fn smooth_policy() -> ScriptedPolicy {
    ScriptedPolicy {
        actions: (0..80)
            .map(|k| Action {
                accel: (1.5 * (0.1 * k as f64).sin()) as f32,
                curvature: (0.02 * (0.07 * k as f64).cos()) as f32,
            })
            .collect(),
        start_timestep: 10,
    }
}

/// Prints one configuration: batch 1 on one thread, then rayon batches of 16 and 64.
fn bench_config(scene: &Arc<Scene>, label: &str, cfg: &RolloutConfig, waymax: [Option<f64>; 2]) {
    let ratio = |v: f64, w: Option<f64>| w.map_or("n/a".to_string(), |w| format!("{:.0}x", v / w));
    let (single, single_cpu) = measure(cfg.num_steps, || {
        let mut p = smooth_policy();
        rollout_sequential(Arc::clone(scene), &mut p, cfg).expect("rollout");
    });
    println!(
        "{:<44} {:>12.0} {:>14} {:>12}",
        format!("batch 1, 1 thread, {label}"),
        single,
        cpu_str(single_cpu),
        ratio(single, waymax[0])
    );
    for batch in [16usize, 64] {
        let scenes: Vec<Arc<Scene>> = (0..batch).map(|_| Arc::clone(scene)).collect();
        let (total, total_cpu) = measure(batch * cfg.num_steps, || {
            let mut p = smooth_policy();
            rollout_batch(&scenes, &mut p, cfg).expect("rollout");
        });
        println!(
            "{:<44} {:>12.0} {:>14} {:>12}",
            format!("batch {batch}, rayon, {label}"),
            total,
            cpu_str(total_cpu),
            ratio(total, if batch == 16 { waymax[1] } else { None })
        );
    }
}

fn cpu_str(c: Option<f64>) -> String {
    c.map_or("n/a".to_string(), |c| format!("{c:.0}"))
}

fn main() {
    let Some((scene, source)) = load_scene() else {
        println!(
            "SKIPPED: no WOMD sample or golden file under {}",
            shared_dir().display()
        );
        return;
    };
    let scene = Arc::new(scene);
    let threads = rayon::current_num_threads();
    println!(
        "sim rollout bench: {} objects, {} roadgraph points ({} road-edge candidates), from {source}; rayon threads {threads}",
        scene.num_objects(),
        scene.roadgraph.len(),
        scene.road_edges.num_candidates()
    );
    println!(
        "{:<44} {:>12} {:>14} {:>12}",
        "configuration", "steps/s", "steps/CPU-s", "vs Waymax"
    );
    for (label, metrics, waymax) in [
        (
            "all 4 metrics, every object",
            MetricSet::ALL,
            [Some(WAYMAX_STEPS_PER_S_METRICS); 2],
        ),
        (
            "offroad only",
            MetricSet::of(&[SimMetric::Offroad]),
            [None, None],
        ),
        (
            "overlap only",
            MetricSet::of(&[SimMetric::Overlap]),
            [None, None],
        ),
        (
            "no metrics",
            MetricSet::NONE,
            [
                Some(WAYMAX_STEPS_PER_S_NONE_B1),
                Some(WAYMAX_STEPS_PER_S_NONE_B16),
            ],
        ),
    ] {
        let cfg = RolloutConfig {
            metrics,
            ..RolloutConfig::default()
        };
        bench_config(&scene, label, &cfg, waymax);
    }
    // IDM traffic against log replay in the same run (what the IDM sensitivity evaluation
    // adds per step): the leader search runs for every controlled object.
    let mut replay = None;
    for (label, sim_agents) in [
        ("log replay, no metrics", SimAgents::LogReplay),
        (
            "IDM sim agents, no metrics",
            SimAgents::Idm(IdmParams::default()),
        ),
    ] {
        let cfg = RolloutConfig {
            metrics: MetricSet::NONE,
            sim_agents,
            ..RolloutConfig::default()
        };
        let (single, single_cpu) = measure(cfg.num_steps, || {
            let mut p = smooth_policy();
            rollout_sequential(Arc::clone(&scene), &mut p, &cfg).expect("rollout");
        });
        let base = *replay.get_or_insert(single);
        println!(
            "{:<44} {:>12.0} {:>14} {:>12}",
            format!("batch 1, 1 thread, {label}"),
            single,
            cpu_str(single_cpu),
            format!("{:.3}x replay", single / base)
        );
    }
    println!("steps/s = wall clock; steps/CPU-s = per-core rate (process CPU time); vs Waymax = wall steps/s over the real-Waymax figure (IDM rows: over log replay in this run)");
    println!(
        "real Waymax (docs/waymax-semantics.md, jax 0.10.2, CPU 2 cores): {WAYMAX_STEPS_PER_S_METRICS} scenario-steps/s with overlap + offroad (batch 1 and 16), {WAYMAX_STEPS_PER_S_NONE_B1} / {WAYMAX_STEPS_PER_S_NONE_B16} without metrics (batch 1 / 16)"
    );
}
