//! The crate's one error type: every variant names the scenario, step, file or key involved.

use std::path::PathBuf;

/// Errors of featurization, the transition store and the samplers.
#[derive(Debug, thiserror::Error)]
pub enum FeaturesError {
    /// The scenario's arrays are inconsistent (lengths, SDC index).
    #[error("scenario {scenario}: malformed input: {reason}")]
    MalformedScenario {
        /// Id of the scenario.
        scenario: String,
        /// What is inconsistent.
        reason: String,
    },

    /// The ego frame is undefined because the SDC is not valid at this step.
    #[error("scenario {scenario}: SDC is not valid at step {step}")]
    SdcInvalid {
        /// Id of the scenario.
        scenario: String,
        /// The step at which the SDC is invalid.
        step: usize,
    },

    /// A step index past the end of the scenario or trajectory.
    #[error("scenario {scenario}: step {step} out of range (num_steps {num_steps})")]
    StepOutOfRange {
        /// Id of the scenario.
        scenario: String,
        /// The step asked for.
        step: usize,
        /// Number of steps available.
        num_steps: usize,
    },

    /// A simulator state that does not line up with the scenario it is featurized against.
    #[error("scenario {scenario}: simulator state mismatch: {reason}")]
    SimStateMismatch {
        /// Id of the scenario.
        scenario: String,
        /// What does not line up.
        reason: String,
    },

    /// Reading or writing a file of the store.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory at fault.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },

    /// A JSON sidecar (manifest, shard metadata) that does not parse or serialize.
    #[error("{}: {source}", path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// The parse or serialisation error.
        #[source]
        source: serde_json::Error,
    },

    /// A store file whose contents contradict the manifest or the record layout.
    #[error("{}: corrupt store: {reason}", path.display())]
    CorruptStore {
        /// The file at fault.
        path: PathBuf,
        /// What contradicts the manifest or layout.
        reason: String,
    },

    /// Resuming into a directory built with a different configuration or input.
    #[error("{}: manifest config hash {found} differs from this run's {expected}; use a fresh output directory", path.display())]
    ConfigMismatch {
        /// The manifest whose hash differs.
        path: PathBuf,
        /// The config hash expected (this run's, or the first part's when merging parts).
        expected: String,
        /// The config hash that manifest records.
        found: String,
    },

    /// Opening a store whose build has not finished.
    #[error("{}: store incomplete: {done} of {total} shards finished", path.display())]
    Incomplete {
        /// The store's manifest.
        path: PathBuf,
        /// Shards finished so far.
        done: usize,
        /// Shards the store needs (one per input unit).
        total: usize,
    },

    /// Loading scenarios of an input unit failed.
    #[error("input unit {unit}: {reason}")]
    Source {
        /// Name of the input unit.
        unit: String,
        /// Why loading failed.
        reason: String,
    },

    /// The same scenario id appears twice in the store or the input.
    #[error("duplicate scenario id {scenario} (in {first} and {second})")]
    DuplicateScenario {
        /// The repeated scenario id.
        scenario: String,
        /// Where it was first seen (input unit or part).
        first: String,
        /// Where it was seen again.
        second: String,
    },

    /// A sampler score missing for a key it must weight.
    #[error("no score for scenario {scenario}{}", step_text(.step))]
    MissingScore {
        /// Id of the scenario.
        scenario: String,
        /// The timestep of the key; `None` for a scenario-level key.
        step: Option<usize>,
    },

    /// A score that cannot serve as a sampling weight.
    #[error("invalid score {value} for scenario {scenario}{}: {reason}", step_text(.step))]
    InvalidScore {
        /// Id of the scenario.
        scenario: String,
        /// The timestep of the key; `None` for a scenario-level key.
        step: Option<usize>,
        /// The offending score.
        value: f32,
        /// Why it cannot be a weight (not finite, or negative after the +0.01 offset).
        reason: &'static str,
    },

    /// A sampler or batch request that cannot be satisfied.
    #[error("invalid sampler input: {0}")]
    InvalidSampler(String),

    /// A scenario index or transition index outside the store.
    #[error("{what} index {index} out of range ({len})")]
    IndexOutOfRange {
        /// What kind of index: `"scenario"`, `"transition"`, `"shard"` or `"unit"`.
        what: &'static str,
        /// The index asked for.
        index: usize,
        /// Number of items available.
        len: usize,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, FeaturesError>;

/// Wraps an I/O error with its path.
pub(crate) fn io_err(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> FeaturesError {
    let path = path.into();
    move |source| FeaturesError::Io { path, source }
}

/// " step 12" for a timestep key, " (scenario level)" for a scenario key.
fn step_text(step: &Option<usize>) -> String {
    match step {
        Some(t) => format!(" step {t}"),
        None => " (scenario level)".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::FeaturesError;

    #[test]
    fn score_errors_name_the_key_without_debug_output() {
        let at = |step| {
            FeaturesError::MissingScore {
                scenario: "abc".into(),
                step,
            }
            .to_string()
        };
        assert_eq!(at(Some(12)), "no score for scenario abc step 12");
        assert_eq!(at(None), "no score for scenario abc (scenario level)");
    }
}
