//! Rendering speed: an 80-step episode as a GIF (every frame drawn and encoded) beside the
//! 6-frame filmstrip of the same episode, for one panel and for three compared drivers, on
//! a synthetic event scene and, when `../shared/data/womd/` is there, a real WOMD scene.
//! One thread (drawing is sequential). Prints milliseconds (median of the repeats) and the
//! animation's ratio to the filmstrip measured in the same run.
//!
//! `cargo bench -p render --bench render` (`RENDER_OUT=DIR` keeps the pictures)

use std::path::PathBuf;
use std::time::Instant;

use eval::{evaluate, EvalConfig, Rollout, SdcDriver};
use render::{default_steps, write_filmstrip, write_gif, Episode, Options, Panel};

const REPEATS: usize = 7;

fn rollouts(scenario: &womd::Scenario) -> Vec<Rollout> {
    let cfg = EvalConfig {
        keep_rollouts: vec![scenario.id.clone()],
        ..EvalConfig::default()
    };
    let mut out = Vec::new();
    for driver in [
        SdcDriver::ConstantVelocity,
        SdcDriver::ExpertLog,
        SdcDriver::ExpertActions,
    ] {
        let mut r = evaluate(std::slice::from_ref(scenario), driver, &cfg).expect("evaluate");
        out.push(r.rollouts.remove(0));
    }
    out
}

fn median_ms(mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[REPEATS / 2]
}

fn bench(name: &str, scenario: &womd::Scenario, dir: &std::path::Path) {
    let rs = rollouts(scenario);
    let labels = ["constant_velocity", "expert_log", "expert_actions"];
    for n in [1, 3] {
        let panels: Vec<Panel> = rs[..n]
            .iter()
            .zip(labels)
            .map(|(rollout, label)| Panel { rollout, label })
            .collect();
        let gif = dir.join(format!("{name}-{n}.gif"));
        let png = dir.join(format!("{name}-{n}.png"));
        let mut bytes = 0;
        let anim = median_ms(|| {
            let mut ep = Episode::new(&panels, None, Options::default()).expect("episode");
            bytes = write_gif(&gif, &mut ep).expect("gif").bytes;
        });
        let strip = median_ms(|| {
            let mut ep = Episode::new(&panels, None, Options::default()).expect("episode");
            let steps = default_steps(rs[0].sim.num_steps, 6);
            write_filmstrip(&png, &mut ep, &steps).expect("filmstrip");
        });
        println!(
            "{name:<10} panels {n}: animation (80 frames) {anim:7.1} ms, {:6.1} KB; filmstrip (6 frames) {strip:6.1} ms; ratio {:5.2}; budget 1,000 ms: {}",
            bytes as f64 / 1e3,
            anim / strip,
            if anim <= 1000.0 { "met" } else { "MISSED" }
        );
    }
}

fn main() {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .ok();
    // RENDER_OUT=DIR keeps the pictures to look at.
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir =
        std::env::var_os("RENDER_OUT").map_or_else(|| tmp.path().to_path_buf(), PathBuf::from);
    std::fs::create_dir_all(&dir).expect("output folder");
    let cfg = synth::SynthConfig {
        scenarios: 40,
        seed: 11,
        ..synth::SynthConfig::default()
    };
    let event = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).expect("synth"))
        .find(|g| g.event != synth::Event::None)
        .expect("an event scenario");
    bench("synthetic", &event.scenario, &dir);
    let shared = std::env::var_os("WOMD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    let real = shared.join("data/womd");
    match womd::expand_paths(&[real.display().to_string()]) {
        Ok(files) if !files.is_empty() => {
            let scenario = womd::read_scenarios(&files, womd::ReadOptions::default())
                .filter_map(|r| r.ok().map(|(_, s)| s))
                .find(|s| s.num_steps() == eval::episode::SCENARIO_STEPS)
                .expect("a 91-step real scenario");
            bench("real WOMD", &scenario, &dir);
        }
        _ => println!("SKIPPED: real WOMD records not found at {}", real.display()),
    }
}
