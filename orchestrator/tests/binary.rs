//! The binary runs as built: its run path finds libtorch and libpython, so a shell that never
//! sourced `scripts/setup.sh` can start it.

use std::process::Command;

#[test]
fn runs_without_the_setup_environment() {
    let out = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .arg("--help")
        .env_remove("LD_LIBRARY_PATH")
        .env_remove("LIBTORCH_USE_PYTORCH")
        .env_remove("PYO3_PYTHON")
        .output()
        .expect("the orchestrator binary starts");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "--help without LD_LIBRARY_PATH failed: {stderr}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("run-suite"));
}

#[test]
fn train_refuses_an_unknown_agent_before_any_stage_runs() {
    let work = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .args([
            "train",
            "--agent",
            "CQL-X",
            "--config",
            "tests/suite-tiny.yaml",
            "--work-dir",
        ])
        .arg(work.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("unknown agent `CQL-X`") && stderr.contains("CQL-ARS"),
        "{stderr}"
    );
    let written: Vec<_> = std::fs::read_dir(work.path()).unwrap().collect();
    assert!(written.is_empty(), "nothing is written: {written:?}");
}
