//! Generation throughput: scenarios per second on one worker thread (per core) and on all
//! cores, for the default event mix, shards written to a temporary folder.
//! `cargo bench -p synth --bench generate [-- N]` (default N = 400).

use std::time::Instant;

/// CPU seconds (user + system) this process has used, from /proc (Linux); None elsewhere.
/// On a shared machine wall time includes waiting for other jobs; CPU time does not.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn run(cfg: &synth::SynthConfig, threads: usize, tag: &str) -> f64 {
    let dir = std::env::temp_dir().join(format!("synth-bench-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let c0 = cpu_seconds();
    let t0 = Instant::now();
    let summary = pool
        .install(|| synth::generate(cfg, &dir, |_| {}))
        .expect("generation succeeds");
    let secs = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(c0).map(|(a, b)| a - b);
    let bytes: u64 = summary
        .shards
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let _ = std::fs::remove_dir_all(&dir);
    let rate = cfg.scenarios as f64 / secs;
    println!(
        "{tag:>10}: {threads} thread(s), {} scenarios in {secs:.2} s wall = {rate:.1} scenarios/s ({:.1} per thread); {} ; {:.2} attempts/scenario, {:.1} MB written",
        cfg.scenarios,
        rate / threads as f64,
        cpu.map_or("CPU time unavailable".to_string(), |c| format!(
            "{c:.2} CPU-s = {:.1} scenarios per CPU-second",
            cfg.scenarios as f64 / c
        )),
        summary.attempts as f64 / cfg.scenarios as f64,
        bytes as f64 / 1e6
    );
    rate
}

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(400);
    let cfg = synth::SynthConfig {
        scenarios: n,
        seed: 1,
        ..Default::default()
    };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let one = run(&cfg, 1, "one-core");
    let all = run(&cfg, cores, "all-cores");
    println!(
        "speed-up on {cores} cores: {:.2}x (baseline: one core, same run)",
        all / one
    );
}
