//! `orchestrator eval` takes its batch size and bootstrap resamples from a config when one is
//! given (and says so in the report), else its defaults.

use std::path::Path;
use std::process::Command;

fn eval(data: &Path, out: &Path, config: Option<&Path>) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    cmd.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .arg("eval")
        .arg("--data")
        .arg(format!("{}/synth.tfrecord-*", data.display()))
        .arg("--out")
        .arg(out);
    if let Some(c) = config {
        cmd.arg("--config").arg(c);
    }
    let o = cmd.output().expect("the orchestrator binary starts");
    assert!(
        o.status.success(),
        "eval failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.join("report.html").exists(),
        "report.html beside report.md"
    );
    let gallery = std::fs::read_to_string(out.join("gallery/README.md")).expect("a gallery");
    assert!(
        gallery.contains("nothing to draw"),
        "no learned agent, no entry: {gallery}"
    );
    std::fs::read_to_string(out.join("report.md")).expect("report.md written")
}

#[test]
fn eval_reads_its_settings_from_a_config_when_given() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let cfg = synth::SynthConfig {
        scenarios: 6,
        seed: 4,
        ..Default::default()
    };
    synth::generate(&cfg, &data, |_| {}).expect("corpus generates");
    let report = eval(&data, &tmp.path().join("default"), None);
    assert!(
        report.contains("batches of 64, 2000 bootstrap resamples"),
        "{}",
        &report[..report.len().min(400)]
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("tests/suite-tiny.yaml")).unwrap();
    assert!(text.contains("batch_size: 32") && text.contains("bootstrap_resamples: 2000"));
    let custom = tmp.path().join("eval.yaml");
    std::fs::write(
        &custom,
        text.replace("bootstrap_resamples: 2000", "bootstrap_resamples: 37"),
    )
    .unwrap();
    let report = eval(&data, &tmp.path().join("custom"), Some(&custom));
    assert!(
        report.contains("batches of 32, 37 bootstrap resamples (from config `tiny`)"),
        "{}",
        &report[..report.len().min(400)]
    );
}
