//! A venv of another Python version is refused with both versions named (its own test
//! binary: the interpreter starts once per process).

use py_eval::{PyEvalError, PythonChoice, WaymaxBackend};

#[test]
fn a_venv_of_another_python_version_is_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("lib/python2.7/site-packages")).unwrap();
    let choice = PythonChoice {
        venv: Some(dir.path().to_path_buf()),
        chosen_by: "test".into(),
    };
    let err = WaymaxBackend::new(&choice).err().expect("must fail");
    assert!(matches!(err, PyEvalError::Venv { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("python2.7") && msg.contains("embeds Python 3."),
        "{msg}"
    );
}
