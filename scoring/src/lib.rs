//! The scoring stage: criticality scores over the training data (method §6).
//!
//! Inputs: columnar [`womd::Scenario`]s (heuristic), expert actions from the transition
//! store or the scenarios (rarity), scout predictions as plain `K × N × 2` arrays
//! (ensemble; the scouts are trained elsewhere). Outputs: [`ScoreSet`]s — timestep scores
//! keyed by (scenario id, t), scenario scores keyed by id — written as JSON-lines files
//! with their config and source fingerprint, read back into the samplers' maps, and a
//! report (quantiles, correlations, top scenarios, event concentration, histograms).
//!
//! - [`heuristic`]: CQL-H / CQL-HS from five log components.
//! - [`ensemble`]: CQL-E / CQL-ES from scout disagreement; [`folds`] the scouts' splits.
//! - [`rarity`]: CQL-AR / CQL-ARS from a non-uniform action histogram.
//! - [`hybrid`]: a combination of the three (beyond the study).
//! - [`keys`], [`scoreset`], [`table`], [`io`]: alignment by key, the score type, its
//!   columnar timestep rows, the files.
//! - [`report`], [`events`]: what each score picks.
#![warn(missing_docs)]

pub mod agents;
pub mod config;
pub mod ensemble;
pub mod error;
pub mod events;
pub mod folds;
pub mod grid;
pub mod heuristic;
pub mod hybrid;
pub mod io;
pub mod keys;
pub mod rarity;
pub mod report;
pub mod scoreset;
pub mod stats;
pub mod table;

pub use agents::{Agent, AgentDef, Sampling, UnknownAgent, AGENTS};
pub use config::ScoringConfig;
pub use ensemble::{score_ensemble, EnsembleConfig, ScoutPredictions, VoteMode};
pub use error::{Result, ScoringError};
pub use folds::{kfold_splits, random_subset_splits, ScoutMembership, ScoutSplit, SubsetMethod};
pub use heuristic::{score_heuristic, HeuristicConfig};
pub use hybrid::{score_hybrid, HybridConfig, HybridMethod};
pub use io::{read_scenario_scores, read_score_set, read_timestep_scores, write_score_set};
pub use keys::TransitionKeys;
pub use rarity::{
    score_rarity, score_rarity_with, training_histogram, ActionHistogram, ActionRow, RarityConfig,
};
pub use report::{build_report, Report};
pub use scoreset::{Level, ScoreKind, ScoreSet};

/// Serializes a config for a score file's header.
pub(crate) fn to_json<T: serde::Serialize>(cfg: &T) -> Result<serde_json::Value> {
    serde_json::to_value(cfg).map_err(|e| ScoringError::Config {
        field: "(serialize)".into(),
        reason: e.to_string(),
    })
}
