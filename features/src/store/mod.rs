//! The on-disk transition store: sharded fixed-size records read with positioned reads
//! ([`record`]), a manifest for resumable builds ([`manifest`], [`writer`]),
//! normalisation statistics ([`stats`]), the opened, indexed store ([`dataset`]) and
//! stores built in parts on many machines and merged ([`partial`]).

pub mod dataset;
pub mod files;
pub mod manifest;
pub mod partial;
pub mod record;
pub mod stats;
pub mod writer;

pub use dataset::{Dataset, ScenarioEntry, TransitionLoc, TransitionRef};
pub use files::FileSource;
pub use partial::{build_part, merge_parts, part_is_complete, MergeReport, PartOrder};
pub use stats::{Normalization, StatSums};
pub use writer::{build_store, BuildReport, Progress, ScenarioSource, StoreConfig, VecSource};
