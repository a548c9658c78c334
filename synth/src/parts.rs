//! The corpus generated in parts on many machines: part `i/N` generates the scenarios whose
//! id falls in that part ([`womd::Partition`]; an id is a function of seed and index, so the
//! choice needs no generation), and [`merge_parts`] writes the corpus files [`generate`]
//! writes, byte for byte, from all N parts.
//!
//! A part is two files, `<stem>.tfrecord` (the encoded scenarios, in index order) and
//! `<stem>.json` (their labels and action samples). The JSON is renamed into place last and
//! is the part's commit point: a part whose JSON exists is complete, and a re-run skips it.
//!
//! [`generate`]: crate::generate

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use womd::{Partition, ReadMode, TfRecordReader, TfRecordWriter};

use crate::config::SynthConfig;
use crate::error::{Result, SynthError};
use crate::generate::{encode, scenario_id, write_err, CorpusWriter, Encoded, Progress};
use crate::stats::SynthSummary;

/// Scenarios encoded in parallel before they are written (memory bound only).
const CHUNK: usize = 64;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartFile {
    part: Partition,
    /// The corpus config the part belongs to (checked at merge).
    config: SynthConfig,
    scenarios: Vec<Encoded>,
}

/// The two files of part `part` in `dir`.
pub fn part_files(dir: &Path, part: Partition) -> (PathBuf, PathBuf) {
    let stem = part.stem();
    (
        dir.join(format!("{stem}.tfrecord")),
        dir.join(format!("{stem}.json")),
    )
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SynthError + '_ {
    move |source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn tmp(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// The indices of the corpus in `part`.
pub fn part_indices(cfg: &SynthConfig, part: Partition) -> Vec<usize> {
    (0..cfg.scenarios)
        .filter(|&i| part.contains(&scenario_id(cfg.seed, i)))
        .collect()
}

/// Generates part `part` of the corpus into `dir` (skipped when already complete); returns
/// how many scenarios it holds.
pub fn generate_part<F>(
    cfg: &SynthConfig,
    part: Partition,
    dir: &Path,
    progress: F,
) -> Result<usize>
where
    F: Fn(Progress) + Sync,
{
    cfg.validate()?;
    let (rec_path, json_path) = part_files(dir, part);
    if json_path.is_file() {
        let done: PartFile = read_part_json(&json_path)?;
        return Ok(done.scenarios.len());
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let indices = part_indices(cfg, part);
    let (rec_tmp, json_tmp) = (tmp(&rec_path), tmp(&json_path));
    let mut w = TfRecordWriter::create(&rec_tmp).map_err(write_err(&rec_tmp, ""))?;
    let done = AtomicUsize::new(0);
    let mut labels = Vec::with_capacity(indices.len());
    for chunk in indices.chunks(CHUNK) {
        let batch: Vec<Result<Encoded>> = chunk
            .par_iter()
            .map(|&i| {
                let r = encode(cfg, i);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(Progress {
                    done: d,
                    total: indices.len(),
                });
                r
            })
            .collect();
        for e in batch {
            let e = e?;
            w.write_record(&e.bytes).map_err(write_err(&rec_tmp, ""))?;
            labels.push(Encoded {
                bytes: Vec::new(),
                ..e
            });
        }
    }
    w.finish().map_err(write_err(&rec_tmp, ""))?;
    let body = PartFile {
        part,
        config: cfg.clone(),
        scenarios: labels,
    };
    let json = serde_json::to_vec(&body).map_err(|e| SynthError::Summary {
        path: json_path.clone(),
        reason: e.to_string(),
    })?;
    std::fs::write(&json_tmp, json).map_err(io_err(&json_tmp))?;
    std::fs::rename(&rec_tmp, &rec_path).map_err(io_err(&rec_path))?;
    std::fs::rename(&json_tmp, &json_path).map_err(io_err(&json_path))?;
    Ok(body.scenarios.len())
}

fn read_part_json(path: &Path) -> Result<PartFile> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    serde_json::from_slice(&bytes).map_err(|e| SynthError::ConfigParse {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Reads the `count` parts in `dir` and writes the corpus into `out_dir`. Every index must
/// come from exactly the part its id names, once.
pub fn merge_parts(
    cfg: &SynthConfig,
    dir: &Path,
    count: usize,
    out_dir: &Path,
) -> Result<SynthSummary> {
    cfg.validate()?;
    let mut slots: Vec<Option<Encoded>> = vec![None; cfg.scenarios];
    for part in Partition::all(count) {
        let (rec_path, json_path) = part_files(dir, part);
        let body = read_part_json(&json_path)?;
        let bad = |reason: String| SynthError::ConfigParse {
            path: json_path.clone(),
            reason,
        };
        if body.part != part || body.config != *cfg {
            return Err(bad(format!(
                "part {} of another corpus or partition (expected part {part} of this config)",
                body.part
            )));
        }
        let reader =
            TfRecordReader::open(&rec_path, ReadMode::Strict).map_err(|e| SynthError::Write {
                path: rec_path.clone(),
                scenario_id: String::new(),
                reason: e.to_string(),
            })?;
        let mut records = reader;
        for e in body.scenarios {
            let rec = records
                .next()
                .ok_or_else(|| {
                    bad(format!(
                        "{} has fewer records than labels",
                        rec_path.display()
                    ))
                })?
                .map_err(|err| bad(format!("{}: {err}", rec_path.display())))?;
            if e.index >= cfg.scenarios
                || !part.contains(&e.id)
                || e.id != scenario_id(cfg.seed, e.index)
            {
                return Err(bad(format!(
                    "scenario {} (index {}) does not belong to part {part}",
                    e.id, e.index
                )));
            }
            let slot = &mut slots[e.index];
            if slot.is_some() {
                return Err(bad(format!(
                    "scenario {} (index {}) appears twice",
                    e.id, e.index
                )));
            }
            *slot = Some(Encoded {
                bytes: rec.data,
                ..e
            });
        }
        if records.next().is_some() {
            return Err(bad(format!(
                "{} has more records than labels",
                rec_path.display()
            )));
        }
    }
    let mut corpus = CorpusWriter::new(cfg, out_dir)?;
    for (index, slot) in slots.into_iter().enumerate() {
        let e = slot.ok_or_else(|| SynthError::Config {
            field: "scenarios",
            reason: format!(
                "scenario {index} ({}) is in none of the {count} parts in {}",
                scenario_id(cfg.seed, index),
                dir.display()
            ),
        })?;
        corpus.push(e)?;
    }
    corpus.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        out.sort();
        out
    }

    #[test]
    fn parts_merge_into_the_corpus_one_run_writes() {
        let cfg = SynthConfig {
            scenarios: 9,
            shard_size: 4,
            ..SynthConfig::default()
        };
        let tmp = tempfile::tempdir().unwrap();
        let whole = tmp.path().join("whole");
        crate::generate(&cfg, &whole, |_| {}).unwrap();
        let parts = tmp.path().join("parts");
        let mut total = 0;
        for p in Partition::all(3) {
            total += generate_part(&cfg, p, &parts, |_| {}).unwrap();
        }
        assert_eq!(total, 9);
        // Re-running a finished part is a no-op that reports its size.
        let p0 = Partition::new(0, 3).unwrap();
        let before = files(&parts);
        generate_part(&cfg, p0, &parts, |_| {}).unwrap();
        assert_eq!(files(&parts), before);
        let merged = tmp.path().join("merged");
        merge_parts(&cfg, &parts, 3, &merged).unwrap();
        let (a, b) = (files(&whole), files(&merged));
        // summary.json names the output folder; everything else is byte-identical.
        let strip = |v: Vec<(String, Vec<u8>)>| -> Vec<(String, Vec<u8>)> {
            v.into_iter().filter(|(n, _)| n != "summary.json").collect()
        };
        assert_eq!(strip(a), strip(b));
        let summary = |d: &Path| -> serde_json::Value {
            let mut v: serde_json::Value =
                serde_json::from_slice(&std::fs::read(d.join("summary.json")).unwrap()).unwrap();
            v["shards"] = serde_json::Value::Null;
            v["events_csv"] = serde_json::Value::Null;
            v
        };
        assert_eq!(summary(&whole), summary(&merged));
        // A missing part is named, not papered over.
        std::fs::remove_file(part_files(&parts, p0).1).unwrap();
        assert!(merge_parts(&cfg, &parts, 3, &tmp.path().join("m2")).is_err());
    }
}
