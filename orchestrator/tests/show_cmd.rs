//! `orchestrator show` end to end: a synthetic event scene (labels found beside the data,
//! the actor ringed) and a real WOMD scene, each with `--compare`; the GIF decodes to one
//! frame per simulated step, and the filmstrip and MCAP logs are written beside it.

use std::path::Path;
use std::process::Command;

fn show(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .arg("show")
        .args(args)
        .output()
        .expect("the orchestrator binary starts");
    assert!(
        o.status.success(),
        "show failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn frames(gif: &Path) -> Vec<render::canvas::Canvas> {
    render::decode::composite_frames(&std::fs::read(gif).unwrap()).unwrap()
}

#[test]
fn show_draws_a_synthetic_event_scene_with_its_actor_and_a_compared_driver() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let cfg = synth::SynthConfig {
        scenarios: 12,
        seed: 11,
        ..Default::default()
    };
    synth::generate(&cfg, &data, |_| {}).expect("corpus generates");
    let labels = std::fs::read_to_string(data.join("events.csv")).unwrap();
    let id = labels
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f[2] != "none")
        .map(|f| f[0].to_string())
        .expect("an event scenario");
    let out = tmp.path().join("pics/episode.gif");
    let printed = show(&[
        "--data",
        data.to_str().unwrap(),
        "--scenario",
        &id,
        "--agent",
        "constant_velocity",
        "--compare",
        "expert_log",
        "--mcap",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        printed.contains("constant_velocity: study collision"),
        "{printed}"
    );
    assert!(printed.contains("80 frames"), "{printed}");
    let f = frames(&out);
    assert_eq!(f.len(), 80);
    let size = render::Options::default().map_px;
    assert!(f[0].width > 2 * size, "two panels side by side");
    assert!(
        f.iter()
            .any(|fr| fr.pixels.contains(&render::palette::EVENT)),
        "the labelled event's actor is ringed"
    );
    assert!(tmp.path().join("pics/episode-filmstrip.png").exists());
    for log in [
        "episode-0-constant-velocity.mcap",
        "episode-1-expert-log.mcap",
    ] {
        let bytes = std::fs::read(tmp.path().join("pics").join(log)).unwrap();
        let messages = mcap::MessageStream::new(&bytes).unwrap().count();
        assert!(messages > 91, "{log}: {messages} messages");
    }
    // A scenario the data lacks is named in the error.
    let o = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args([
            "show",
            "--data",
            data.to_str().unwrap(),
            "--scenario",
            "nope",
            "--agent",
            "expert_log",
        ])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("scenario nope"));
}

#[test]
fn show_draws_a_real_womd_scene() {
    let Some(record) =
        features::testing::shared_file("data/womd/motion_data_one_scenario.tfrecord")
    else {
        return;
    };
    let files = vec![record.clone()];
    let scenario = womd::read_scenarios(&files, womd::ReadOptions::default())
        .next()
        .unwrap()
        .unwrap()
        .1;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("real.gif");
    show(&[
        "--data",
        record.to_str().unwrap(),
        "--scenario",
        &scenario.id,
        "--agent",
        "expert_log",
        "--compare",
        "constant_velocity",
        "--out",
        out.to_str().unwrap(),
    ]);
    let f = frames(&out);
    assert_eq!(f.len(), 80);
    assert!(f[0].pixels.contains(&render::palette::ROAD_EDGE));
}
