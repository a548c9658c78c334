//! Records the commit the binary is built from, for run reports: a binary run from another
//! checkout, or on a cluster worker without git, still names its own code. And links the
//! binary with a run path to the libtorch and the libpython it was built against, so that
//! `target/release/orchestrator` runs in a shell that has not sourced `scripts/setup.sh`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// What `python -c CODE` prints, trimmed; None when that interpreter cannot run it.
fn python(interpreter: &str, code: &str) -> Option<String> {
    let out = Command::new(interpreter).args(["-c", code]).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

/// The interpreter torch-sys and pyo3 were pointed at (scripts/setup.sh sets PYO3_PYTHON).
fn interpreter() -> String {
    std::env::var("PYO3_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// libtorch's folder, found as torch-sys finds it: `LIBTORCH`, else the torch of the Python
/// that `LIBTORCH_USE_PYTORCH` names.
fn libtorch_dir() -> Option<PathBuf> {
    if let Ok(root) = std::env::var("LIBTORCH") {
        return Some(Path::new(&root).join("lib"));
    }
    std::env::var_os("LIBTORCH_USE_PYTORCH")?;
    python(
        &interpreter(),
        "import os, torch; print(os.path.join(os.path.dirname(torch.__file__), 'lib'))",
    )
    .map(PathBuf::from)
}

/// The folder of the shared libpython pyo3 links. A system folder the loader searches anyway is
/// left out: a run path there would put Debian's copy of the soname before the venv's.
fn libpython_dir() -> Option<PathBuf> {
    let dir = python(
        &interpreter(),
        "import sysconfig; print(sysconfig.get_config_var('LIBDIR') or '')",
    )?;
    let system = ["/usr/lib", "/usr/lib64", "/lib", "/lib64"];
    let in_system = system
        .iter()
        .any(|s| dir == *s || dir.starts_with(&format!("{s}/")));
    (!in_system).then(|| PathBuf::from(dir))
}

fn main() {
    let revision = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=ORCHESTRATOR_GIT_REVISION={revision}");
    // HEAD moves by a checkout (HEAD), a commit (the branch's ref) or a ref packing.
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    watched.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for name in watched {
        if let Some(path) = git(&["rev-parse", "--git-path", &name]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }

    for var in ["LIBTORCH", "LIBTORCH_USE_PYTORCH", "PYO3_PYTHON"] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    // torch's libraries first, as scripts/setup.sh orders LD_LIBRARY_PATH.
    for dir in [libtorch_dir(), libpython_dir()].into_iter().flatten() {
        if dir.is_dir() {
            println!("cargo:rustc-link-arg-bins=-Wl,-rpath,{}", dir.display());
        }
    }
}
