//! Opening a finished store: its shard files, the scenario table and the transition
//! index keyed by (scenario id, timestep). Records are read with positioned reads into the
//! caller's buffer, not mapped: the page cache holds them either way, but a mapping keeps
//! every page a pass touches (and the kernel's fault-around neighbours) in the process's
//! resident set, which then grows with the store.

use std::collections::HashMap;
use std::fs::File;
use std::ops::Range;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

use super::manifest::{read_json, Manifest, ShardMeta, FORMAT_VERSION, MANIFEST_FILE};
use super::record::{RecordRef, RECORD_BYTES};
use super::stats::{Normalization, StatSums};
use crate::error::{io_err, FeaturesError, Result};

/// One scenario of the store.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioEntry {
    /// Scenario id.
    pub id: String,
    /// Whether it is a training scenario.
    pub train: bool,
    /// Shard holding its records.
    pub shard: u32,
    /// Its first record in that shard.
    pub first_record: u32,
    /// Step t of each record, ascending.
    pub steps: Vec<u16>,
    /// Its transitions in the store's global transition numbering (contiguous).
    pub transitions: Range<usize>,
}

/// Where a transition's record lies; its next observation is the following record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TransitionLoc {
    /// Shard holding the record.
    pub shard: u32,
    /// Index of the record in that shard.
    pub record: u32,
}

/// A transition's two records: the step t (with action and reward) and step t+1.
#[derive(Debug, Clone, Copy)]
pub struct TransitionRef<'a> {
    /// The record of step t: observation, action, reward and components.
    pub current: RecordRef<'a>,
    /// The record of step t+1: the next observation.
    pub next: RecordRef<'a>,
}

#[derive(Debug)]
struct Shard {
    path: PathBuf,
    file: File,
    num_records: usize,
}

/// A finished store, open for reading.
#[derive(Debug)]
pub struct Dataset {
    dir: PathBuf,
    shards: Vec<Shard>,
    scenarios: Vec<ScenarioEntry>,
    by_id: HashMap<String, usize>,
    transitions: Vec<TransitionLoc>,
    /// Step t of each transition (parallel to `transitions`).
    transition_steps: Vec<u16>,
    stats: StatSums,
}

/// The store keeps one open file per shard (WOMD's training split: ≈ 1,000). Raises this
/// process's soft limit on open files to its hard limit, as a binary should at start (the
/// common soft limit, 1,024, is below a full store); returns the new soft limit.
pub fn raise_open_file_limit() -> std::io::Result<libc::rlim_t> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit only read and write the struct passed.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        if limit.rlim_cur < limit.rlim_max {
            limit.rlim_cur = limit.rlim_max;
            if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(limit.rlim_cur)
}

/// Running out of file descriptors while opening a store says why and what to do.
fn explain_descriptor_exhaustion(e: FeaturesError) -> FeaturesError {
    match e {
        FeaturesError::Io { path, source } if source.raw_os_error() == Some(libc::EMFILE) => {
            FeaturesError::Io {
                path,
                source: std::io::Error::new(
                    source.kind(),
                    format!(
                        "{source}: the store keeps one file open per shard; raise the limit \
                         (`ulimit -n`) above its shard count"
                    ),
                ),
            }
        }
        e => e,
    }
}

fn corrupt(path: &Path, reason: String) -> FeaturesError {
    FeaturesError::CorruptStore {
        path: path.to_path_buf(),
        reason,
    }
}

impl Dataset {
    /// Opens the store in `dir`; errors if its build is incomplete or its files disagree with
    /// the manifest. Running out of file descriptors (one stays open per shard) says so.
    pub fn open(dir: &Path) -> Result<Self> {
        Self::open_files(dir).map_err(explain_descriptor_exhaustion)
    }

    fn open_files(dir: &Path) -> Result<Self> {
        let manifest_path = dir.join(MANIFEST_FILE);
        let manifest: Manifest = read_json(&manifest_path)?;
        if manifest.format_version != FORMAT_VERSION || manifest.record_bytes != RECORD_BYTES {
            return Err(corrupt(
                &manifest_path,
                format!(
                    "format {} with {}-byte records; this build reads format {FORMAT_VERSION} with {RECORD_BYTES}",
                    manifest.format_version, manifest.record_bytes
                ),
            ));
        }
        if manifest.shards.len() != manifest.units.len() {
            return Err(FeaturesError::Incomplete {
                path: manifest_path,
                done: manifest.shards.len(),
                total: manifest.units.len(),
            });
        }
        let mut ds = Dataset {
            dir: dir.to_path_buf(),
            shards: Vec::new(),
            scenarios: Vec::new(),
            by_id: HashMap::new(),
            transitions: Vec::new(),
            transition_steps: Vec::new(),
            stats: StatSums::default(),
        };
        for (k, entry) in manifest.shards.iter().enumerate() {
            if entry.index != k {
                return Err(corrupt(
                    &manifest_path,
                    format!("shard {k} listed with index {}", entry.index),
                ));
            }
            let path = dir.join(&entry.records_file);
            let file = File::open(&path).map_err(io_err(&path))?;
            let len = file.metadata().map_err(io_err(&path))?.len();
            if len != entry.num_records * RECORD_BYTES as u64 {
                return Err(corrupt(
                    &path,
                    format!("{len} bytes for {} records", entry.num_records),
                ));
            }
            let meta_path = dir.join(&entry.meta_file);
            let meta: ShardMeta = read_json(&meta_path)?;
            let stats_path = dir.join(&entry.stats_file);
            let stats_bytes = std::fs::read(&stats_path).map_err(io_err(&stats_path))?;
            ds.stats
                .merge(&StatSums::from_bytes(&stats_bytes, &stats_path)?);
            let mut expect_first = 0u64;
            for sc in meta.scenarios {
                if sc.first_record != expect_first {
                    return Err(corrupt(
                        &meta_path,
                        format!("scenario {} starts at record {}", sc.id, sc.first_record),
                    ));
                }
                expect_first += sc.steps.len() as u64;
                let begin = ds.transitions.len();
                for (j, w) in sc.steps.windows(2).enumerate() {
                    if w[1] <= w[0] {
                        return Err(corrupt(
                            &meta_path,
                            format!("scenario {} steps not ascending", sc.id),
                        ));
                    }
                    if w[1] == w[0] + 1 {
                        ds.transitions.push(TransitionLoc {
                            shard: k as u32,
                            record: (sc.first_record + j as u64) as u32,
                        });
                        ds.transition_steps.push(w[0]);
                    }
                }
                let idx = ds.scenarios.len();
                if let Some(&prev) = ds.by_id.get(&sc.id) {
                    let first = manifest.shards[ds.scenarios[prev].shard as usize]
                        .unit
                        .clone();
                    return Err(FeaturesError::DuplicateScenario {
                        scenario: sc.id,
                        first,
                        second: entry.unit.clone(),
                    });
                }
                ds.by_id.insert(sc.id.clone(), idx);
                ds.scenarios.push(ScenarioEntry {
                    id: sc.id,
                    train: sc.train,
                    shard: k as u32,
                    first_record: sc.first_record as u32,
                    steps: sc.steps,
                    transitions: begin..ds.transitions.len(),
                });
            }
            if expect_first != entry.num_records {
                return Err(corrupt(
                    &meta_path,
                    format!(
                        "{expect_first} records listed, {} stored",
                        entry.num_records
                    ),
                ));
            }
            ds.shards.push(Shard {
                path,
                file,
                num_records: entry.num_records as usize,
            });
        }
        Ok(ds)
    }

    /// The store directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
    /// Number of transitions.
    pub fn num_transitions(&self) -> usize {
        self.transitions.len()
    }
    /// Number of scenarios.
    pub fn num_scenarios(&self) -> usize {
        self.scenarios.len()
    }
    /// All scenarios, in store order.
    pub fn scenarios(&self) -> &[ScenarioEntry] {
        &self.scenarios
    }
    /// Indices of the training scenarios.
    pub fn train_scenarios(&self) -> Vec<usize> {
        (0..self.scenarios.len())
            .filter(|&s| self.scenarios[s].train)
            .collect()
    }
    /// Index of the scenario with this id.
    pub fn scenario_index(&self, id: &str) -> Option<usize> {
        self.by_id.get(id).copied()
    }
    /// Global index of the transition (scenario id, t) → t+1.
    pub fn transition_index(&self, id: &str, t: usize) -> Option<usize> {
        let s = &self.scenarios[self.scenario_index(id)?];
        let steps = &self.transition_steps[s.transitions.clone()];
        let t = u16::try_from(t).ok()?;
        steps
            .binary_search(&t)
            .ok()
            .map(|k| s.transitions.start + k)
    }
    /// The scenario index and step t of transition `i`.
    pub fn transition_key(&self, i: usize) -> Result<(usize, usize)> {
        if i >= self.transitions.len() {
            return Err(FeaturesError::IndexOutOfRange {
                what: "transition",
                index: i,
                len: self.transitions.len(),
            });
        }
        let s = self.scenarios.partition_point(|e| e.transitions.end <= i);
        Ok((s, self.transition_steps[i] as usize))
    }
    /// Step t of transition `i` (panics if out of range; see [`Dataset::transition_key`]).
    #[inline]
    pub fn transition_step(&self, i: usize) -> usize {
        self.transition_steps[i] as usize
    }
    /// Where transition `i` lies.
    #[inline]
    pub fn transition_loc(&self, i: usize) -> TransitionLoc {
        self.transitions[i]
    }
    /// Reads `count` records of shard `shard` from `first` into `buf` (resized to fit).
    fn read_records<'b>(
        &self,
        shard: usize,
        first: usize,
        count: usize,
        buf: &'b mut Vec<u8>,
    ) -> Result<&'b [u8]> {
        let sh = self
            .shards
            .get(shard)
            .ok_or(FeaturesError::IndexOutOfRange {
                what: "shard",
                index: shard,
                len: self.shards.len(),
            })?;
        if first
            .checked_add(count)
            .is_none_or(|end| end > sh.num_records)
        {
            return Err(corrupt(
                &sh.path,
                format!("records {first}..{first}+{count} of {}", sh.num_records),
            ));
        }
        buf.resize(count * RECORD_BYTES, 0);
        sh.file
            .read_exact_at(buf, (first * RECORD_BYTES) as u64)
            .map_err(|e| {
                corrupt(
                    &sh.path,
                    format!(
                        "reading records {first}..{} at byte {}: {e}",
                        first + count,
                        first * RECORD_BYTES
                    ),
                )
            })?;
        Ok(buf)
    }
    /// Record `record` of shard `shard`, read into `buf`.
    pub fn read_record<'b>(
        &self,
        shard: usize,
        record: usize,
        buf: &'b mut Vec<u8>,
    ) -> Result<RecordRef<'b>> {
        Ok(RecordRef::new(self.read_records(shard, record, 1, buf)?))
    }
    /// Both records of transition `i` (one read: they are adjacent), read into `buf`.
    pub fn read_transition<'b>(&self, i: usize, buf: &'b mut Vec<u8>) -> Result<TransitionRef<'b>> {
        let (_, records) = self.read_transition_run(std::slice::from_ref(&i), buf)?;
        let (current, next) = records.split_at(RECORD_BYTES);
        Ok(TransitionRef {
            current: RecordRef::new(current),
            next: RecordRef::new(next),
        })
    }
    /// The longest prefix of `indices` (non-empty) whose transitions are consecutive records
    /// of one shard, read with one positioned read: returns its length n and the n + 1
    /// records, transition j's being records j and j + 1. A scenario's transitions in order
    /// (the scouts' predictions, validation) thus cost one read instead of one per
    /// transition, and each record is read once.
    pub fn read_transition_run<'b>(
        &self,
        indices: &[usize],
        buf: &'b mut Vec<u8>,
    ) -> Result<(usize, &'b [u8])> {
        let loc = |i: usize| {
            self.transitions
                .get(i)
                .copied()
                .ok_or(FeaturesError::IndexOutOfRange {
                    what: "transition",
                    index: i,
                    len: self.transitions.len(),
                })
        };
        let first = loc(*indices.first().ok_or(FeaturesError::IndexOutOfRange {
            what: "transition run",
            index: 0,
            len: 0,
        })?)?;
        let mut n = 1;
        while let Some(&i) = indices.get(n) {
            let next = loc(i)?;
            if next.shard != first.shard
                || u64::from(next.record) != u64::from(first.record) + n as u64
            {
                break;
            }
            n += 1;
        }
        let bytes = self.read_records(first.shard as usize, first.record as usize, n + 1, buf)?;
        Ok((n, bytes))
    }
    /// Calls `f(k, transition)` for each `indices[k]` in order, reading runs of consecutive
    /// records at once ([`Dataset::read_transition_run`]) into `buf`.
    pub fn for_each_transition(
        &self,
        indices: &[usize],
        buf: &mut Vec<u8>,
        mut f: impl FnMut(usize, TransitionRef<'_>),
    ) -> Result<()> {
        let mut k = 0;
        while k < indices.len() {
            let (n, records) = self.read_transition_run(&indices[k..], buf)?;
            let record =
                |r: usize| RecordRef::new(&records[r * RECORD_BYTES..(r + 1) * RECORD_BYTES]);
            for j in 0..n {
                f(
                    k + j,
                    TransitionRef {
                        current: record(j),
                        next: record(j + 1),
                    },
                );
            }
            k += n;
        }
        Ok(())
    }
    /// The merged statistics sums of the training scenarios.
    pub fn stat_sums(&self) -> &StatSums {
        &self.stats
    }
    /// Mean and standard deviation per feature element over the training scenarios' valid entries.
    pub fn normalization(&self) -> Normalization {
        self.stats.finish()
    }
}
