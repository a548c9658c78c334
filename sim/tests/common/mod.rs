//! Locating the shared data directory for integration tests.

use std::path::PathBuf;

/// `../shared` relative to the workspace root, or `$WOMD_SHARED`.
pub fn shared_dir() -> PathBuf {
    match std::env::var_os("WOMD_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    }
}

/// A file under the shared dir, or `None` after printing a SKIPPED line.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let p = shared_dir().join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("SKIPPED: {rel} not found at {}", p.display());
        None
    }
}
