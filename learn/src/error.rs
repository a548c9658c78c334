//! Errors of the learner.

use std::path::PathBuf;

/// Everything the learner can fail with.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// libtorch (through tch) reported an error.
    #[error("libtorch error: {0}")]
    Torch(#[from] tch::TchError),
    /// The requested device cannot be used.
    #[error("device `{requested}` requested but {reason}")]
    Device {
        /// The device as configured (`cuda`).
        requested: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// An invalid configuration or input (also sampling and gathering failures of the
    /// featurizer's store).
    #[error("invalid config: {0}")]
    Config(String),
    /// A host array's length does not match the shape it is read as.
    #[error("batch field `{field}`: expected {expected} values, got {got}")]
    BatchShape {
        /// The observation field, feature key or `normalizer`.
        field: &'static str,
        /// Values the shape calls for.
        expected: usize,
        /// Values supplied.
        got: usize,
    },
    /// A run file (checkpoint, spec, best-validation record, figure) is missing, does not
    /// match the agent or run, or cannot be read or written.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A filesystem operation failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Closed-loop validation failed or returned a value count other than its column count.
    #[error("closed-loop validation after {updates} updates: {source}")]
    ClosedLoop {
        /// Updates done when it ran.
        updates: u64,
        /// The validator's error, or the count mismatch.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A loss became NaN or infinite; the run stops with this error.
    #[error("non-finite {what} at step {step}")]
    NonFinite {
        /// The quantity (`loss`).
        what: &'static str,
        /// The update it happened at.
        step: u64,
    },
}

/// Result with a [`LearnError`].
pub type Result<T> = std::result::Result<T, LearnError>;
