//! The crate's error type: every variant names the scenario, file or field at fault.

use std::path::PathBuf;

/// Errors of the synthetic-corpus generator.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A configuration value is out of range or inconsistent with another.
    #[error("invalid synth config: field `{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    /// A configuration file could not be parsed.
    #[error("cannot parse synth config {path}: {reason}")]
    ConfigParse { path: PathBuf, reason: String },
    /// No attempt produced a scenario that passed the expert-log checks.
    #[error(
        "scenario {scenario_index} (family {family}, event {event}): all {attempts} attempts were rejected; last reason: {last_reason}"
    )]
    Exhausted {
        scenario_index: usize,
        family: &'static str,
        event: &'static str,
        attempts: usize,
        last_reason: String,
    },
    /// No map family can host the requested event.
    #[error("event {event} has no compatible map family with a positive weight")]
    NoFamilyForEvent { event: &'static str },
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The womd writer rejected a scenario.
    #[error("womd writer failed on {path} (scenario {scenario_id}): {reason}")]
    Write {
        path: PathBuf,
        scenario_id: String,
        reason: String,
    },
    /// Serialising the summary failed.
    #[error("cannot serialise the summary for {path}: {reason}")]
    Summary { path: PathBuf, reason: String },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SynthError>;
