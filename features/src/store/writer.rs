//! Building a store: featurize input units in parallel, one shard per unit, resumable.
//!
//! Each shard's files are written under temporary names and renamed once complete; the
//! manifest (rewritten atomically after every shard) lists finished shards with the
//! configuration hash. A rerun skips listed shards and rebuilds the rest; since every
//! shard is a pure function of its unit and the configuration, an interrupted and resumed
//! build is byte-identical to an uninterrupted one.

use std::collections::{BTreeSet, HashSet};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use womd::Scenario;

use super::manifest::{
    fnv1a64, read_json, tmp_path, write_atomic, write_json_atomic, Manifest, ScenarioMeta,
    ShardEntry, ShardMeta, FORMAT_VERSION, MANIFEST_FILE,
};
use super::record::{encode, RECORD_BYTES};
use super::stats::StatSums;
use crate::error::{io_err, FeaturesError, Result};
use crate::layout::Observation;
use crate::reward::RewardConfig;
use crate::transitions::{featurize_scenario, ScenarioSteps};

/// A unit's scenarios with their positions in it.
pub type PositionedScenarios<'a> = Box<dyn Iterator<Item = Result<(u64, Scenario)>> + Send + 'a>;

/// Where scenarios come from: named units (e.g. TFRecord files), each yielding scenarios in order.
pub trait ScenarioSource: Sync {
    /// Names of the units, in shard order; a unit's name identifies it across resumed runs.
    fn unit_names(&self) -> Vec<String>;
    /// The scenarios of unit `unit`, in order.
    fn open_unit(
        &self,
        unit: usize,
    ) -> Result<Box<dyn Iterator<Item = Result<Scenario>> + Send + '_>>;
    /// The scenarios of unit `unit` with their ascending positions in it (by default their
    /// order; a file source gives record indices, which stay the same when it skips records).
    fn open_unit_positioned(&self, unit: usize) -> Result<PositionedScenarios<'_>> {
        let it = self.open_unit(unit)?;
        Ok(Box::new(
            it.enumerate().map(|(i, s)| s.map(|s| (i as u64, s))),
        ))
    }
}

/// In-memory units, for tests and small runs.
#[derive(Debug, Clone, Default)]
pub struct VecSource {
    /// `(unit name, scenarios)` pairs, one per unit, in unit order.
    pub units: Vec<(String, Vec<Scenario>)>,
}

impl ScenarioSource for VecSource {
    fn unit_names(&self) -> Vec<String> {
        self.units.iter().map(|u| u.0.clone()).collect()
    }
    fn open_unit(
        &self,
        unit: usize,
    ) -> Result<Box<dyn Iterator<Item = Result<Scenario>> + Send + '_>> {
        let (_, scenarios) = self.units.get(unit).ok_or(FeaturesError::IndexOutOfRange {
            what: "unit",
            index: unit,
            len: self.units.len(),
        })?;
        Ok(Box::new(scenarios.iter().cloned().map(Ok)))
    }
}

/// What determines a store's bytes (besides its input), plus run-time knobs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StoreConfig {
    /// Reward weights and normalisers.
    pub reward: RewardConfig,
    /// Training scenario ids (their states enter the statistics); `None` = every scenario.
    pub train_scenarios: Option<BTreeSet<String>>,
    /// Scenarios featurized in parallel before their records are written (memory bound;
    /// does not change the output).
    pub chunk_scenarios: usize,
}

impl Default for StoreConfig {
    fn default() -> Self {
        Self {
            reward: RewardConfig::default(),
            train_scenarios: None,
            chunk_scenarios: 64,
        }
    }
}

impl StoreConfig {
    /// Whether `id` is a training scenario.
    pub fn is_train(&self, id: &str) -> bool {
        self.train_scenarios.as_ref().is_none_or(|s| s.contains(id))
    }
    /// The hash of everything that determines the store's bytes for these `units`.
    pub fn hash(&self, units: &[String]) -> String {
        #[derive(Serialize)]
        struct Fingerprint<'a> {
            format_version: u32,
            record_bytes: usize,
            reward: &'a RewardConfig,
            train_scenarios: &'a Option<BTreeSet<String>>,
            units: &'a [String],
        }
        let fp = Fingerprint {
            format_version: FORMAT_VERSION,
            record_bytes: RECORD_BYTES,
            reward: &self.reward,
            train_scenarios: &self.train_scenarios,
            units,
        };
        // Serializing plain data to a Vec cannot fail.
        let bytes = serde_json::to_vec(&fp).unwrap_or_default();
        format!("{:016x}", fnv1a64(&bytes))
    }
}

/// Build progress, reported after every scenario and every shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    /// Input units in the build (one shard each).
    pub units_total: usize,
    /// Units finished, skipped ones included.
    pub units_done: usize,
    /// Scenarios featurized in this run.
    pub scenarios_done: u64,
    /// Transitions featurized in this run.
    pub transitions_done: u64,
}

/// What a build did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BuildReport {
    /// Shards built in this run.
    pub built: Vec<usize>,
    /// Shards found finished and skipped.
    pub skipped: Vec<usize>,
    /// Whether every shard is now finished (false when cancelled).
    pub complete: bool,
}

/// For people: "8 shards built, 0 already finished, complete".
impl std::fmt::Display for BuildReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} shards built, {} already finished, {}",
            self.built.len(),
            self.skipped.len(),
            if self.complete {
                "complete"
            } else {
                "incomplete (interrupted)"
            }
        )
    }
}

/// Record, metadata and statistics file names of shard `index`.
pub fn shard_file_names(index: usize) -> (String, String, String) {
    (
        format!("shard-{index:05}.rec"),
        format!("shard-{index:05}.meta.json"),
        format!("shard-{index:05}.stats"),
    )
}

/// Builds (or resumes building) the store in `dir`. `cancel` is checked between shards
/// and scenario chunks; a cancelled build leaves every finished shard in place.
pub fn build_store(
    dir: &Path,
    source: &dyn ScenarioSource,
    cfg: &StoreConfig,
    progress: &(dyn Fn(&Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<BuildReport> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let units = source.unit_names();
    let hash = cfg.hash(&units);
    let manifest_path = dir.join(MANIFEST_FILE);
    let mut manifest = if manifest_path.exists() {
        let m: Manifest = read_json(&manifest_path)?;
        if m.config_hash != hash {
            return Err(FeaturesError::ConfigMismatch {
                path: manifest_path,
                expected: hash,
                found: m.config_hash,
            });
        }
        m
    } else {
        let m = Manifest {
            format_version: FORMAT_VERSION,
            config_hash: hash,
            record_bytes: RECORD_BYTES,
            units: units.clone(),
            shards: Vec::new(),
        };
        write_json_atomic(&manifest_path, &m)?;
        m
    };
    // A listed shard whose record file is missing or the wrong size is rebuilt.
    manifest.shards.retain(|s| {
        std::fs::metadata(dir.join(&s.records_file))
            .is_ok_and(|m| m.len() == s.num_records * RECORD_BYTES as u64)
    });
    let finished: HashSet<usize> = manifest.shards.iter().map(|s| s.index).collect();

    let scenarios_done = AtomicU64::new(0);
    let transitions_done = AtomicU64::new(0);
    let units_done = std::sync::atomic::AtomicUsize::new(finished.len());
    let report_progress = || {
        progress(&Progress {
            units_total: units.len(),
            units_done: units_done.load(Ordering::Relaxed),
            scenarios_done: scenarios_done.load(Ordering::Relaxed),
            transitions_done: transitions_done.load(Ordering::Relaxed),
        })
    };
    report_progress();

    let mut report = BuildReport {
        built: Vec::new(),
        skipped: Vec::new(),
        complete: false,
    };
    for (index, unit) in units.iter().enumerate() {
        if finished.contains(&index) {
            report.skipped.push(index);
            continue;
        }
        if cancel.load(Ordering::SeqCst) {
            return Ok(report);
        }
        let counters: Counters = (&scenarios_done, &transitions_done, &report_progress);
        let Some(entry) = build_shard(dir, source, cfg, index, unit, cancel, counters)? else {
            return Ok(report);
        };
        manifest.shards.retain(|s| s.index != index);
        manifest.shards.push(entry);
        manifest.shards.sort_by_key(|s| s.index);
        write_json_atomic(&manifest_path, &manifest)?;
        units_done.fetch_add(1, Ordering::Relaxed);
        report.built.push(index);
        report_progress();
    }
    report.complete = true;
    Ok(report)
}

type Counters<'a> = (&'a AtomicU64, &'a AtomicU64, &'a (dyn Fn() + Sync));

/// Builds one shard; `None` when cancelled part-way (its temporary files are left to be overwritten).
fn build_shard(
    dir: &Path,
    source: &dyn ScenarioSource,
    cfg: &StoreConfig,
    index: usize,
    unit: &str,
    cancel: &AtomicBool,
    (scenarios_done, transitions_done, report): Counters,
) -> Result<Option<ShardEntry>> {
    let (rec_name, meta_name, stats_name) = shard_file_names(index);
    let rec_path = dir.join(&rec_name);
    let rec_tmp = tmp_path(&rec_path);
    let file = std::fs::File::create(&rec_tmp).map_err(io_err(&rec_tmp))?;
    let mut out = std::io::BufWriter::with_capacity(1 << 20, file);

    let mask_of = Observation::mask_index_of_feature();
    let mut stats = StatSums::default();
    let mut meta = ShardMeta {
        unit: unit.to_string(),
        scenarios: Vec::new(),
    };
    let mut ids = HashSet::new();
    let (mut num_records, mut num_transitions) = (0u64, 0u64);
    let mut buf = Vec::new();

    let mut scenarios = source.open_unit(index)?;
    let chunk = cfg.chunk_scenarios.max(1);
    loop {
        if cancel.load(Ordering::SeqCst) {
            return Ok(None);
        }
        let batch: Vec<Scenario> = scenarios.by_ref().take(chunk).collect::<Result<_>>()?;
        if batch.is_empty() {
            break;
        }
        let featurized: Vec<Result<ScenarioSteps>> = batch
            .par_iter()
            .map(|s| {
                let r = featurize_scenario(s, &cfg.reward);
                if let Ok(steps) = &r {
                    scenarios_done.fetch_add(1, Ordering::Relaxed);
                    transitions_done.fetch_add(steps.num_transitions() as u64, Ordering::Relaxed);
                    report();
                }
                r
            })
            .collect();
        for steps in featurized {
            let steps = steps?;
            if !ids.insert(steps.scenario_id.clone()) {
                return Err(FeaturesError::DuplicateScenario {
                    scenario: steps.scenario_id,
                    first: unit.to_string(),
                    second: unit.to_string(),
                });
            }
            let train = cfg.is_train(&steps.scenario_id);
            let local = meta.scenarios.len() as u32;
            buf.clear();
            for s in &steps.steps {
                encode(local, s, &mut buf);
                if train {
                    stats.add(&s.obs, &mask_of);
                }
            }
            out.write_all(&buf).map_err(io_err(&rec_tmp))?;
            meta.scenarios.push(ScenarioMeta {
                id: steps.scenario_id.clone(),
                train,
                first_record: num_records,
                steps: steps.steps.iter().map(|s| s.t as u16).collect(),
            });
            num_records += steps.steps.len() as u64;
            num_transitions += steps.num_transitions() as u64;
        }
    }
    let file = out.into_inner().map_err(|e| FeaturesError::Io {
        path: rec_tmp.clone(),
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io_err(&rec_tmp))?;
    drop(file);

    write_atomic(&dir.join(&stats_name), &stats.to_bytes())?;
    write_json_atomic(&dir.join(&meta_name), &meta)?;
    std::fs::rename(&rec_tmp, &rec_path).map_err(io_err(&rec_path))?;
    Ok(Some(ShardEntry {
        index,
        unit: unit.to_string(),
        records_file: rec_name,
        meta_file: meta_name,
        stats_file: stats_name,
        num_scenarios: meta.scenarios.len(),
        num_records,
        num_transitions,
    }))
}
