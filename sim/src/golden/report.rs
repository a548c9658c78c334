//! The golden check report: per field, the worst absolute error (continuous fields) or
//! the number of disagreeing values (binary fields), with labelled fragile /
//! near-threshold / boundary entries counted separately and not failing the check.

use std::fmt;

use crate::geometry::angle_diff_abs;

/// How many disagreeing locations a field keeps for display.
const MAX_EXAMPLES: usize = 5;

/// Tolerance of a continuous field: an entry passes when
/// `|got − expected| ≤ max(abs, rel·|expected|)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Absolute tolerance.
    pub abs: f64,
    /// Relative tolerance, a fraction of `|expected|`.
    pub rel: f64,
    /// Compare as angles (difference wrapped to [0, π]).
    pub angular: bool,
}

impl Tolerance {
    /// Inverse / forward values: 1e-5 relative or 1e-4 absolute.
    pub const ONE_STEP: Self = Self {
        abs: 1e-4,
        rel: 1e-5,
        angular: false,
    };
    /// Rollout positions, velocities and distances: 1e-3 m.
    pub const ROLLOUT_M: Self = Self {
        abs: 1e-3,
        rel: 0.0,
        angular: false,
    };
    /// Rollout headings: 1e-4 rad.
    pub const ROLLOUT_RAD: Self = Self {
        abs: 1e-4,
        rel: 0.0,
        angular: true,
    };
    /// Geometry (corners, signed distances): 1e-5 absolute.
    pub const GEOMETRY: Self = Self {
        abs: 1e-5,
        rel: 1e-6,
        angular: false,
    };

    /// Same tolerance compared as angles.
    pub const fn angular(self) -> Self {
        Self {
            angular: true,
            ..self
        }
    }
}

/// The result of one field's comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A float field, compared entry by entry within a [`Tolerance`].
    Continuous {
        /// The tolerance applied.
        tolerance: Tolerance,
        /// The largest error seen (wrapped angular difference when `tolerance.angular`).
        worst_abs: f64,
        /// Where `worst_abs` occurred (empty while every entry matched exactly).
        worst_at: String,
        /// Entries outside the tolerance (these fail the check).
        failures: usize,
    },
    /// A boolean field, compared for equality.
    Binary {
        /// Disagreements on unlabelled entries (these fail the check).
        disagree: usize,
        /// Entries carrying a fragile / near-threshold / boundary label.
        labelled: usize,
        /// Disagreements among the labelled entries (reported, not failing).
        labelled_disagree: usize,
    },
}

/// One compared field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldCheck {
    /// The field's name, its key path in the golden file (e.g. `inverse_action.accel`).
    pub field: String,
    /// Entries compared.
    pub count: usize,
    /// The comparison's result.
    pub outcome: Outcome,
    /// A few failing locations.
    pub examples: Vec<String>,
}

impl FieldCheck {
    /// Whether the field passed: no failures (continuous) or no unlabelled disagreements (binary).
    pub fn passed(&self) -> bool {
        match &self.outcome {
            Outcome::Continuous { failures, .. } => *failures == 0,
            Outcome::Binary { disagree, .. } => *disagree == 0,
        }
    }

    /// A continuous field accumulator.
    pub fn continuous(field: impl Into<String>, tolerance: Tolerance) -> Self {
        Self {
            field: field.into(),
            count: 0,
            outcome: Outcome::Continuous {
                tolerance,
                worst_abs: 0.0,
                worst_at: String::new(),
                failures: 0,
            },
            examples: Vec::new(),
        }
    }

    /// A binary field accumulator.
    pub fn binary(field: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            count: 0,
            outcome: Outcome::Binary {
                disagree: 0,
                labelled: 0,
                labelled_disagree: 0,
            },
            examples: Vec::new(),
        }
    }

    /// Adds one continuous comparison; `at` names the entry lazily.
    pub fn add_value(&mut self, got: f64, expected: f64, at: impl FnOnce() -> String) {
        let Outcome::Continuous {
            tolerance,
            worst_abs,
            worst_at,
            failures,
        } = &mut self.outcome
        else {
            return;
        };
        self.count += 1;
        let err = if got == expected {
            0.0
        } else if tolerance.angular {
            angle_diff_abs(got, expected)
        } else {
            (got - expected).abs()
        };
        let err = if err.is_nan() { f64::INFINITY } else { err };
        let allowed = tolerance.abs.max(tolerance.rel * expected.abs());
        let fail = err > allowed;
        if err > *worst_abs || (fail && worst_at.is_empty()) {
            *worst_abs = err;
            *worst_at = at();
            if fail && self.examples.len() < MAX_EXAMPLES {
                self.examples
                    .push(format!("{worst_at}: got {got}, expected {expected}"));
            }
        } else if fail && self.examples.len() < MAX_EXAMPLES {
            self.examples
                .push(format!("{}: got {got}, expected {expected}", at()));
        }
        if fail {
            *failures += 1;
        }
    }

    /// Adds one binary comparison; `labelled` entries never fail the check.
    pub fn add_flag(
        &mut self,
        got: bool,
        expected: bool,
        labelled: bool,
        at: impl FnOnce() -> String,
    ) {
        let Outcome::Binary {
            disagree,
            labelled: n_labelled,
            labelled_disagree,
        } = &mut self.outcome
        else {
            return;
        };
        self.count += 1;
        if labelled {
            *n_labelled += 1;
        }
        if got != expected {
            if labelled {
                *labelled_disagree += 1;
            } else {
                *disagree += 1;
                if self.examples.len() < MAX_EXAMPLES {
                    self.examples
                        .push(format!("{}: got {got}, expected {expected}", at()));
                }
            }
        }
    }
}

/// The report of one golden file.
#[derive(Debug, Clone, PartialEq)]
pub struct GoldenReport {
    /// The golden file's path.
    pub path: String,
    /// The file's `case` key (e.g. `geometry_cases`).
    pub case: String,
    /// One check per compared field, in the order compared.
    pub checks: Vec<FieldCheck>,
}

impl GoldenReport {
    /// Whether every field is within tolerance (labelled entries excepted).
    pub fn passed(&self) -> bool {
        self.checks.iter().all(FieldCheck::passed)
    }

    /// The check of a field by name.
    pub fn field(&self, name: &str) -> Option<&FieldCheck> {
        self.checks.iter().find(|c| c.field == name)
    }
}

impl fmt::Display for GoldenReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "golden {} (case {}): {}",
            self.path,
            self.case,
            if self.passed() { "PASS" } else { "FAIL" }
        )?;
        for c in &self.checks {
            let status = if c.passed() { "ok  " } else { "FAIL" };
            match &c.outcome {
                Outcome::Continuous {
                    tolerance,
                    worst_abs,
                    worst_at,
                    failures,
                } => writeln!(
                    f,
                    "  {status} {:<52} n={:<6} worst |err| {:.3e} (tol {:.0e} abs / {:.0e} rel){}{}",
                    c.field,
                    c.count,
                    worst_abs,
                    tolerance.abs,
                    tolerance.rel,
                    if worst_at.is_empty() {
                        String::new()
                    } else {
                        format!(" at {worst_at}")
                    },
                    if *failures > 0 {
                        format!(", {failures} beyond tolerance")
                    } else {
                        String::new()
                    }
                )?,
                Outcome::Binary {
                    disagree,
                    labelled,
                    labelled_disagree,
                } => writeln!(
                    f,
                    "  {status} {:<52} n={:<6} disagree {disagree}; labelled {labelled} (disagree {labelled_disagree})",
                    c.field, c.count
                )?,
            }
            for e in &c.examples {
                writeln!(f, "         {e}")?;
            }
        }
        Ok(())
    }
}
