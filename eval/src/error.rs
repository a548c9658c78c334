//! The evaluation crate's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong evaluating, aggregating or writing results. Failures of
/// single episodes are not errors: they are recorded in the episode's record.
#[derive(Debug, Error)]
pub enum EvalError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV file (the published table, a results table) that does not parse.
    #[error("{}: line {line}: {reason}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What does not parse.
        reason: String,
    },
    /// Writing an MCAP rollout log failed.
    #[error("{}: mcap: {reason}", path.display())]
    Mcap {
        /// The log file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// Drawing a figure failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A simulator error outside any single episode (e.g. a batch that cannot step).
    #[error("simulator: {0}")]
    Sim(#[from] sim::SimError),
    /// A stepping backend failed on a batch (for an embedded simulator, with its traceback).
    #[error("{backend} backend: {source}")]
    Backend {
        /// The backend's name.
        backend: String,
        /// The backend's error.
        #[source]
        source: crate::backend::BackendError,
    },
    /// A caller-supplied input that cannot be used (empty selection, bad index, bad config).
    #[error("invalid input: {0}")]
    Input(String),
    /// A JSON value that could not be serialised.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, EvalError>;

/// Wraps an I/O error with its path.
pub(crate) fn io_err(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> EvalError {
    let path = path.into();
    move |source| EvalError::Io { path, source }
}
