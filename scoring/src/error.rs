//! The crate's one error type: every variant names the file, line, scenario or key involved.

use std::path::PathBuf;

/// Errors of score computation, score files and reports.
#[derive(Debug, thiserror::Error)]
pub enum ScoringError {
    /// A configuration value out of its range (`field` is the config path).
    #[error("config {field}: {reason}")]
    Config {
        /// The config path of the value.
        field: String,
        /// What is wrong with it.
        reason: String,
    },

    /// A scenario whose arrays cannot be scored (lengths, SDC index).
    #[error("scenario {scenario}: malformed input: {reason}")]
    MalformedScenario {
        /// The scenario id.
        scenario: String,
        /// What is malformed.
        reason: String,
    },

    /// The same scenario id twice in one input (a dataset, a scenario stream, a split).
    #[error("duplicate scenario id {scenario} in {context}")]
    DuplicateScenario {
        /// The repeated scenario id.
        scenario: String,
        /// The input it repeats in.
        context: String,
    },

    /// The same (scenario id, timestep) key twice in one input.
    #[error("duplicate transition key ({scenario}, {t}) in {context}")]
    DuplicateKey {
        /// The key's scenario id.
        scenario: String,
        /// The key's timestep.
        t: usize,
        /// The input it repeats in.
        context: String,
    },

    /// A key that the dataset does not hold.
    #[error("{context}: key {} is not in the dataset", key_text(.scenario, .t))]
    UnknownKey {
        /// The key's scenario id.
        scenario: String,
        /// `None` for scenario-level keys.
        t: Option<usize>,
        /// The input that holds the key.
        context: String,
    },

    /// Dataset keys that a score input does not cover.
    #[error("{context}: {count} dataset keys have no score (first: {})", key_text(.scenario, .t))]
    MissingKeys {
        /// How many dataset keys are missing.
        count: usize,
        /// The first missing key's scenario id.
        scenario: String,
        /// The first missing key's timestep (`None` for scenario-level keys).
        t: Option<usize>,
        /// The score input at fault.
        context: String,
    },

    /// A non-finite value where a number is needed.
    #[error("{context}: non-finite value {value} at {}", key_text(.scenario, .t))]
    NonFinite {
        /// The offending value (NaN or ±∞).
        value: f64,
        /// Its key's scenario id.
        scenario: String,
        /// Its key's timestep (`None` for scenario-level keys).
        t: Option<usize>,
        /// The input or computation it occurs in.
        context: String,
    },

    /// Array shapes that do not agree (predictions, key lists).
    #[error("{context}: shape mismatch: {reason}")]
    Shape {
        /// The input or computation at fault.
        context: String,
        /// Which shapes disagree.
        reason: String,
    },

    /// Too few scouts may vote on a scenario under the out-of-fold rule.
    #[error("scenario {scenario}: {voters} out-of-fold scouts, at least {required} required")]
    TooFewVoters {
        /// The scenario id.
        scenario: String,
        /// Out-of-fold scouts: those trained without the scenario.
        voters: usize,
        /// The config's `min_voters`.
        required: usize,
    },

    /// A statistic over an empty set (e.g. no training transitions to normalise by).
    #[error("{context}: no values to compute {what} from")]
    Empty {
        /// The input or computation at fault.
        context: String,
        /// The statistic that cannot be computed.
        what: String,
    },

    /// Score sets that cannot be combined or compared (different keys, kinds, levels).
    #[error("{context}: incompatible score sets: {reason}")]
    Incompatible {
        /// The operation (combination, comparison) at fault.
        context: String,
        /// How the sets differ.
        reason: String,
    },

    /// A score or events file that does not parse.
    #[error("{}:{line}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line number (0 when the error concerns no line, e.g. serialising).
        line: usize,
        /// What does not parse.
        reason: String,
    },

    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },

    /// Drawing a figure.
    #[error("{}: figure: {reason}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The plotting backend's message.
        reason: String,
    },

    /// An error of the features crate (opening or reading the transition store).
    #[error(transparent)]
    Features(#[from] features::FeaturesError),

    /// An error of the womd crate (reading scenarios).
    #[error(transparent)]
    Womd(#[from] womd::WomdError),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, ScoringError>;

/// Maps an I/O error to [`ScoringError::Io`] for `path`.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ScoringError + '_ {
    move |source| ScoringError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A score key for people: `(scenario abc, t 12)`, or `(scenario abc)` at scenario level.
pub(crate) fn key_text(scenario: &str, t: &Option<usize>) -> String {
    match t {
        Some(t) => format!("(scenario {scenario}, t {t})"),
        None => format!("(scenario {scenario})"),
    }
}

#[cfg(test)]
mod tests {
    use super::key_text;

    #[test]
    fn keys_read_without_debug_output() {
        assert_eq!(key_text("abc", &Some(12)), "(scenario abc, t 12)");
        assert_eq!(key_text("abc", &None), "(scenario abc)");
    }
}
