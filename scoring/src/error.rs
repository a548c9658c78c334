//! The crate's one error type: every variant names the file, line, scenario or key involved.

use std::path::PathBuf;

/// Errors of score computation, score files and reports.
#[derive(Debug, thiserror::Error)]
pub enum ScoringError {
    /// A configuration value out of its range (`field` is the config path).
    #[error("config {field}: {reason}")]
    Config { field: String, reason: String },

    /// A scenario whose arrays cannot be scored (lengths, SDC index).
    #[error("scenario {scenario}: malformed input: {reason}")]
    MalformedScenario { scenario: String, reason: String },

    /// The same scenario id twice in one input (a dataset, a scenario stream, a split).
    #[error("duplicate scenario id {scenario} in {context}")]
    DuplicateScenario { scenario: String, context: String },

    /// The same (scenario id, timestep) key twice in one input.
    #[error("duplicate transition key ({scenario}, {t}) in {context}")]
    DuplicateKey {
        scenario: String,
        t: usize,
        context: String,
    },

    /// A key that the dataset does not hold.
    #[error("{context}: key {} is not in the dataset", key_text(.scenario, .t))]
    UnknownKey {
        scenario: String,
        /// `None` for scenario-level keys.
        t: Option<usize>,
        context: String,
    },

    /// Dataset keys that a score input does not cover.
    #[error("{context}: {count} dataset keys have no score (first: {})", key_text(.scenario, .t))]
    MissingKeys {
        count: usize,
        scenario: String,
        t: Option<usize>,
        context: String,
    },

    /// A non-finite value where a number is needed.
    #[error("{context}: non-finite value {value} at {}", key_text(.scenario, .t))]
    NonFinite {
        value: f64,
        scenario: String,
        t: Option<usize>,
        context: String,
    },

    /// Array shapes that do not agree (predictions, key lists).
    #[error("{context}: shape mismatch: {reason}")]
    Shape { context: String, reason: String },

    /// Too few scouts may vote on a scenario under the out-of-fold rule.
    #[error("scenario {scenario}: {voters} out-of-fold scouts, at least {required} required")]
    TooFewVoters {
        scenario: String,
        voters: usize,
        required: usize,
    },

    /// A statistic over an empty set (e.g. no training transitions to normalise by).
    #[error("{context}: no values to compute {what} from")]
    Empty { context: String, what: String },

    /// Score sets that cannot be combined or compared (different keys, kinds, levels).
    #[error("{context}: incompatible score sets: {reason}")]
    Incompatible { context: String, reason: String },

    /// A score or events file that does not parse.
    #[error("{}:{line}: {reason}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        reason: String,
    },

    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// Drawing a figure.
    #[error("{}: figure: {reason}", path.display())]
    Plot { path: PathBuf, reason: String },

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
