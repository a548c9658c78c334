//! The synthetic corpus' event labels (`events.csv`: scenario_id, map_family, event,
//! event_step), read for analysis only: the report measures how strongly each score
//! concentrates on labelled event scenarios. No score reads them.

use std::collections::HashMap;
use std::path::Path;

use crate::error::{io_err, Result, ScoringError};

/// The event label name of mundane scenarios.
pub const NO_EVENT: &str = "none";

/// One scenario's label.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EventLabel {
    /// The synthetic map family the scenario was generated on.
    pub map_family: String,
    /// `none` for mundane scenarios.
    pub event: String,
    /// Log step at which the event fired (absent for mundane scenarios).
    pub event_step: Option<usize>,
}

impl EventLabel {
    /// Whether the scenario holds an event.
    pub fn is_event(&self) -> bool {
        self.event != NO_EVENT
    }
}

/// Labels by scenario id.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EventTable {
    labels: HashMap<String, EventLabel>,
}

impl EventTable {
    /// Reads an `events.csv`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(io_err(path))?;
        Self::parse(&text, path)
    }

    /// Parses `events.csv` text; `path` labels errors. The header must be exactly
    /// `scenario_id,map_family,event,event_step`; duplicate ids are an error.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let perr = |line: usize, reason: String| ScoringError::Parse {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, h)) if h.trim() == "scenario_id,map_family,event,event_step" => {}
            other => {
                return Err(perr(
                    1,
                    format!(
                        "header {:?}, expected scenario_id,map_family,event,event_step",
                        other.map(|o| o.1)
                    ),
                ))
            }
        }
        let mut labels = HashMap::new();
        for (k, line) in lines {
            let n = k + 1;
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            if f.len() != 4 {
                return Err(perr(n, format!("{} fields, expected 4", f.len())));
            }
            let event_step = if f[3].is_empty() {
                None
            } else {
                Some(
                    f[3].parse::<usize>()
                        .map_err(|e| perr(n, format!("event_step {:?}: {e}", f[3])))?,
                )
            };
            let label = EventLabel {
                map_family: f[1].to_string(),
                event: f[2].to_string(),
                event_step,
            };
            if labels.insert(f[0].to_string(), label).is_some() {
                return Err(perr(n, format!("duplicate scenario id {}", f[0])));
            }
        }
        Ok(Self { labels })
    }

    /// The label of a scenario.
    pub fn get(&self, id: &str) -> Option<&EventLabel> {
        self.labels.get(id)
    }
    /// Every (scenario id, label), in no particular order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &EventLabel)> {
        self.labels.iter().map(|(id, l)| (id.as_str(), l))
    }
    /// Share of labelled scenarios that hold an event (0 when empty).
    pub fn event_share(&self) -> f64 {
        if self.labels.is_empty() {
            return 0.0;
        }
        let events = self.labels.values().filter(|l| l.is_event()).count();
        events as f64 / self.labels.len() as f64
    }
    /// Number of labelled scenarios.
    pub fn len(&self) -> usize {
        self.labels.len()
    }
    /// Whether no scenario is labelled.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
    /// Adds a label (for tests and in-memory corpora); a repeated id is an error.
    pub fn insert(&mut self, id: &str, label: EventLabel) -> Result<()> {
        if self.labels.insert(id.to_string(), label).is_some() {
            return Err(ScoringError::DuplicateScenario {
                scenario: id.to_string(),
                context: "event table".into(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_synth_sidecar() {
        let t =
            "scenario_id,map_family,event,event_step\nabc,straight,none,\ndef,merge,cut_in,34\n";
        let e = EventTable::parse(t, Path::new("events.csv")).unwrap();
        assert_eq!(e.len(), 2);
        assert!(!e.get("abc").unwrap().is_event());
        assert_eq!(e.get("def").unwrap().event_step, Some(34));
        assert!(EventTable::parse("id,x\n", Path::new("e")).is_err());
        let dup = "scenario_id,map_family,event,event_step\na,s,none,\na,s,none,\n";
        assert!(matches!(
            EventTable::parse(dup, Path::new("e")),
            Err(ScoringError::Parse { line: 3, .. })
        ));
    }
}
