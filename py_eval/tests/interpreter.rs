//! The embedded interpreter starts with the chosen venv's packages, reports them, and
//! Python errors come back as Rust errors carrying the Python traceback.

mod common;

use std::path::Path;
use std::sync::Arc;

use py_eval::backend::python_sizes;
use py_eval::interpreter::{start, PYTHON_SOURCE_DIR};
use py_eval::PyEvalError;

fn canonical(p: &str) -> std::path::PathBuf {
    Path::new(p).canonicalize().unwrap_or_else(|_| p.into())
}

#[test]
fn starts_with_the_chosen_venv_and_reports_it() {
    let choice = common::project_venv();
    let bridge = start(&choice).expect("interpreter starts");
    let r = &bridge.report;
    assert!(r.python_version.starts_with("3."), "{}", r.python_version);
    // The venv's site-packages for the embedded version is first on sys.path.
    let venv = choice.venv.as_ref().unwrap().canonicalize().unwrap();
    assert_eq!(r.site_packages.len(), 1);
    assert!(
        canonical(&r.site_packages[0]).starts_with(&venv),
        "{:?}",
        r.site_packages
    );
    // numpy is imported from that venv (setup.sh installs it there), not the base interpreter.
    let numpy = &r.packages["numpy"];
    let file = numpy.file.as_deref().expect("numpy imports");
    assert!(canonical(file).starts_with(&venv), "numpy from {file}");
    assert!(numpy
        .version
        .as_deref()
        .is_some_and(|v| v.starts_with(|c: char| c.is_ascii_digit())));
    // The Python half comes from this source tree.
    assert!(canonical(&r.py_eval_file).starts_with(canonical(PYTHON_SOURCE_DIR)));
    assert!(
        r.libpython
            .as_deref()
            .is_some_and(|p| p.contains("libpython3")),
        "{:?}",
        r.libpython
    );
    let line = r.line();
    assert!(
        line.contains("numpy") && line.contains(&r.site_packages[0]),
        "{line}"
    );
    // Starting again with the same choice reuses it; another choice is refused.
    assert!(std::ptr::eq(start(&choice).unwrap(), bridge));
    let other = py_eval::PythonChoice {
        venv: Some("/nonexistent-venv".into()),
        chosen_by: "test".into(),
    };
    assert!(matches!(
        start(&other),
        Err(PyEvalError::AlreadyStarted { .. })
    ));
}

#[test]
fn python_sees_the_arrays_with_waymax_dtypes_and_shapes() {
    let scene = common::synthetic_scene();
    let sizes = python_sizes(&common::project_venv(), &[scene.clone(), scene]).unwrap();
    let got: Vec<(String, usize)> = sizes.into_iter().collect();
    let want: Vec<(String, usize)> = [("B", 2), ("L", 16), ("N", 128), ("P", 20_000), ("T", 91)]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    assert_eq!(got, want);
}

#[test]
fn python_errors_carry_the_traceback() {
    let scene = common::synthetic_scene();
    let mut broken = (*scene).clone();
    broken.metadata.is_sdc.iter_mut().for_each(|b| *b = false);
    let err = python_sizes(&common::project_venv(), &[scene, Arc::new(broken)]).unwrap_err();
    let PyEvalError::Python {
        context,
        message,
        traceback,
    } = &err
    else {
        panic!("expected a Python error, got {err}");
    };
    assert!(context.contains("checking the scene arrays"), "{context}");
    assert!(
        message.contains("ValueError") && message.contains("scene 1 of the batch has 0 SDCs"),
        "{message}"
    );
    assert!(
        traceback.starts_with("Traceback (most recent call last):"),
        "{traceback}"
    );
    assert!(
        traceback.contains("arrays.py") && traceback.contains("check_arrays"),
        "{traceback}"
    );
    // The Display of the error has all three.
    let shown = err.to_string();
    assert!(
        shown.contains(message) && shown.contains("check_arrays"),
        "{shown}"
    );
}
