//! Aggregate CQL updates per second of the arrangements a suite can train its runs in, on the
//! same machine and in one process: one run using every libtorch thread, against K runs side
//! by side on K OS threads with one libtorch thread each (`learn::parallel_runs`). Rounds
//! alternate between the arrangements so both see the same machine load.
//!
//!     cargo bench -p learn --bench arrangement [-- PRESET BATCH UPDATES ROUNDS]
//!
//! Defaults: preset `cpu-small`, batch 256, 3 rounds of 20 timed updates per run.

use std::time::Instant;

use learn::{Batch, Cql, CqlConfig, ObsShape};

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let preset = args.first().cloned().unwrap_or_else(|| "cpu-small".into());
    let batch: i64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let updates: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let rounds: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    learn::device::reproducible_math();
    let threads = tch::get_num_threads().max(1) as usize;
    let mut config = CqlConfig::preset(&preset).expect("preset");
    config.batch_size = batch as usize;
    let shape = ObsShape::default();
    println!(
        "preset {preset}, batch {batch}, {rounds} rounds of {updates} timed updates per run, \
         {threads} libtorch threads"
    );
    let make = |seed: u64| {
        tch::manual_seed(seed as i64);
        let data = Batch::random(batch, &shape, tch::Device::Cpu);
        let mut agent = Cql::new(config.clone(), shape, seed, tch::Device::Cpu).expect("agent");
        agent.update(&data).expect("warm-up update");
        (agent, data)
    };
    let mut one = make(0);
    let mut side: Vec<_> = (0..threads as u64).map(|s| make(s + 1)).collect();
    let (mut best_one, mut best_side) = (0.0f64, 0.0f64);
    for round in 0..rounds {
        tch::set_num_threads(threads as i32);
        let start = Instant::now();
        for _ in 0..updates {
            one.0.update(&one.1).expect("update");
        }
        let rate_one = updates as f64 / start.elapsed().as_secs_f64();
        let start = Instant::now();
        learn::parallel_runs(&mut side, |_, (agent, data)| {
            for _ in 0..updates {
                agent.update(data).expect("update");
            }
        });
        let rate_side = (updates * threads) as f64 / start.elapsed().as_secs_f64();
        println!(
            "round {round}: one run × {threads} threads {rate_one:7.2} updates/s; \
             {threads} runs × 1 thread {rate_side:7.2} updates/s (aggregate), ratio {:.2}",
            rate_side / rate_one
        );
        best_one = best_one.max(rate_one);
        best_side = best_side.max(rate_side);
    }
    println!("one run (best round):      {best_one:7.2} updates/s");
    println!("{threads} runs side by side (best): {best_side:7.2} updates/s");
    println!("ratio side by side / one run: {:.2}", best_side / best_one);
}
