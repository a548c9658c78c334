//! The crate's error type: every variant names the scenario, file or field at fault.

use std::path::PathBuf;

/// Errors of the synthetic-corpus generator.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// A configuration value is out of range or inconsistent with another.
    #[error("invalid synth config: field `{field}`: {reason}")]
    Config {
        /// The field at fault.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A configuration file could not be parsed.
    #[error("cannot parse synth config {path}: {reason}")]
    ConfigParse {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        reason: String,
    },
    /// No attempt produced a scenario that passed the expert-log checks.
    #[error(
        "scenario {scenario_index} (family {family}, event {event}): all {attempts} attempts were rejected; last reason: {last_reason}"
    )]
    Exhausted {
        /// The scenario's index in the corpus.
        scenario_index: usize,
        /// Its map family.
        family: &'static str,
        /// Its event.
        event: &'static str,
        /// The attempts made (`max_attempts`).
        attempts: usize,
        /// The last attempt's rejection label.
        last_reason: String,
    },
    /// No map family can host the requested event.
    #[error("event {event} has no compatible map family with a positive weight")]
    NoFamilyForEvent {
        /// The event.
        event: &'static str,
    },
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The womd writer rejected a scenario.
    #[error("womd writer failed on {path} (scenario {scenario_id}): {reason}")]
    Write {
        /// The shard.
        path: PathBuf,
        /// The scenario being written.
        scenario_id: String,
        /// The writer's message.
        reason: String,
    },
    /// Serialising the summary failed.
    #[error("cannot serialise the summary for {path}: {reason}")]
    Summary {
        /// The summary file.
        path: PathBuf,
        /// The serialiser's message.
        reason: String,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SynthError>;
