//! The store's manifest: its configuration hash, its input units and the shards finished so far.
//! The manifest is the commit point of a build: a shard counts as done only once listed here.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{io_err, FeaturesError, Result};

/// Version of the on-disk format; bump on any layout change.
pub const FORMAT_VERSION: u32 = 2;
/// Manifest file name inside a store directory.
pub const MANIFEST_FILE: &str = "manifest.json";

/// One finished shard.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardEntry {
    /// Input unit index (= shard index).
    pub index: usize,
    /// Input unit name.
    pub unit: String,
    /// Record file (relative to the store directory).
    pub records_file: String,
    /// Scenario table (JSON).
    pub meta_file: String,
    /// Statistics sums (binary f64).
    pub stats_file: String,
    /// Scenarios in the shard.
    pub num_scenarios: usize,
    /// Records (stored steps) in the shard.
    pub num_records: u64,
    /// Records that start a transition.
    pub num_transitions: u64,
}

/// The manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// On-disk format version ([`FORMAT_VERSION`] when written).
    pub format_version: u32,
    /// Hash of everything that determines the bytes of the store (hex).
    pub config_hash: String,
    /// Bytes per record.
    pub record_bytes: usize,
    /// Names of all input units, in shard order.
    pub units: Vec<String>,
    /// Finished shards, ascending by index.
    pub shards: Vec<ShardEntry>,
}

/// One scenario in a shard's table.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioMeta {
    /// Scenario id.
    pub id: String,
    /// Whether the scenario belongs to the training set (its states enter the statistics).
    pub train: bool,
    /// Index of its first record in the shard.
    pub first_record: u64,
    /// Step t of each of its records, ascending.
    pub steps: Vec<u16>,
}

/// A shard's scenario table.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardMeta {
    /// Name of the input unit the shard was built from.
    pub unit: String,
    /// The shard's scenarios, in record order.
    pub scenarios: Vec<ScenarioMeta>,
}

/// Reads a JSON file.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    serde_json::from_slice(&bytes).map_err(|source| FeaturesError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced, then renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = tmp_path(path);
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Writes a JSON file atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let bytes = serde_json::to_vec_pretty(value).map_err(|source| FeaturesError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &bytes)
}

/// The temporary name a file is written under before its rename.
pub fn tmp_path(path: &Path) -> std::path::PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// FNV-1a, 64 bit: a stable hash (unlike `std`'s) for the configuration fingerprint.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
