//! One family's scores at both levels, as every score function returns them and every
//! score file stores them: timestep rows keyed by (scenario id, t), scenario rows keyed by
//! id, each with its named components, plus the header facts (kind, config, seed, the
//! source keys' fingerprint, derived statistics such as normalisers).

use features::sampler::{ScenarioScores, TimestepScores};
use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};
use crate::keys::TransitionKeys;
pub use crate::table::{TimestepRow, TimestepTable};

/// The score families.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum ScoreKind {
    /// Log-derived heuristic components (CQL-H / CQL-HS).
    Heuristic,
    /// Scout-ensemble disagreement (CQL-E / CQL-ES).
    Ensemble,
    /// Action rarity under a histogram of expert actions (CQL-AR / CQL-ARS).
    Rarity,
    /// A combination of the other three (CQL-HY / CQL-HYS, beyond the study).
    Hybrid,
}

impl ScoreKind {
    /// Every kind, in report order.
    pub const ALL: [ScoreKind; 4] = [
        ScoreKind::Heuristic,
        ScoreKind::Ensemble,
        ScoreKind::Rarity,
        ScoreKind::Hybrid,
    ];
    /// Snake-case name (file names, CLI `--kind`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Heuristic => "heuristic",
            Self::Ensemble => "ensemble",
            Self::Rarity => "rarity",
            Self::Hybrid => "hybrid",
        }
    }
    /// The published table's family of the agents sampled by this score.
    pub fn family(self) -> &'static str {
        match self {
            Self::Heuristic => "heuristic",
            Self::Ensemble => "uncertainty",
            Self::Rarity => "behavior",
            Self::Hybrid => "hybrid",
        }
    }
    /// Parses [`ScoreKind::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
    /// The study's agent name trained on this family's scores at `level`
    /// (`CQL-H`, `CQL-HS`, …; the hybrid, beyond the study, is `CQL-HY` / `CQL-HYS`).
    pub fn agent(self, level: Level) -> &'static str {
        match (self, level) {
            (Self::Heuristic, Level::Timestep) => "CQL-H",
            (Self::Heuristic, Level::Scenario) => "CQL-HS",
            (Self::Ensemble, Level::Timestep) => "CQL-E",
            (Self::Ensemble, Level::Scenario) => "CQL-ES",
            (Self::Rarity, Level::Timestep) => "CQL-AR",
            (Self::Rarity, Level::Scenario) => "CQL-ARS",
            (Self::Hybrid, Level::Timestep) => "CQL-HY",
            (Self::Hybrid, Level::Scenario) => "CQL-HYS",
        }
    }
}

/// Timestep (per transition) or scenario level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// One score per transition, keyed by (scenario id, t).
    Timestep,
    /// One score per scenario, keyed by id.
    Scenario,
}

impl Level {
    /// Snake-case name (file names, score-file headers).
    pub fn name(self) -> &'static str {
        match self {
            Self::Timestep => "timestep",
            Self::Scenario => "scenario",
        }
    }
}

/// A scenario's score and components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRow {
    /// The scenario.
    pub scenario_id: String,
    /// The criticality score, in [0, 1].
    pub score: f32,
    /// Values named by [`ScoreSet::scenario_components`].
    pub components: Vec<f32>,
}

/// One family's scores, timestep rows sorted by (id, t), scenario rows sorted by id.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreSet {
    /// The family that made the scores.
    pub kind: ScoreKind,
    /// The resolved config that made the scores.
    pub config: serde_json::Value,
    /// Seed of any randomness involved (`None` when the scores are deterministic without one).
    pub seed: Option<u64>,
    /// [`TransitionKeys::fingerprint`] of the keys scored.
    pub source_fingerprint: String,
    /// Statistics derived from the data (normalisers, counts), for the record.
    pub derived: serde_json::Value,
    /// Names of each timestep row's components, in order.
    pub timestep_components: Vec<String>,
    /// Names of each scenario row's components, in order.
    pub scenario_components: Vec<String>,
    /// One row per transition key, sorted by (scenario id, t).
    pub timestep: TimestepTable,
    /// One row per scenario, sorted by id.
    pub scenario: Vec<ScenarioRow>,
}

fn check_finite(v: f32, id: &str, t: Option<usize>, context: &str) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ScoringError::NonFinite {
            value: v as f64,
            scenario: id.to_string(),
            t,
            context: context.to_string(),
        })
    }
}

impl ScoreSet {
    /// Sorts the rows by key and checks them: no duplicates, finite scores in [0, 1],
    /// component counts matching their names, and — when `keys` is given — exactly the
    /// keys' transitions and scenarios.
    pub fn finish(mut self, keys: Option<&TransitionKeys>) -> Result<Self> {
        let ctx = format!("{} scores", self.kind.name());
        self.timestep.sort();
        self.scenario
            .sort_by(|a, b| a.scenario_id.cmp(&b.scenario_id));
        let mut previous: Option<(&str, usize)> = None;
        for key in self.timestep.keys() {
            if previous == Some(key) {
                return Err(ScoringError::DuplicateKey {
                    scenario: key.0.to_string(),
                    t: key.1,
                    context: ctx,
                });
            }
            previous = Some(key);
        }
        if let Some(w) = self
            .scenario
            .windows(2)
            .find(|w| w[0].scenario_id == w[1].scenario_id)
        {
            return Err(ScoringError::DuplicateScenario {
                scenario: w[0].scenario_id.clone(),
                context: ctx,
            });
        }
        if self.timestep.width() != self.timestep_components.len() {
            return Err(ScoringError::Shape {
                context: ctx,
                reason: format!(
                    "timestep rows with {} components (expected {})",
                    self.timestep.width(),
                    self.timestep_components.len()
                ),
            });
        }
        for r in self.timestep.iter() {
            check_finite(r.score, r.scenario_id, Some(r.t), &ctx)?;
            if !(0.0..=1.0).contains(&r.score) {
                return Err(ScoringError::Shape {
                    context: ctx,
                    reason: format!(
                        "({}, {}): score {} (expected a score in [0, 1])",
                        r.scenario_id, r.t, r.score
                    ),
                });
            }
        }
        for r in &self.scenario {
            check_finite(r.score, &r.scenario_id, None, &ctx)?;
            if !(0.0..=1.0).contains(&r.score)
                || r.components.len() != self.scenario_components.len()
            {
                return Err(ScoringError::Shape {
                    context: ctx,
                    reason: format!(
                        "{}: score {} with {} components (expected a score in [0, 1] and {})",
                        r.scenario_id,
                        r.score,
                        r.components.len(),
                        self.scenario_components.len()
                    ),
                });
            }
        }
        if let Some(keys) = keys {
            keys.check_sorted_timestep(self.timestep.keys(), &ctx)?;
            keys.check_sorted_scenarios(
                self.scenario.iter().map(|r| r.scenario_id.as_str()),
                &ctx,
            )?;
        }
        Ok(self)
    }

    /// Appends the rows of `other`, another part of the same scores (the same kind, config
    /// and component names; anything else is an error). [`ScoreSet::finish`] the whole after
    /// the last part.
    pub fn append(&mut self, other: ScoreSet) -> Result<()> {
        let same = self.kind == other.kind
            && self.config == other.config
            && self.timestep_components == other.timestep_components
            && self.scenario_components == other.scenario_components;
        if !same {
            return Err(ScoringError::Incompatible {
                context: format!("{} score parts", self.kind.name()),
                reason: format!(
                    "a {} part with components {:?} / {:?} joining {:?} / {:?}, or another config",
                    other.kind.name(),
                    other.timestep_components,
                    other.scenario_components,
                    self.timestep_components,
                    self.scenario_components
                ),
            });
        }
        self.timestep.append(other.timestep);
        self.scenario.extend(other.scenario);
        Ok(())
    }

    /// Sorts and checks the timestep rows only (before scenario rows are aggregated from
    /// them): as [`ScoreSet::finish`] for that level, plus exact coverage of `keys`.
    pub fn finish_timestep(self, keys: &TransitionKeys) -> Result<Self> {
        let set = Self {
            scenario: Vec::new(),
            ..self
        }
        .finish(None)?;
        keys.check_sorted_timestep(set.timestep.keys(), &format!("{} scores", set.kind.name()))?;
        Ok(set)
    }

    /// The timestep scores as the sampler takes them.
    pub fn timestep_scores(&self) -> TimestepScores {
        self.timestep
            .iter()
            .map(|r| ((r.scenario_id.to_string(), r.t), r.score))
            .collect()
    }
    /// The scenario scores as the sampler takes them.
    pub fn scenario_scores(&self) -> ScenarioScores {
        self.scenario
            .iter()
            .map(|r| (r.scenario_id.clone(), r.score))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(ids: &[&str], components: &[&str]) -> ScoreSet {
        let mut timestep = TimestepTable::new(components.len());
        for id in ids {
            timestep.push(id, 0, 0.5, &vec![0.0; components.len()]);
        }
        ScoreSet {
            kind: ScoreKind::Heuristic,
            config: serde_json::json!({"w": 1}),
            seed: None,
            source_fingerprint: String::new(),
            derived: serde_json::json!({}),
            timestep_components: components.iter().map(|s| s.to_string()).collect(),
            scenario_components: Vec::new(),
            timestep,
            scenario: ids
                .iter()
                .map(|id| ScenarioRow {
                    scenario_id: id.to_string(),
                    score: 0.5,
                    components: Vec::new(),
                })
                .collect(),
        }
    }

    #[test]
    fn parts_of_the_same_scores_append_and_others_are_refused() {
        let mut all = part(&["b"], &["x"]);
        all.append(part(&["a"], &["x"])).unwrap();
        let all = all.finish(None).unwrap();
        let ids: Vec<&str> = all.timestep.keys().map(|k| k.0).collect();
        assert_eq!(ids, ["a", "b"]);
        assert_eq!(all.scenario.len(), 2);
        let mut one = part(&["b"], &["x"]);
        let err = one.append(part(&["a"], &["x", "y"])).unwrap_err();
        assert!(matches!(err, ScoringError::Incompatible { .. }), "{err}");
        let mut other = part(&["a"], &["x"]);
        other.config = serde_json::json!({"w": 2});
        assert!(one.append(other).is_err());
        assert_eq!(one.timestep.len(), 1, "a refused part adds nothing");
    }
}
