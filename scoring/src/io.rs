//! Score files: JSON lines, one file per (family, level), `<kind>.timestep.jsonl` and
//! `<kind>.scenario.jsonl`. Line 1 is a header object (format, version, kind, level, agent
//! name, the config that made the scores, seed, the source keys' fingerprint, derived
//! statistics, component names, row count); every further line is one row,
//! `{"scenario_id", "t", "score", "components"}` (no `t` at scenario level), sorted by key.
//!
//! Readers return the sampler's maps and fail loudly on a duplicate key (naming both
//! lines), a non-finite score, a wrong level, a row count that disagrees with the header,
//! and — given the dataset's keys — a fingerprint mismatch, an unknown or a missing key.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use features::sampler::{ScenarioScores, TimestepScores};
use serde::{Deserialize, Serialize};

use crate::error::{io_err, Result, ScoringError};
use crate::keys::TransitionKeys;
use crate::scoreset::{Level, ScenarioRow, ScoreKind, ScoreSet, TimestepTable};

/// The `format` string of every score file.
pub const FORMAT: &str = "criticality-scores";
/// The file format version.
pub const VERSION: u32 = 1;

/// Line 1 of a score file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScoreHeader {
    /// Always [`FORMAT`].
    pub format: String,
    /// The format version, [`VERSION`] for the files this crate writes.
    pub version: u32,
    /// The score family.
    pub kind: ScoreKind,
    /// Whether the rows are transitions or scenarios.
    pub level: Level,
    /// The study's agent name for these scores (`CQL-H`, …).
    pub agent: String,
    /// The resolved config that made the scores ([`ScoreSet::config`]).
    pub config: serde_json::Value,
    /// Seed of any randomness involved ([`ScoreSet::seed`]).
    pub seed: Option<u64>,
    /// [`TransitionKeys::fingerprint`] of the keys scored.
    pub source_fingerprint: String,
    /// Statistics derived from the data ([`ScoreSet::derived`]).
    pub derived: serde_json::Value,
    /// Names of each row's components, in order.
    pub components: Vec<String>,
    /// Number of row lines after the header.
    pub rows: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RowLine {
    scenario_id: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    t: Option<usize>,
    score: f32,
    components: Vec<f32>,
}

/// Path of a family's file at `level` in `dir`.
pub fn score_path(dir: &Path, kind: ScoreKind, level: Level) -> PathBuf {
    dir.join(format!("{}.{}.jsonl", kind.name(), level.name()))
}

fn header(set: &ScoreSet, level: Level) -> ScoreHeader {
    let (components, rows) = match level {
        Level::Timestep => (set.timestep_components.clone(), set.timestep.len()),
        Level::Scenario => (set.scenario_components.clone(), set.scenario.len()),
    };
    ScoreHeader {
        format: FORMAT.into(),
        version: VERSION,
        kind: set.kind,
        level,
        agent: set.kind.agent(level).into(),
        config: set.config.clone(),
        seed: set.seed,
        source_fingerprint: set.source_fingerprint.clone(),
        derived: set.derived.clone(),
        components,
        rows,
    }
}

fn write_lines<I>(path: &Path, header: &ScoreHeader, rows: I) -> Result<()>
where
    I: Iterator<Item = RowLine>,
{
    let tmp = path.with_extension("jsonl.tmp");
    let json_err = |e: serde_json::Error| ScoringError::Parse {
        path: path.to_path_buf(),
        line: 0,
        reason: format!("serializing: {e}"),
    };
    {
        let f = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
        let mut w = BufWriter::new(f);
        serde_json::to_writer(&mut w, header).map_err(json_err)?;
        w.write_all(b"\n").map_err(io_err(&tmp))?;
        for r in rows {
            serde_json::to_writer(&mut w, &r).map_err(json_err)?;
            w.write_all(b"\n").map_err(io_err(&tmp))?;
        }
        let f = w.into_inner().map_err(|e| ScoringError::Io {
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        f.sync_all().map_err(io_err(&tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Writes both levels of `set` into `dir` (created if needed); returns the two paths
/// (timestep, scenario). Files are written under a temporary name and renamed.
pub fn write_score_set(set: &ScoreSet, dir: &Path) -> Result<[PathBuf; 2]> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let tp = score_path(dir, set.kind, Level::Timestep);
    write_lines(
        &tp,
        &header(set, Level::Timestep),
        set.timestep.iter().map(|r| RowLine {
            scenario_id: r.scenario_id.to_string(),
            t: Some(r.t),
            score: r.score,
            components: r.components.to_vec(),
        }),
    )?;
    let sp = score_path(dir, set.kind, Level::Scenario);
    write_lines(
        &sp,
        &header(set, Level::Scenario),
        set.scenario.iter().map(|r| RowLine {
            scenario_id: r.scenario_id.clone(),
            t: None,
            score: r.score,
            components: r.components.clone(),
        }),
    )?;
    Ok([tp, sp])
}

/// A parsed score file: its header and rows (timestep rows carry `t`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreFile {
    /// The file's first line.
    pub header: ScoreHeader,
    /// (scenario id, t, score, components) per row in file order; `t` is `None` at
    /// scenario level.
    pub rows: Vec<(String, Option<usize>, f32, Vec<f32>)>,
}

/// Reads and checks one score file (format, version, level consistency, row count,
/// finite scores in [0, 1], component counts, no duplicate keys).
pub fn read_score_file(path: &Path) -> Result<ScoreFile> {
    let f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut lines = BufReader::new(f).lines();
    let perr = |line: usize, reason: String| ScoringError::Parse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let first = lines
        .next()
        .ok_or_else(|| perr(1, "empty file, no header".into()))?
        .map_err(io_err(path))?;
    let header: ScoreHeader =
        serde_json::from_str(&first).map_err(|e| perr(1, format!("header: {e}")))?;
    if header.format != FORMAT || header.version != VERSION {
        return Err(perr(
            1,
            format!(
                "format {} version {}; this reader reads {FORMAT} version {VERSION}",
                header.format, header.version
            ),
        ));
    }
    let mut rows = Vec::with_capacity(header.rows);
    let mut first_line: HashMap<(String, Option<usize>), usize> =
        HashMap::with_capacity(header.rows);
    for (k, line) in lines.enumerate() {
        let n = k + 2;
        let line = line.map_err(io_err(path))?;
        if line.trim().is_empty() {
            continue;
        }
        let r: RowLine = serde_json::from_str(&line).map_err(|e| perr(n, e.to_string()))?;
        if r.t.is_some() != (header.level == Level::Timestep) {
            return Err(perr(
                n,
                format!(
                    "row {} t for a {}-level file",
                    if r.t.is_some() { "with" } else { "without" },
                    header.level.name()
                ),
            ));
        }
        if let Some(t) = r.t.filter(|&t| u32::try_from(t).is_err()) {
            return Err(perr(n, format!("t = {t} beyond any scenario's steps")));
        }
        if !r.score.is_finite() || !(0.0..=1.0).contains(&r.score) {
            return Err(perr(n, format!("score {} outside [0, 1]", r.score)));
        }
        if r.components.len() != header.components.len() {
            return Err(perr(
                n,
                format!(
                    "{} components, header names {}",
                    r.components.len(),
                    header.components.len()
                ),
            ));
        }
        let key = (r.scenario_id.clone(), r.t);
        if let Some(prev) = first_line.insert(key, n) {
            return Err(perr(
                n,
                format!(
                    "duplicate key {}, first on line {prev}",
                    crate::error::key_text(&r.scenario_id, &r.t)
                ),
            ));
        }
        rows.push((r.scenario_id, r.t, r.score, r.components));
    }
    if rows.len() != header.rows {
        return Err(perr(
            0,
            format!(
                "{} rows, header says {} (truncated file?)",
                rows.len(),
                header.rows
            ),
        ));
    }
    Ok(ScoreFile { header, rows })
}

fn check_source(file: &ScoreFile, path: &Path, keys: &TransitionKeys) -> Result<()> {
    let fp = keys.fingerprint();
    if file.header.source_fingerprint != fp {
        return Err(ScoringError::Incompatible {
            context: path.display().to_string(),
            reason: format!(
                "scored from keys {} but the dataset's are {fp}; rescore",
                file.header.source_fingerprint
            ),
        });
    }
    Ok(())
}

/// Reads a timestep file into the sampler's map; with `keys`, checks the fingerprint and
/// that the file covers exactly the dataset's transitions.
pub fn read_timestep_scores(
    path: &Path,
    keys: Option<&TransitionKeys>,
) -> Result<(ScoreHeader, TimestepScores)> {
    let file = read_score_file(path)?;
    if file.header.level != Level::Timestep {
        return Err(ScoringError::Parse {
            path: path.to_path_buf(),
            line: 1,
            reason: "a scenario-level file where timestep scores are needed".into(),
        });
    }
    let scores: TimestepScores = file
        .rows
        .iter()
        .map(|(id, t, s, _)| ((id.clone(), t.unwrap_or(0)), *s))
        .collect();
    if let Some(keys) = keys {
        check_source(&file, path, keys)?;
        keys.check_timestep(&scores, &path.display().to_string())?;
    }
    Ok((file.header, scores))
}

/// Reads a scenario file into the sampler's map; with `keys`, checks as
/// [`read_timestep_scores`] does.
pub fn read_scenario_scores(
    path: &Path,
    keys: Option<&TransitionKeys>,
) -> Result<(ScoreHeader, ScenarioScores)> {
    let file = read_score_file(path)?;
    if file.header.level != Level::Scenario {
        return Err(ScoringError::Parse {
            path: path.to_path_buf(),
            line: 1,
            reason: "a timestep-level file where scenario scores are needed".into(),
        });
    }
    let scores: ScenarioScores = file
        .rows
        .iter()
        .map(|(id, _, s, _)| (id.clone(), *s))
        .collect();
    if let Some(keys) = keys {
        check_source(&file, path, keys)?;
        keys.check_scenario(&scores, &path.display().to_string())?;
    }
    Ok((file.header, scores))
}

/// Reads both files of a family back into a [`ScoreSet`] (checked against `keys` if given).
pub fn read_score_set(
    dir: &Path,
    kind: ScoreKind,
    keys: Option<&TransitionKeys>,
) -> Result<ScoreSet> {
    let tp = score_path(dir, kind, Level::Timestep);
    let sp = score_path(dir, kind, Level::Scenario);
    let mut tf = read_score_file(&tp)?;
    let sf = read_score_file(&sp)?;
    for (f, p, level) in [(&tf, &tp, Level::Timestep), (&sf, &sp, Level::Scenario)] {
        if f.header.kind != kind || f.header.level != level {
            return Err(ScoringError::Parse {
                path: p.clone(),
                line: 1,
                reason: format!(
                    "header says {} {}",
                    f.header.kind.name(),
                    f.header.level.name()
                ),
            });
        }
        if let Some(keys) = keys {
            check_source(f, p, keys)?;
        }
    }
    if tf.header.source_fingerprint != sf.header.source_fingerprint
        || tf.header.config != sf.header.config
    {
        return Err(ScoringError::Incompatible {
            context: dir.display().to_string(),
            reason: format!(
                "{} timestep and scenario files come from different runs",
                kind.name()
            ),
        });
    }
    // Consumed row by row: the parsed rows and the table are not both held in full.
    let rows = std::mem::take(&mut tf.rows);
    let mut timestep = TimestepTable::with_capacity(tf.header.components.len(), rows.len());
    for (id, t, score, components) in rows {
        timestep.push(&id, t.unwrap_or(0), score, &components);
    }
    let set = ScoreSet {
        kind,
        config: tf.header.config.clone(),
        seed: tf.header.seed,
        source_fingerprint: tf.header.source_fingerprint.clone(),
        derived: tf.header.derived.clone(),
        timestep_components: tf.header.components.clone(),
        scenario_components: sf.header.components.clone(),
        timestep,
        scenario: sf
            .rows
            .into_iter()
            .map(|(id, _, score, components)| ScenarioRow {
                scenario_id: id,
                score,
                components,
            })
            .collect(),
    };
    set.finish(keys)
}
