//! The simulator crate's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong building states, stepping them or checking golden files.
#[derive(Debug, Error)]
pub enum SimError {
    /// Reading a file failed.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not valid JSON.
    #[error("parsing JSON {path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// A golden file lacks a field or holds it in an unexpected shape or type.
    #[error("{path}: field `{field}`: {reason}")]
    GoldenField {
        /// The golden file.
        path: String,
        /// The field's key (dotted path).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The `case` key names no golden layout this crate knows.
    #[error("{path}: unknown golden case `{case}`")]
    UnknownCase {
        /// The golden file.
        path: String,
        /// The `case` value found.
        case: String,
    },
    /// A scenario cannot be turned into a simulator state.
    #[error("scenario {scenario_id}: {reason}")]
    Scenario {
        /// The scenario.
        scenario_id: String,
        /// Why it cannot be converted.
        reason: String,
    },
    /// Arrays of a state disagree in length.
    #[error("state shape: {what}: expected {expected}, got {got}")]
    Shape {
        /// The array at fault (e.g. `trajectory.x`).
        what: String,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// A batch policy returned the wrong number of actions.
    #[error("policy returned {got} actions for {expected} states at step {timestep}")]
    PolicyActions {
        /// The number of states passed to the policy.
        expected: usize,
        /// The number of actions it returned.
        got: usize,
        /// The step being simulated.
        timestep: usize,
    },
    /// A rollout was asked to step past the last logged step.
    #[error("scenario {scenario_id}: cannot step from timestep {timestep}, the log has {num_steps} steps")]
    PastEnd {
        /// The scenario.
        scenario_id: String,
        /// The current step.
        timestep: usize,
        /// The log's number of steps T.
        num_steps: usize,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SimError>;
