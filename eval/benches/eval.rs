//! Evaluation throughput: episodes per second (reset + 80 steps + both metric protocols)
//! with the logged expert, the expert actions through the dynamics, and a featurizing
//! zero-action observation policy (what a learned policy costs besides its inference),
//! on synthetic scenarios and the real WOMD record, single thread versus rayon.
//!
//! `cargo bench -p eval --bench eval`. Best of 3 wall-clock runs per case.

use std::path::PathBuf;
use std::time::Instant;

use eval::{evaluate, EvalConfig, ObservationPolicy, PolicyError, SdcDriver};
use features::Observation;
use womd::{ReadOptions, Scenario};

struct Zero;

impl ObservationPolicy for Zero {
    fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, PolicyError> {
        Ok(vec![[0.0, 0.0]; obs.len()])
    }
    fn name(&self) -> &str {
        "zero"
    }
}

fn best_rate(scenarios: &[Scenario], driver: &str, threads: usize) -> f64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let cfg = EvalConfig::default();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        let out = pool.install(|| {
            let mut zero = Zero;
            let d = match driver {
                "expert_log" => SdcDriver::ExpertLog,
                "expert_actions" => SdcDriver::ExpertActions,
                _ => SdcDriver::Policy(&mut zero),
            };
            evaluate(scenarios, d, &cfg).expect("evaluate")
        });
        assert_eq!(out.records.len(), 2 * scenarios.len());
        best = best.min(start.elapsed().as_secs_f64());
    }
    scenarios.len() as f64 / best
}

fn report(name: &str, scenarios: &[Scenario]) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for driver in ["expert_log", "expert_actions", "zero_policy_featurized"] {
        let one = best_rate(scenarios, driver, 1);
        let many = best_rate(scenarios, driver, cores);
        println!(
            "{name:<28} {driver:<24} 1 thread {one:>8.1} ep/s | {cores} threads {many:>8.1} ep/s | speed-up {:.2}x",
            many / one
        );
    }
}

fn main() {
    let cfg = synth::SynthConfig {
        scenarios: 32,
        seed: 5,
        ..synth::SynthConfig::default()
    };
    let synthetic: Vec<Scenario> = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).expect("synth").scenario)
        .collect();
    report("synthetic (32 scenarios)", &synthetic);

    let shared = std::env::var_os("WOMD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    let path = shared.join("data/womd/motion_data_one_scenario.tfrecord");
    if !path.exists() {
        println!("SKIPPED: real WOMD record not found at {}", path.display());
        return;
    }
    let real: Vec<Scenario> = womd::read_scenarios(&[path], ReadOptions::default())
        .map(|r| r.expect("record").1)
        .collect();
    let mut copies = Vec::new();
    for k in 0..16 {
        let mut s = real[0].clone();
        s.id = format!("{}-{k}", s.id);
        copies.push(s);
    }
    report("real WOMD (16 copies)", &copies);
}
