//! The on-disk transition store: sharded, memory-mapped fixed-size records
//! ([`record`]), a manifest for resumable builds ([`manifest`], [`writer`]),
//! normalisation statistics ([`stats`]) and the opened, indexed store ([`dataset`]).

pub mod dataset;
pub mod files;
pub mod manifest;
pub mod record;
pub mod stats;
pub mod writer;

pub use dataset::{Dataset, ScenarioEntry, TransitionLoc, TransitionRef};
pub use files::FileSource;
pub use stats::{Normalization, StatSums};
pub use writer::{build_store, BuildReport, Progress, ScenarioSource, StoreConfig, VecSource};
