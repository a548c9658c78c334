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
        /// The venv.
        venv: PathBuf,
        /// The site-packages folder looked for (`lib/pythonX.Y/site-packages`).
        wanted: String,
        /// The Python versions the venv has.
        found: String,
        /// The embedded interpreter's version.
        embedded: String,
    },
    /// The interpreter was already started with another venv in this process.
    #[error(
        "the embedded interpreter already runs with {started}; it cannot switch to {wanted} in the same process"
    )]
    AlreadyStarted {
        /// The venv it runs with.
        started: String,
        /// The venv asked for.
        wanted: String,
    },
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
    MissingWaymax {
        /// The interpreter or venv looked in.
        place: String,
        /// The import error.
        reason: String,
    },
    /// A Python exception, with the Python traceback.
    #[error("{context}: {message}\n{traceback}")]
    Python {
        /// What the bridge was doing.
        context: String,
        /// The exception.
        message: String,
        /// Its formatted traceback.
        traceback: String,
    },
    /// Scenes of one batch whose arrays cannot be stacked, or a value that does not fit
    /// Waymax's dtype.
    #[error("scenario {scenario_id}: {field}: {reason}")]
    Array {
        /// The scene at fault.
        scenario_id: String,
        /// The field (or size) at fault.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// What Python returned does not have the expected shape or type.
    #[error("py_eval returned {what}: {reason}")]
    Returned {
        /// The returned item.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Sim agents the Waymax backend does not run.
    #[error("--sim-agents {asked} on the Waymax backend: {reason}; use --backend native for it")]
    SimAgents {
        /// The sim agents asked for.
        asked: &'static str,
        /// Why they do not run here.
        reason: &'static str,
    },
    /// A rollout that cannot go on (past the log's end, a policy giving the wrong number
    /// of actions).
    #[error(transparent)]
    Sim(#[from] sim::SimError),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PyEvalError>;
