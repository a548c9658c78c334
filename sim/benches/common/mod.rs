//! Timing helpers the sim benches share: median of timed runs, per-core rates from the
//! process's on-CPU time.

use std::time::Instant;

const RUNS: usize = 5;
/// Shortest timed run (s).
const MIN_RUN_S: f64 = 0.25;

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// CPU time of this process so far (s): the sum of its threads' on-CPU time from
/// `/proc/self/task/*/schedstat` (Linux). `None` where unavailable.
pub fn cpu_seconds() -> Option<f64> {
    let mut total_ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path().join("schedstat");
        let text = std::fs::read_to_string(path).ok()?;
        total_ns += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total_ns as f64 * 1e-9)
}

/// Median scenario-steps per wall second and per CPU second of `RUNS` timed runs of
/// `f`, which simulates `steps` steps. The per-CPU-second rate is the per-core
/// throughput, robust to other processes sharing the machine.
pub fn measure(steps: usize, mut f: impl FnMut()) -> (f64, Option<f64>) {
    // Warm-up, which also sizes each run to at least MIN_RUN_S so CPU-time sampling
    // granularity does not matter.
    let t0 = Instant::now();
    f();
    let reps = ((MIN_RUN_S / t0.elapsed().as_secs_f64().max(1e-9)).ceil() as usize).max(1);
    let mut wall = Vec::with_capacity(RUNS);
    let mut cpu = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        for _ in 0..reps {
            f();
        }
        let n = (steps * reps) as f64;
        wall.push(n / t0.elapsed().as_secs_f64());
        if let (Some(c0), Some(c1)) = (c0, cpu_seconds()) {
            cpu.push(n / (c1 - c0).max(1e-9));
        }
    }
    let cpu = (cpu.len() == RUNS).then(|| median(cpu));
    (median(wall), cpu)
}
