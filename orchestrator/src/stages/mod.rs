//! The pipeline's stages, each a function from its inputs and config to files in its own
//! folder. A stage's folder name carries a hash of everything it depends on, so changed
//! inputs give a new folder and a re-run finds finished work.

pub mod data;
pub mod evaluate;
pub mod featurize;
pub mod score;
pub mod train;

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;

/// 64-bit FNV-1a, hex: a stable key for configs and inputs (not a security hash).
pub fn stable_hash(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain(std::iter::once(0xff)) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// JSON of a config, the input of `stable_hash`.
pub fn json<T: Serialize>(v: &T) -> anyhow::Result<String> {
    serde_json::to_string(v).context("serialising a config")
}

/// The folder `<root>/<stage>-<key[..12]>`.
pub fn stage_dir(root: &Path, stage: &str, key: &str) -> PathBuf {
    root.join(format!("{stage}-{}", &key[..12]))
}

/// Marks a stage folder finished, recording what made it.
pub fn mark_done<T: Serialize>(dir: &Path, key: &str, what: &T) -> anyhow::Result<()> {
    let body = serde_json::json!({ "key": key, "config": what });
    let path = dir.join("DONE.json");
    std::fs::write(&path, serde_json::to_string_pretty(&body)?)
        .with_context(|| format!("writing {}", path.display()))
}

pub fn is_done(dir: &Path, key: &str) -> bool {
    std::fs::read_to_string(dir.join("DONE.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["key"] == key)
}
