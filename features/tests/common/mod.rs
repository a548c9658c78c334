//! Locating the shared data directory for tests (`../shared`, or `$WOMD_SHARED`).

use std::path::PathBuf;

use womd::{read_scenarios, ReadOptions, Scenario};

/// `rel` under the shared directory, or `None` after printing a SKIPPED line when absent.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let root = std::env::var_os("WOMD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    let path = root.join(rel);
    if path.exists() {
        Some(path)
    } else {
        println!("SKIPPED: {rel} not found at {}", path.display());
        None
    }
}

/// The single scenario of a one-record file.
#[allow(dead_code)]
pub fn read_one(path: &std::path::Path) -> Scenario {
    let mut all: Vec<Scenario> = read_scenarios(&[path.to_path_buf()], ReadOptions::default())
        .map(|r| r.unwrap().1)
        .collect();
    assert_eq!(all.len(), 1, "{}", path.display());
    all.remove(0)
}
