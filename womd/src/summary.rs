//! Summaries for `orchestrator inspect`: per scenario (counts by kind, signals) and
//! per file (records ok / bad and the errors of skipped records). Serialisable to JSON.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::reader::{read_scenarios, FileReport, ReadOptions};
use crate::scenario::*;
use crate::tfrecord::RecordLocation;

/// One scenario at a glance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioSummary {
    /// Where the record is.
    pub location: RecordLocation,
    /// The scenario id.
    pub scenario_id: String,
    /// Which payload it was decoded from.
    pub payload: Payload,
    /// Number of steps `T`.
    pub steps: usize,
    /// Index of the current step.
    pub current_time_index: usize,
    /// Number of objects (tracks).
    pub tracks: usize,
    /// Counts for all five object types, by name.
    pub tracks_by_type: BTreeMap<&'static str, usize>,
    /// Object index of the self-driving car.
    pub sdc_index: usize,
    /// Number of tracks to predict.
    pub tracks_to_predict: usize,
    /// Number of objects of interest.
    pub objects_of_interest: usize,
    /// Number of map features.
    pub map_features: usize,
    /// Counts for all seven feature kinds, by name.
    pub map_features_by_kind: BTreeMap<&'static str, usize>,
    /// Roadgraph samples of a tf.Example (valid or not); `None` for Scenario input.
    pub roadgraph_samples: Option<usize>,
    /// Distinct signal-controlled lanes.
    pub signals: usize,
    /// Largest number of valid signals at any one step.
    pub max_signals_per_step: usize,
    /// Whether lane connectivity and speed limits are present (false for tf.Example input).
    pub has_lane_connectivity: bool,
}

const OBJECT_TYPES: [ObjectType; 5] = [
    ObjectType::Unset,
    ObjectType::Vehicle,
    ObjectType::Pedestrian,
    ObjectType::Cyclist,
    ObjectType::Other,
];

impl ScenarioSummary {
    /// Summarises a decoded scenario.
    pub fn new(location: RecordLocation, s: &Scenario) -> Self {
        let by_type = s.tracks_by_type();
        let by_kind = s.features_by_kind();
        Self {
            location,
            scenario_id: s.id.clone(),
            payload: s.payload,
            steps: s.num_steps(),
            current_time_index: s.current_time_index,
            tracks: s.objects.num_objects,
            tracks_by_type: OBJECT_TYPES
                .iter()
                .map(|t| (t.name(), by_type[*t as usize]))
                .collect(),
            sdc_index: s.sdc_index,
            tracks_to_predict: s.tracks_to_predict.len(),
            objects_of_interest: s.objects_of_interest.len(),
            map_features: s.map_features.len(),
            map_features_by_kind: FEATURE_KIND_NAMES.iter().copied().zip(by_kind).collect(),
            roadgraph_samples: s.roadgraph_samples.as_ref().map(|r| r.kind.len()),
            signals: s.signals.num_signals(),
            max_signals_per_step: s.signals.max_valid_per_step(),
            has_lane_connectivity: s.has_lane_connectivity(),
        }
    }
}

/// One file: its record status and the summaries of the scenarios it held.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileSummary {
    /// The file read.
    pub path: PathBuf,
    /// Records framed, CRC-checked and decoded.
    pub records_ok: u64,
    /// Records that failed (CRC, framing or decode).
    pub records_bad: u64,
    /// Of the bad records, those that failed a CRC or framing check.
    pub crc_failures: u64,
    /// Of the bad records, those whose payload did not decode.
    pub decode_failures: u64,
    /// Reading stopped before the file's end (framing lost, I/O error, strict mode).
    pub stopped_early: bool,
    /// The errors met, as messages (each names file, record and offset).
    pub errors: Vec<String>,
    /// Summaries of the scenarios decoded, in file order.
    pub scenarios: Vec<ScenarioSummary>,
}

impl FileSummary {
    fn from_report(r: FileReport, scenarios: Vec<ScenarioSummary>, extra: Vec<String>) -> Self {
        let mut errors: Vec<String> = r.errors.iter().map(|e| e.to_string()).collect();
        errors.extend(extra);
        Self {
            path: r.path,
            records_ok: r.records_ok,
            records_bad: r.records_bad,
            crc_failures: r.crc_failures,
            decode_failures: r.decode_failures,
            stopped_early: r.stopped_early,
            errors,
            scenarios,
        }
    }
}

/// Reads one file and summarises it; errors never escape, they are in the summary
/// (in strict mode reading stops at the first).
pub fn summarize_file(path: &Path, opts: ReadOptions) -> FileSummary {
    let mut reader = read_scenarios(&[path.to_path_buf()], opts);
    let mut scenarios = Vec::new();
    let mut extra = Vec::new();
    for item in reader.by_ref() {
        match item {
            Ok((loc, s)) => scenarios.push(ScenarioSummary::new(loc, &s)),
            Err(e) => extra.push(e.to_string()),
        }
    }
    let report = reader.into_reports().pop().unwrap_or_else(|| FileReport {
        path: path.to_path_buf(),
        ..FileReport::default()
    });
    FileSummary::from_report(report, scenarios, extra)
}

/// Summarises each file in turn.
pub fn summarize_files(paths: &[PathBuf], opts: ReadOptions) -> Vec<FileSummary> {
    paths.iter().map(|p| summarize_file(p, opts)).collect()
}

impl fmt::Display for ScenarioSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let nonzero = |m: &BTreeMap<&'static str, usize>, order: &[&'static str]| {
            order
                .iter()
                .filter_map(|k| m.get(k).filter(|&&n| n > 0).map(|n| format!("{n} {k}")))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let type_names: Vec<&'static str> = OBJECT_TYPES.iter().map(|t| t.name()).collect();
        writeln!(
            f,
            "  record {} (byte {}): scenario {} [{:?}]",
            self.location.index, self.location.offset, self.scenario_id, self.payload
        )?;
        writeln!(
            f,
            "    steps {} (current {})",
            self.steps, self.current_time_index
        )?;
        writeln!(
            f,
            "    tracks {} ({}); sdc {}; to predict {}; of interest {}",
            self.tracks,
            nonzero(&self.tracks_by_type, &type_names),
            self.sdc_index,
            self.tracks_to_predict,
            self.objects_of_interest
        )?;
        write!(
            f,
            "    map features {} ({})",
            self.map_features,
            nonzero(&self.map_features_by_kind, &FEATURE_KIND_NAMES)
        )?;
        if let Some(p) = self.roadgraph_samples {
            write!(f, "; roadgraph samples {p}")?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "    signals {} lanes, at most {} per step; lane connectivity {}",
            self.signals,
            self.max_signals_per_step,
            if self.has_lane_connectivity {
                "yes"
            } else {
                "no"
            }
        )
    }
}

impl fmt::Display for FileSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} records ok, {} bad ({} CRC/framing, {} decode){}",
            self.path.display(),
            self.records_ok,
            self.records_bad,
            self.crc_failures,
            self.decode_failures,
            if self.stopped_early {
                "; stopped early"
            } else {
                ""
            }
        )?;
        for e in &self.errors {
            writeln!(f, "  error: {e}")?;
        }
        for s in &self.scenarios {
            write!(f, "{s}")?;
        }
        Ok(())
    }
}
