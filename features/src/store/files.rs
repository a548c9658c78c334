//! A [`ScenarioSource`] over WOMD TFRecord files: one unit (and so one shard) per file.

use std::path::PathBuf;
use std::sync::Mutex;

use womd::{read_scenarios, FileReport, IdFilter, ReadOptions, Scenario, ScenarioReader};

use super::writer::{PositionedScenarios, ScenarioSource};
use crate::error::{FeaturesError, Result};

/// TFRecord files read with `womd`'s reader (strict or skip-corrupt); the per-file reports
/// of skipped records are kept for the caller, so no record is dropped silently.
pub struct FileSource {
    paths: Vec<PathBuf>,
    opts: ReadOptions,
    reports: Mutex<Vec<FileReport>>,
    keep: Option<IdFilter>,
}

impl std::fmt::Debug for FileSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FileSource")
            .field("paths", &self.paths)
            .field("opts", &self.opts)
            .field("id_filter", &self.keep.is_some())
            .finish()
    }
}

impl FileSource {
    /// One unit per path, in the given order.
    pub fn new(paths: Vec<PathBuf>, opts: ReadOptions) -> Self {
        Self {
            paths,
            opts,
            reports: Mutex::new(Vec::new()),
            keep: None,
        }
    }
    /// Yields only the scenarios whose id `keep` accepts; the others are passed over
    /// before decoding ([`ScenarioReader::with_id_filter`]).
    pub fn with_id_filter(mut self, keep: IdFilter) -> Self {
        self.keep = Some(keep);
        self
    }
    /// Reports of the files read so far (files skipped as already built are not read).
    pub fn take_reports(&self) -> Vec<FileReport> {
        self.reports
            .lock()
            .map(|mut r| std::mem::take(&mut *r))
            .unwrap_or_default()
    }
}

struct Reporting<'a> {
    unit: String,
    reader: Option<ScenarioReader>,
    sink: &'a Mutex<Vec<FileReport>>,
}

impl Iterator for Reporting<'_> {
    type Item = Result<(u64, Scenario)>;
    fn next(&mut self) -> Option<Self::Item> {
        let reader = self.reader.as_mut()?;
        match reader.next() {
            Some(Ok((loc, s))) => Some(Ok((loc.index, s))),
            Some(Err(e)) => Some(Err(FeaturesError::Source {
                unit: self.unit.clone(),
                reason: e.to_string(),
            })),
            None => {
                if let (Some(r), Ok(mut sink)) = (self.reader.take(), self.sink.lock()) {
                    sink.extend(r.into_reports());
                }
                None
            }
        }
    }
}

impl ScenarioSource for FileSource {
    fn unit_names(&self) -> Vec<String> {
        self.paths.iter().map(|p| p.display().to_string()).collect()
    }
    fn open_unit(
        &self,
        unit: usize,
    ) -> Result<Box<dyn Iterator<Item = Result<Scenario>> + Send + '_>> {
        let it = self.open_unit_positioned(unit)?;
        Ok(Box::new(it.map(|r| r.map(|(_, s)| s))))
    }
    fn open_unit_positioned(&self, unit: usize) -> Result<PositionedScenarios<'_>> {
        let path = self.paths.get(unit).ok_or(FeaturesError::IndexOutOfRange {
            what: "unit",
            index: unit,
            len: self.paths.len(),
        })?;
        Ok(Box::new(Reporting {
            unit: path.display().to_string(),
            reader: Some(match &self.keep {
                Some(keep) => read_scenarios(std::slice::from_ref(path), self.opts)
                    .with_id_filter(keep.clone()),
                None => read_scenarios(std::slice::from_ref(path), self.opts),
            }),
            sink: &self.reports,
        }))
    }
}
