//! Stores built in parts on many machines and merged into the store one process would build.
//!
//! A part is an ordinary store over the same units and configuration whose source keeps only
//! some scenarios (those of one `--shard i/N`), plus `order.json`: the position of each kept
//! scenario in its unit. [`merge_parts`] puts every unit's scenarios back in input order,
//! renumbers them, and merges the parts' exact statistics sums, so the merged store is
//! byte-identical to [`build_store`] over the whole input.
//!
//! A part is built in a private temporary folder and renamed into place when complete, so a
//! part that is re-run (after its worker died, or twice at once) ends as one complete copy.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use serde::{Deserialize, Serialize};
use womd::Scenario;

use super::manifest::{
    read_json, write_atomic, write_json_atomic, Manifest, ScenarioMeta, ShardEntry, ShardMeta,
    MANIFEST_FILE,
};
use super::record::{RecordRef, RECORD_BYTES};
use super::stats::StatSums;
use super::writer::{build_store, shard_file_names, Progress, ScenarioSource, StoreConfig};
use crate::error::{io_err, FeaturesError, Result};

/// The order file of a part.
pub const ORDER_FILE: &str = "order.json";

/// Where a part's scenarios stood in the input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartOrder {
    /// What selected the part (e.g. `3/8`), for messages and checks.
    pub label: String,
    /// Per unit: (position in the unit, scenario id) of each kept scenario, in order.
    pub units: Vec<Vec<(u64, String)>>,
}

/// A source that keeps the scenarios `keep` accepts and records their positions.
struct Kept<'a> {
    inner: &'a dyn ScenarioSource,
    keep: &'a (dyn Fn(&str) -> bool + Sync),
    positions: Mutex<Vec<Vec<(u64, String)>>>,
}

impl ScenarioSource for Kept<'_> {
    fn unit_names(&self) -> Vec<String> {
        self.inner.unit_names()
    }
    fn open_unit(
        &self,
        unit: usize,
    ) -> Result<Box<dyn Iterator<Item = Result<Scenario>> + Send + '_>> {
        let it = self.inner.open_unit_positioned(unit)?;
        Ok(Box::new(it.filter_map(move |s| match s {
            Ok((pos, s)) if (self.keep)(&s.id) => {
                if let Ok(mut p) = self.positions.lock() {
                    p[unit].push((pos, s.id.clone()));
                }
                Some(Ok(s))
            }
            Ok(_) => None,
            Err(e) => Some(Err(e)),
        })))
    }
}

/// Whether `dir` holds a finished part.
pub fn part_is_complete(dir: &Path) -> bool {
    dir.join(ORDER_FILE).is_file()
}

/// Builds the part of `source` that `keep` selects into `dir` (skipped when already there).
/// Returns false when cancelled (nothing is left at `dir`).
pub fn build_part(
    dir: &Path,
    label: &str,
    source: &dyn ScenarioSource,
    keep: &(dyn Fn(&str) -> bool + Sync),
    cfg: &StoreConfig,
    progress: &(dyn Fn(&Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<bool> {
    if part_is_complete(dir) {
        return Ok(true);
    }
    let parent = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    let mut tmp_name = dir.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = dir.with_file_name(tmp_name);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
    }
    let units = source.unit_names();
    let kept = Kept {
        inner: source,
        keep,
        positions: Mutex::new(vec![Vec::new(); units.len()]),
    };
    let report = build_store(&tmp, &kept, cfg, progress, cancel)?;
    if !report.complete {
        std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
        return Ok(false);
    }
    let order = PartOrder {
        label: label.to_string(),
        units: kept.positions.into_inner().unwrap_or_default(),
    };
    write_json_atomic(&tmp.join(ORDER_FILE), &order)?;
    // A half-written folder from a dead run holds no order file: replace it.
    if dir.exists() && !part_is_complete(dir) {
        std::fs::remove_dir_all(dir).map_err(io_err(dir))?;
    }
    match std::fs::rename(&tmp, dir) {
        Ok(()) => Ok(true),
        // Another run of the same part finished first; its bytes are the same.
        Err(_) if part_is_complete(dir) => {
            std::fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
            Ok(true)
        }
        Err(e) => Err(FeaturesError::Io {
            path: dir.to_path_buf(),
            source: e,
        }),
    }
}

/// What a merge put together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeReport {
    /// Part stores merged.
    pub parts: usize,
    /// Scenarios in the merged store.
    pub scenarios: usize,
    /// Records in the merged store.
    pub records: u64,
}

/// For people: "3 parts, 1900 scenarios, 153000 records".
impl std::fmt::Display for MergeReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} parts, {} scenarios, {} records",
            self.parts, self.scenarios, self.records
        )
    }
}

struct Part {
    dir: PathBuf,
    manifest: Manifest,
    order: PartOrder,
}

fn corrupt(path: &Path, reason: String) -> FeaturesError {
    FeaturesError::CorruptStore {
        path: path.to_path_buf(),
        reason,
    }
}

fn open_part(dir: &Path) -> Result<Part> {
    let manifest: Manifest = read_json(&dir.join(MANIFEST_FILE))?;
    let order: PartOrder = read_json(&dir.join(ORDER_FILE))?;
    if manifest.shards.len() != manifest.units.len() || order.units.len() != manifest.units.len() {
        return Err(FeaturesError::Incomplete {
            path: dir.join(MANIFEST_FILE),
            done: manifest.shards.len(),
            total: manifest.units.len(),
        });
    }
    Ok(Part {
        dir: dir.to_path_buf(),
        manifest,
        order,
    })
}

/// One scenario of one part, located.
struct Piece<'a> {
    position: u64,
    part: &'a Part,
    meta: ScenarioMeta,
}

/// Merges the finished parts (same units and configuration) into the store at `out`.
/// A scenario held by two parts, or two scenarios at one input position, is an error.
pub fn merge_parts(parts: &[PathBuf], out: &Path) -> Result<MergeReport> {
    let parts: Vec<Part> = parts.iter().map(|d| open_part(d)).collect::<Result<_>>()?;
    let first = parts
        .first()
        .ok_or_else(|| corrupt(out, "no parts to merge".into()))?;
    for p in &parts[1..] {
        if p.manifest.config_hash != first.manifest.config_hash
            || p.manifest.units != first.manifest.units
        {
            return Err(FeaturesError::ConfigMismatch {
                path: p.dir.join(MANIFEST_FILE),
                expected: first.manifest.config_hash.clone(),
                found: p.manifest.config_hash.clone(),
            });
        }
    }
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let units = first.manifest.units.clone();
    let mut manifest = Manifest {
        shards: Vec::new(),
        ..first.manifest.clone()
    };
    let mut report = MergeReport {
        parts: parts.len(),
        scenarios: 0,
        records: 0,
    };
    for (u, unit) in units.iter().enumerate() {
        let mut pieces: Vec<Piece> = Vec::new();
        let mut stats = StatSums::default();
        for part in &parts {
            let entry = &part.manifest.shards[u];
            let meta: ShardMeta = read_json(&part.dir.join(&entry.meta_file))?;
            let order = &part.order.units[u];
            if order.len() != meta.scenarios.len() {
                return Err(corrupt(
                    &part.dir.join(ORDER_FILE),
                    format!(
                        "unit {unit}: {} positions for {} scenarios",
                        order.len(),
                        meta.scenarios.len()
                    ),
                ));
            }
            for ((position, id), sc) in order.iter().zip(meta.scenarios) {
                if *id != sc.id {
                    return Err(corrupt(
                        &part.dir.join(ORDER_FILE),
                        format!(
                            "unit {unit}: order lists {id} where the shard holds {}",
                            sc.id
                        ),
                    ));
                }
                pieces.push(Piece {
                    position: *position,
                    part,
                    meta: sc,
                });
            }
            let stats_path = part.dir.join(&entry.stats_file);
            let bytes = std::fs::read(&stats_path).map_err(io_err(&stats_path))?;
            stats.merge(&StatSums::from_bytes(&bytes, &stats_path)?);
        }
        pieces.sort_by_key(|p| p.position);
        for w in pieces.windows(2) {
            if w[0].position == w[1].position {
                return Err(FeaturesError::DuplicateScenario {
                    scenario: w[1].meta.id.clone(),
                    first: format!("{} ({unit})", w[0].part.order.label),
                    second: format!("{} ({unit})", w[1].part.order.label),
                });
            }
        }
        let entry = write_unit(out, u, unit, &pieces, &stats)?;
        report.scenarios += entry.num_scenarios;
        report.records += entry.num_records;
        manifest.shards.push(entry);
    }
    write_json_atomic(&out.join(MANIFEST_FILE), &manifest)?;
    Ok(report)
}

/// Writes shard `index` of the merged store from its pieces in input order.
fn write_unit(
    out: &Path,
    index: usize,
    unit: &str,
    pieces: &[Piece],
    stats: &StatSums,
) -> Result<ShardEntry> {
    let (rec_name, meta_name, stats_name) = shard_file_names(index);
    let mut records = Vec::new();
    let mut meta = ShardMeta {
        unit: unit.to_string(),
        scenarios: Vec::with_capacity(pieces.len()),
    };
    let mut num_transitions = 0u64;
    // Each part's record file is read once per unit, when its first piece comes up.
    let mut loaded: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for (local, piece) in pieces.iter().enumerate() {
        let entry = &piece.part.manifest.shards[index];
        let path = piece.part.dir.join(&entry.records_file);
        let bytes = match loaded.iter().position(|(p, _)| *p == path) {
            Some(k) => &loaded[k].1,
            None => {
                let b = std::fs::read(&path).map_err(io_err(&path))?;
                loaded.push((path.clone(), b));
                &loaded[loaded.len() - 1].1
            }
        };
        let n = piece.meta.steps.len();
        let lo = piece.meta.first_record as usize * RECORD_BYTES;
        let hi = lo + n * RECORD_BYTES;
        let block = bytes.get(lo..hi).ok_or_else(|| {
            corrupt(
                &path,
                format!("scenario {} needs bytes {lo}..{hi}", piece.meta.id),
            )
        })?;
        let first_record = (records.len() / RECORD_BYTES) as u64;
        for r in 0..n {
            let rec = &block[r * RECORD_BYTES..(r + 1) * RECORD_BYTES];
            // Word 0 is the scenario's index within its shard: renumber it.
            records.extend_from_slice(&(local as u32).to_le_bytes());
            records.extend_from_slice(&rec[4..]);
            num_transitions += RecordRef::new(rec).has_transition() as u64;
        }
        meta.scenarios.push(ScenarioMeta {
            first_record,
            ..piece.meta.clone()
        });
    }
    let num_records = (records.len() / RECORD_BYTES) as u64;
    write_atomic(&out.join(&stats_name), &stats.to_bytes())?;
    write_json_atomic(&out.join(&meta_name), &meta)?;
    write_atomic(&out.join(&rec_name), &records)?;
    Ok(ShardEntry {
        index,
        unit: unit.to_string(),
        records_file: rec_name,
        meta_file: meta_name,
        stats_file: stats_name,
        num_scenarios: meta.scenarios.len(),
        num_records,
        num_transitions,
    })
}
