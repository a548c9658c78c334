//! The synthetic WOMD-format corpus, the project's embedded default data (method §2).
//!
//! Input: a [`SynthConfig`] (size, seed, shard size, event and map-family mixes). Output:
//! Scenario-proto TFRecord shards `synth.tfrecord-NNNNN-of-MMMMM` written through `womd`,
//! an `events.csv` sidecar (scenario_id, map_family, event, event_step; for analysis only)
//! and a `summary.json` ([`SynthSummary`]: counts, rejections, expert-action statistics).
//!
//! Pipeline per scenario: [`map`] draws a procedural road (straight, curved, on-ramp
//! merge, signalised intersection); [`scene`] places the SDC, the event's actors and
//! background traffic; [`world`] simulates IDM traffic, signals, lane changes and the
//! SDC's reactive driver at 10 Hz; [`record`] logs 91 steps into a [`womd::Scenario`];
//! [`checks`] rejects logs with a collision, an off-road moving vehicle or (mundane
//! scenarios) an expert action outside the action box, using `sim`'s metrics, and the
//! attempt is regenerated. [`parts`] generates the corpus as `--shard i/N` parts on
//! many machines and merges them into the same files. Every scenario draws from its own generator seeded by
//! (seed, index, attempt), so generation is parallel and still byte-identical.

pub mod agents;
pub mod checks;
pub mod config;
pub mod error;
pub mod generate;
pub mod geom;
pub mod map;
pub mod parts;
pub mod realism;
pub mod record;
pub mod scene;
pub mod signals;
pub mod stats;
pub mod world;

pub use config::{Background, Event, EventMix, Family, FamilyMix, SdcMix, SynthConfig};
pub use error::{Result, SynthError};
pub use generate::{
    generate, generate_scenario, scenario_id, shard_name, GeneratedScenario, Progress,
};
pub use stats::{report, ActionStats, Histogram, SynthSummary};
