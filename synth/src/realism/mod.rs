//! Realism statistics: the same measurements on a synthetic corpus and on real WOMD
//! records, side by side (issue 19). Everything is computed from a [`womd::Scenario`], so
//! the payload (synthetic Scenario protos, real Scenario protos or tf.Examples) does not
//! matter, except that tf.Example input carries no lane neighbours (no lane changes).
//!
//! - [`scenario_stats`]: one scenario's SDC speeds, progression over the horizon, expert
//!   actions, stops, object counts by type and distance, signals and red phases on the SDC's
//!   route, lane changes, and the closest approach to solid lines and road edges.
//! - [`route`]: the lanes the SDC drove on, the signals controlling them, lane changes.
//! - [`summary`]: a corpus reduced to named values in a fixed order.
//! - [`compare`]: the side-by-side table (markdown, CSV) and histograms.

pub mod compare;
pub mod polyline;
pub mod route;
pub mod scenario_stats;
pub mod summary;

pub use compare::{csv, histograms, markdown, table, Row, SideBySide};
pub use scenario_stats::{ScenarioStats, HORIZON_STEPS, STATIONARY_SPEED_MPS};
pub use summary::{summarize, Statistic};

use crate::config::SynthConfig;
use crate::error::Result;
use crate::generate::generate_scenario;
use rayon::prelude::*;

/// Generates the corpus `cfg` describes in memory (nothing is written) and measures every
/// scenario, in index order; the same scenarios `generate` would write.
pub fn synthetic_stats(cfg: &SynthConfig) -> Result<Vec<ScenarioStats>> {
    cfg.validate()?;
    (0..cfg.scenarios)
        .into_par_iter()
        .map(|i| generate_scenario(cfg, i).map(|g| ScenarioStats::of(&g.scenario)))
        .collect()
}
