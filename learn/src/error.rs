//! Errors of the learner.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("libtorch error: {0}")]
    Torch(#[from] tch::TchError),
    #[error("device `{requested}` requested but {reason}")]
    Device { requested: String, reason: String },
    #[error("invalid config: {0}")]
    Config(String),
    #[error("batch field `{field}`: expected {expected} values, got {got}")]
    BatchShape {
        field: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("checkpoint {path}: {message}")]
    Checkpoint { path: PathBuf, message: String },
    #[error("I/O error on {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("closed-loop validation after {updates} updates: {source}")]
    ClosedLoop {
        updates: u64,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("non-finite {what} at step {step}")]
    NonFinite { what: &'static str, step: u64 },
}

pub type Result<T> = std::result::Result<T, LearnError>;
