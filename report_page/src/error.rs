//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while writing or checking a page.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The markdown references an image that is not beside it.
    #[error("{markdown}: image `{image}` not found (looked for {resolved})")]
    MissingImage {
        /// The markdown file.
        markdown: PathBuf,
        /// The image as written in the markdown.
        image: String,
        /// Where it was looked for.
        resolved: PathBuf,
    },
    /// The markdown references an image the page could not show offline.
    #[error("{markdown}: image `{image}` is not a relative local path ({reason})")]
    NonLocalImage {
        /// The markdown file.
        markdown: PathBuf,
        /// The image as written in the markdown.
        image: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The browser could not be run, timed out, or did not report the page's health.
    #[error("browser {browser} on {page}: {reason}")]
    Browser {
        /// The browser executable.
        browser: PathBuf,
        /// The page it was given.
        page: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The screenshot is missing or is not a readable PNG.
    #[error("screenshot {path}: {reason}")]
    Screenshot {
        /// The screenshot file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
