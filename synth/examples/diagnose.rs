//! Generates a small corpus in a temporary folder and prints the statistics report and the
//! rejection reasons: `cargo run --release -p synth --example diagnose -- [N] [SEED]`.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let cfg = synth::SynthConfig {
        scenarios: n,
        seed,
        ..Default::default()
    };
    let dir = std::env::temp_dir().join(format!("synth-diagnose-{seed}-{n}"));
    let t0 = std::time::Instant::now();
    match synth::generate(&cfg, &dir, |_| {}) {
        Ok(s) => {
            println!("{}", synth::report(&s));
            println!(
                "elapsed {:.2} s, {:.1} scenarios/s",
                t0.elapsed().as_secs_f64(),
                n as f64 / t0.elapsed().as_secs_f64()
            );
        }
        Err(e) => println!("error: {e}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}
