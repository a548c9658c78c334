//! `--backend native|waymax`: the stepping backend of evaluation, and the record of it
//! written beside the outputs (for Waymax: the embedded interpreter, its venv and the
//! versions and paths of numpy, jax and waymax).

use std::path::Path;

use anyhow::Context;
use eval::backend::BackendKind;
use eval::{NativeBackend, StepBackend};
use py_eval::{PythonChoice, WaymaxBackend};

/// Builds the backend `kind`; for `waymax` it starts the embedded interpreter with the
/// venv `python` (else `PY_EVAL_PYTHON`, else the project's `.venv`) and logs what it got.
pub fn make(kind: BackendKind, python: Option<&Path>) -> anyhow::Result<Box<dyn StepBackend>> {
    match kind {
        BackendKind::Native => Ok(Box::new(NativeBackend)),
        BackendKind::Waymax => {
            let choice = PythonChoice::resolve(python);
            let backend = WaymaxBackend::new(&choice).context("starting the Waymax backend")?;
            eprintln!("waymax backend: {}", backend.bridge().report.line());
            Ok(Box::new(backend))
        }
    }
}

/// Writes `backend.json` (the backend's own description) into `dir`.
pub fn record(dir: &Path, backend: &dyn StepBackend) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join("backend.json");
    std::fs::write(&path, serde_json::to_string_pretty(&backend.describe())?)
        .with_context(|| format!("writing {}", path.display()))
}
