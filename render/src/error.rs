//! The crate's error type.

use std::path::{Path, PathBuf};

/// What can go wrong drawing or writing a picture.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Reading or writing `path` failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Encoding the picture at `path` failed.
    #[error("{path}: encoding {format}: {message}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// `gif` or `png`.
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// The panels or options cannot be drawn (no panel, panels of other scenes, no step).
    #[error("{0}")]
    Input(String),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, RenderError>;

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RenderError + '_ {
    move |source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    }
}
