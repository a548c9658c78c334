//! Re-runs the attempts of scenarios and prints every violation in detail:
//! `cargo run --release -p synth --example reject -- [FIRST] [COUNT] [SEED]`.
use rand::SeedableRng;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let first: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let count: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let cfg = synth::SynthConfig {
        seed: 1,
        ..Default::default()
    };
    for i in first..first + count {
        let Ok(g) = synth::generate_scenario(&cfg, i) else {
            continue;
        };
        for attempt in 0..g.attempts {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(synth::generate::scenario_seed(
                1,
                i,
                attempt as u64,
            ));
            let Ok(st) =
                synth::scene::stage(g.family, g.event, &cfg.sdc, &cfg.background, &mut rng)
            else {
                continue;
            };
            let rec = synth::record::record(st, "x".into(), &mut rng);
            let s = &rec.scenario;
            if let Some(v) = synth::checks::check(s, &rec.checked, g.event == synth::Event::None) {
                let desc = |o: usize, t: usize| {
                    let k = s.objects.idx(o, t);
                    format!(
                        "#{o}{} {:?} ({:.1},{:.1}) yaw {:.2} v ({:.1},{:.1}) {:.1}x{:.1}",
                        if o == s.sdc_index { "[SDC]" } else { "" },
                        s.objects.object_type[o],
                        s.objects.x[k],
                        s.objects.y[k],
                        s.objects.yaw[k],
                        s.objects.vel_x[k],
                        s.objects.vel_y[k],
                        s.objects.length[k],
                        s.objects.width[k]
                    )
                };
                let detail = match &v {
                    synth::checks::Violation::Overlap { step, a, b } => {
                        format!("step {step}: {} / {}", desc(*a, *step), desc(*b, *step))
                    }
                    synth::checks::Violation::Offroad { step, object } => {
                        format!("step {step}: {}", desc(*object, *step))
                    }
                    synth::checks::Violation::ActionOutOfBox { step, action } => format!(
                        "step {step}: {action:?} {} -> {}",
                        desc(s.sdc_index, *step),
                        desc(s.sdc_index, *step + 1)
                    ),
                    synth::checks::Violation::SdcInvalid { step } => {
                        format!("step {step}: {}", desc(s.sdc_index, step.saturating_sub(1)))
                    }
                };
                println!(
                    "{i:4} att {attempt} {} {} {:?}: {detail}",
                    g.family.name(),
                    g.event.name(),
                    v.label(s.sdc_index)
                );
            }
        }
    }
}
