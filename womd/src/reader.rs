//! The high-level reader: files in, `(location, Scenario)` out, with a per-file
//! report of what was skipped.
//!
//! In [`ReadMode::Strict`] the first error (I/O, framing, CRC or decode) is yielded
//! and iteration ends. In [`ReadMode::SkipCorrupt`] bad records are counted and kept
//! in the file's [`FileReport`] and reading goes on: with the next record after a bad
//! payload CRC or an undecodable payload, with the next file after a lost framing
//! (bad length CRC, truncation) or a file that cannot be opened.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use crate::decode::{decode_record, peek_scenario_id, PayloadChoice};
use crate::error::{Result, WomdError};
use crate::scenario::Scenario;
use crate::tfrecord::{ReadMode, RecordLocation, TfRecordReader};

/// How to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Whether a bad record ends reading or is reported and skipped.
    pub mode: ReadMode,
    /// Which payload kind to decode records as.
    pub payload: PayloadChoice,
}

impl ReadOptions {
    /// Skip-corrupt reading with payload auto-detection.
    pub fn skip_corrupt() -> Self {
        Self {
            mode: ReadMode::SkipCorrupt,
            payload: PayloadChoice::Auto,
        }
    }
}

/// What happened while reading one file.
#[derive(Debug, Default)]
pub struct FileReport {
    /// The file read.
    pub path: PathBuf,
    /// Records framed, CRC-checked and decoded.
    pub records_ok: u64,
    /// Records that failed (CRC, framing or decode), including one that ended the file.
    pub records_bad: u64,
    /// Of the bad records, those that failed a CRC or framing check.
    pub crc_failures: u64,
    /// Of the bad records, those whose payload did not decode.
    pub decode_failures: u64,
    /// The errors of the skipped records, in file order (skip-corrupt mode only; in
    /// strict mode the error is yielded instead).
    pub errors: Vec<WomdError>,
    /// Reading of this file stopped before its end (framing lost, I/O error, strict mode).
    pub stopped_early: bool,
    /// Good records passed over because the id filter rejected their scenario.
    pub records_filtered: u64,
}

/// Which scenario ids a reader yields ([`ScenarioReader::with_id_filter`]).
pub type IdFilter = std::sync::Arc<dyn Fn(&str) -> bool + Send + Sync>;

/// Iterator over the scenarios of several files; see the module docs.
pub struct ScenarioReader {
    paths: Vec<PathBuf>,
    next_file: usize,
    current: Option<TfRecordReader<BufReader<File>>>,
    opts: ReadOptions,
    buf: Vec<u8>,
    reports: Vec<FileReport>,
    done: bool,
    keep: Option<IdFilter>,
}

/// Reads the scenarios of `paths` in order (expand user specs first with
/// [`crate::shards::expand_paths`]).
pub fn read_scenarios(paths: &[PathBuf], opts: ReadOptions) -> ScenarioReader {
    ScenarioReader {
        paths: paths.to_vec(),
        next_file: 0,
        current: None,
        opts,
        buf: Vec::new(),
        reports: Vec::new(),
        done: false,
        keep: None,
    }
}

impl ScenarioReader {
    /// Yields only the scenarios whose id `keep` accepts. A Scenario record's id is read
    /// from the framed bytes before decoding ([`crate::decode::peek_scenario_id`]), so
    /// rejected records cost framing and CRC only; other payloads are decoded, then filtered.
    pub fn with_id_filter(mut self, keep: IdFilter) -> Self {
        self.keep = Some(keep);
        self
    }

    /// Reports of the files opened so far (the last may still be in progress).
    pub fn reports(&self) -> &[FileReport] {
        &self.reports
    }

    /// Consumes the reader, returning the reports.
    pub fn into_reports(self) -> Vec<FileReport> {
        self.reports
    }

    /// Total bad records over all files so far.
    pub fn records_bad(&self) -> u64 {
        self.reports.iter().map(|r| r.records_bad).sum()
    }

    /// Handles an error: returns it to be yielded (strict) or files it in the current
    /// file's report and returns `None` (skip-corrupt).
    fn fail(&mut self, e: WomdError, ends_file: bool) -> Option<WomdError> {
        let strict = self.opts.mode == ReadMode::Strict;
        if ends_file || strict {
            self.current = None;
        }
        if strict {
            self.done = true;
        }
        let report = self.reports.last_mut();
        match report {
            Some(r) => {
                r.stopped_early |= strict || ends_file;
                if strict {
                    Some(e)
                } else {
                    r.errors.push(e);
                    None
                }
            }
            None => Some(e),
        }
    }

    fn open_next(&mut self) -> Option<WomdError> {
        let path = self.paths[self.next_file].clone();
        self.next_file += 1;
        self.reports.push(FileReport {
            path: path.clone(),
            ..FileReport::default()
        });
        match TfRecordReader::open(&path, self.opts.mode) {
            Ok(r) => {
                self.current = Some(r);
                None
            }
            Err(e) => self.fail(e, true),
        }
    }
}

impl ScenarioReader {
    /// The next record `read` accepts, as `(location, read(record))`; `id` names the
    /// scenario of a read value for the id filter.
    fn next_with<T>(
        &mut self,
        read: fn(&[u8], &RecordLocation, PayloadChoice) -> Result<T>,
        id: fn(&T) -> &str,
    ) -> Option<Result<(RecordLocation, T)>> {
        loop {
            if self.done {
                return None;
            }
            let Some(reader) = self.current.as_mut() else {
                if self.next_file >= self.paths.len() {
                    self.done = true;
                    return None;
                }
                if let Some(e) = self.open_next() {
                    return Some(Err(e));
                }
                continue;
            };
            let framed = reader.read_next(&mut self.buf);
            let finished = reader.is_finished();
            let report = self.reports.last_mut()?;
            match framed {
                Ok(Some(_))
                    if self.keep.as_ref().is_some_and(|keep| {
                        peek_scenario_id(&self.buf, self.opts.payload).is_some_and(|id| !keep(&id))
                    }) =>
                {
                    report.records_filtered += 1;
                }
                Ok(Some(loc)) => match read(&self.buf, &loc, self.opts.payload) {
                    Ok(v) if self.keep.as_ref().is_some_and(|keep| !keep(id(&v))) => {
                        report.records_filtered += 1;
                    }
                    Ok(v) => {
                        report.records_ok += 1;
                        return Some(Ok((loc, v)));
                    }
                    Err(e) => {
                        report.records_bad += 1;
                        report.decode_failures += 1;
                        if let Some(e) = self.fail(e, false) {
                            return Some(Err(e));
                        }
                    }
                },
                Ok(None) => self.current = None,
                Err(e) => {
                    report.records_bad += 1;
                    report.crc_failures += 1;
                    if let Some(e) = self.fail(e, finished) {
                        return Some(Err(e));
                    }
                }
            }
        }
    }

    /// The same records' scenario ids alone. A Scenario record's id is read from its framed,
    /// CRC-checked bytes without decoding the rest ([`peek_scenario_id`]), so a payload that
    /// would not decode still yields its id; a tf.Example is decoded to learn its id.
    pub fn ids(self) -> IdReader {
        IdReader(self)
    }
}

impl Iterator for ScenarioReader {
    type Item = Result<(RecordLocation, Scenario)>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_with(decode_record, |s| &s.id)
    }
}

/// Iterator over the scenario ids of several files ([`ScenarioReader::ids`]).
pub struct IdReader(ScenarioReader);

impl IdReader {
    /// Consumes the reader, returning the reports.
    pub fn into_reports(self) -> Vec<FileReport> {
        self.0.into_reports()
    }
}

fn read_id(bytes: &[u8], loc: &RecordLocation, choice: PayloadChoice) -> Result<String> {
    match peek_scenario_id(bytes, choice) {
        Some(id) => Ok(id),
        None => decode_record(bytes, loc, choice).map(|s| s.id),
    }
}

impl Iterator for IdReader {
    type Item = Result<(RecordLocation, String)>;

    fn next(&mut self) -> Option<Self::Item> {
        self.0.next_with(read_id, |id| id)
    }
}
