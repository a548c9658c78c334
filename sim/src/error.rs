//! The simulator crate's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong building states, stepping them or checking golden files.
#[derive(Debug, Error)]
pub enum SimError {
    #[error("reading {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("parsing JSON {path}: {source}")]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// A golden file lacks a field or holds it in an unexpected shape or type.
    #[error("{path}: field `{field}`: {reason}")]
    GoldenField {
        path: String,
        field: String,
        reason: String,
    },
    /// The `case` key names no golden layout this crate knows.
    #[error("{path}: unknown golden case `{case}`")]
    UnknownCase { path: String, case: String },
    /// A scenario cannot be turned into a simulator state.
    #[error("scenario {scenario_id}: {reason}")]
    Scenario { scenario_id: String, reason: String },
    /// Arrays of a state disagree in length.
    #[error("state shape: {what}: expected {expected}, got {got}")]
    Shape {
        what: String,
        expected: usize,
        got: usize,
    },
    /// A batch policy returned the wrong number of actions.
    #[error("policy returned {got} actions for {expected} states at step {timestep}")]
    PolicyActions {
        expected: usize,
        got: usize,
        timestep: usize,
    },
    /// A rollout was asked to step past the last logged step.
    #[error("scenario {scenario_id}: cannot step from timestep {timestep}, the log has {num_steps} steps")]
    PastEnd {
        scenario_id: String,
        timestep: usize,
        num_steps: usize,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SimError>;
