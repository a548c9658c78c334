//! The synthetic WOMD-format corpus, the project's embedded default data (method §2).
//!
//! Input: a [`SynthConfig`] (size, seed, shard size, event and map-family mixes). Output:
//! Scenario-proto TFRecord shards `synth.tfrecord-NNNNN-of-MMMMM` written through `womd`,
//! an `events.csv` sidecar (scenario_id, map_family, event, event_step; for analysis only)
//! and a `summary.json` ([`SynthSummary`]: counts, rejections, expert-action statistics).
//!
//! Pipeline per scenario (private modules; the crate root re-exports what users need):
//! `map` draws a procedural road (straight, curved, on-ramp merge, signalised
//! intersection); `scene` places the SDC, the event's actors and background traffic;
//! `world` simulates IDM traffic, signals, lane changes and the SDC's reactive driver at
//! 10 Hz; `record` logs 91 steps into a [`womd::Scenario`]; [`check`] rejects logs with a
//! collision, an off-road moving vehicle or (mundane scenarios) an expert action outside
//! the action box, using `sim`'s metrics, and the attempt is regenerated ([`rejections`]
//! describes each rejected attempt). [`generate_part`] and [`merge_parts`] make the corpus
//! as `--shard i/N` parts on many machines and merge them into the same files. Every
//! scenario draws from its own generator seeded by (seed, index, attempt), so generation
//! is parallel and still byte-identical.
//!
//! [`realism`] compares a corpus with real WOMD scenes (speeds, progression, track counts).

#![warn(missing_docs)]

mod agents;
mod checks;
mod config;
mod error;
mod generate;
mod geom;
mod map;
mod parts;
pub mod realism;
mod record;
mod scene;
mod signals;
mod stats;
mod world;

pub use checks::{check, sdc_actions, EdgeIndex, Violation};
pub use config::{Background, Event, EventMix, Family, FamilyMix, SdcMix, SynthConfig};
pub use error::{Result, SynthError};
pub use generate::{
    generate, generate_scenario, rejections, scenario_id, shard_name, GeneratedScenario, Progress,
    Rejection,
};
pub use parts::{generate_part, merge_parts};
pub use stats::{report, ActionStats, Histogram, SynthSummary};
