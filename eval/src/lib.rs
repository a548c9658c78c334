//! The evaluation stage: closed-loop episodes on held-out scenarios, both metric
//! protocols, aggregation with confidence intervals, the results table and its
//! comparison with the published table, rollout logs and figures.
//!
//! Inputs: decoded [`womd::Scenario`]s and an SDC driver ([`policy::SdcDriver`]: a
//! learned [`policy::ObservationPolicy`] or a built-in reference). Outputs:
//! per-episode records ([`episode::EpisodeRecord`], `episodes.csv`), the aggregated
//! `table.csv` and `comparison.csv` ([`table`]), MCAP rollout logs ([`mcap_log`]),
//! figures ([`figures`]), and `report.md` ([`report`]); the `render` crate draws rollouts.
//!
//! Flow: [`episode::evaluate`] → [`aggregate::aggregate`] → [`table::write_table`] /
//! [`table::compare`] → [`report::write_report`].

#![warn(missing_docs)]

pub mod aggregate;
pub mod backend;
pub mod cause;
pub mod closed_loop;
pub mod effects;
pub mod episode;
pub mod error;
pub mod figures;
pub mod geom;
pub mod grid;
pub mod map;
pub mod mcap_log;
pub mod metrics;
pub mod offroad_clauses;
pub mod outcome;
pub mod parity;
pub mod policy;
pub mod report;
pub mod stats;
pub mod strata;
pub mod study_stats;
pub mod table;

pub use aggregate::{aggregate, AggregateRow, BootstrapConfig, Interval, SeedLabel};
pub use backend::{BackendError, NativeBackend, StepBackend};
pub use closed_loop::ClosedLoopSummary;
pub use episode::{
    evaluate, evaluate_with, sample_ids, EpisodeRecord, EvalConfig, EvalOutput, Rollout,
    SimAgentsChoice,
};
pub use error::{EvalError, Result};
pub use metrics::{Metric, Protocol};
pub use outcome::Outcome;
pub use policy::{ObservationPolicy, PolicyError, ReferenceDriver, SdcDriver};
pub use strata::Strata;
pub use study_stats::{Analysis, AnalysisConfig};
