//! The realism table of an in-memory default corpus against real WOMD files, printed (the
//! quick loop while calibrating; `orchestrator realism` writes the full report):
//! `cargo run --release -p synth --example realism -- N SEED REAL_FILE...`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let files = womd::expand_paths(args.get(3..).unwrap_or(&[])).expect("real files resolve");
    let real: Vec<_> = womd::read_scenarios(&files, womd::ReadOptions::default())
        .map(|r| synth::realism::ScenarioStats::of(&r.expect("real record decodes").1))
        .collect();
    let cfg = synth::SynthConfig {
        scenarios: n,
        seed,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let synthetic = synth::realism::synthetic_stats(&cfg).expect("generation succeeds");
    eprintln!(
        "{n} scenarios generated and measured in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    print!(
        "{}",
        synth::realism::markdown(&synth::realism::table(&synthetic, &real))
    );
}
