//! Re-runs the attempts of scenarios and prints every rejection in detail:
//! `cargo run --release -p synth --example reject -- [FIRST] [COUNT] [SEED]`.
fn main() -> Result<(), synth::SynthError> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: u64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let (first, count) = (arg(1, 0) as usize, arg(2, 10) as usize);
    let cfg = synth::SynthConfig {
        seed: arg(3, 1),
        ..Default::default()
    };
    for i in first..first + count {
        for r in synth::rejections(&cfg, i)? {
            let detail = if r.detail.is_empty() {
                String::new()
            } else {
                format!(": {}", r.detail)
            };
            println!("{i:4} attempt {} {}{detail}", r.attempt, r.label);
        }
    }
    Ok(())
}
