//! The Waymax backend's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong choosing the interpreter, building the Waymax state or
/// stepping it.
#[derive(Debug, Error)]
pub enum PyEvalError {
    /// The chosen venv has no site-packages for the embedded interpreter's version.
    #[error(
        "python venv {}: no {wanted} site-packages (found: {found}); this binary embeds Python \
         {embedded}, so the venv must be a Python {embedded} venv (choose one with --python VENV \
         or PY_EVAL_PYTHON)",
        venv.display()
    )]
    Venv {
        venv: PathBuf,
        wanted: String,
        found: String,
        embedded: String,
    },
    /// The interpreter was already started with another venv in this process.
    #[error(
        "the embedded interpreter already runs with {started}; it cannot switch to {wanted} in the same process"
    )]
    AlreadyStarted { started: String, wanted: String },
    /// Waymax (or JAX) cannot be imported.
    #[error(
        "the Waymax backend needs the real Waymax, which is not importable from {place}: {reason}\n\
         Install it from its own repository into that venv:\n    \
         pip install git+https://github.com/waymo-research/waymax.git@main#egg=waymo-waymax\n\
         (the package named `waymax` on the package index is an unrelated placeholder: do not \
         install it; Waymax is licensed for non-commercial use only), then point the bridge at \
         the venv with --python VENV or PY_EVAL_PYTHON. The native backend (--backend native) is \
         the default and needs no Python packages; see docs/waymax-backend.md."
    )]
    MissingWaymax { place: String, reason: String },
    /// A Python exception, with the Python traceback.
    #[error("{context}: {message}\n{traceback}")]
    Python {
        context: String,
        message: String,
        traceback: String,
    },
    /// Scenes of one batch whose arrays cannot be stacked, or a value that does not fit
    /// Waymax's dtype.
    #[error("scenario {scenario_id}: {field}: {reason}")]
    Array {
        scenario_id: String,
        field: String,
        reason: String,
    },
    /// What Python returned does not have the expected shape or type.
    #[error("py_eval returned {what}: {reason}")]
    Returned { what: String, reason: String },
    /// Sim agents the Waymax backend does not run.
    #[error("--sim-agents {asked} on the Waymax backend: {reason}; use --backend native for it")]
    SimAgents {
        asked: &'static str,
        reason: &'static str,
    },
    /// A rollout that cannot go on (past the log's end, a policy giving the wrong number
    /// of actions).
    #[error(transparent)]
    Sim(#[from] sim::SimError),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PyEvalError>;
