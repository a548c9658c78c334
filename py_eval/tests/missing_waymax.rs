//! Without Waymax in the chosen venv the backend refuses with the install instructions.

mod common;

use std::process::Command;

use py_eval::{PyEvalError, PythonChoice, WaymaxBackend};

#[test]
fn an_empty_venv_gets_the_install_message() {
    // A fresh venv of the project's Python (the embedded version) with nothing installed.
    let dir = tempfile::tempdir().unwrap();
    let venv = dir.path().join("empty-venv");
    let python = common::project_venv().venv.unwrap().join("bin/python");
    let status = Command::new(&python)
        .args(["-m", "venv", "--without-pip"])
        .arg(&venv)
        .status()
        .unwrap();
    assert!(status.success(), "{} -m venv failed", python.display());
    let choice = PythonChoice {
        venv: Some(venv.clone()),
        chosen_by: "test".into(),
    };
    let err = match WaymaxBackend::new(&choice) {
        Ok(_) => panic!("an empty venv cannot import Waymax"),
        Err(e) => e,
    };
    assert!(matches!(err, PyEvalError::MissingWaymax { .. }), "{err}");
    let msg = err.to_string();
    for needle in [
        venv.to_str().unwrap(),
        "No module named",
        "git+https://github.com/waymo-research/waymax.git",
        "unrelated placeholder",
        "--backend native",
        "default",
        "--python VENV",
        "PY_EVAL_PYTHON",
    ] {
        assert!(msg.contains(needle), "missing `{needle}` in:\n{msg}");
    }
}
