//! WOMD input/output: the first stage of the pipeline. Reads TFRecord shards of
//! Scenario protos or tf.Examples into the columnar [`Scenario`], and writes
//! Scenario shards (for the synthetic corpus). Needs no TensorFlow, protoc or Python.
//!
//! - [`tfrecord`]: framing with CRC checks, streaming reader, writer.
//! - [`shards`]: file / directory / glob / `name@N` expansion.
//! - [`proto`]: the Scenario and tf.Example messages (hand-written prost).
//! - [`decode`]: payload bytes → [`Scenario`]; [`scenario_wire`] is the default
//!   Scenario decoder (straight from the wire into columns), prost the reference.
//! - [`write`](mod@write): [`Scenario`] → proto bytes → TFRecord.
//! - [`reader`]: [`read_scenarios`] over many files, with skip-corrupt reports.
//! - [`summary`]: what `inspect` prints.
//! - [`partition`]: which scenarios a `--shard i/N` run takes (by id).

#![warn(missing_docs)]

pub mod decode;
pub mod error;
pub mod partition;
pub mod proto;
pub mod reader;
pub mod scenario;
pub mod scenario_wire;
pub mod shards;
pub mod summary;
pub mod tfrecord;
pub mod wire;
pub mod write;

pub use decode::{decode_record, peek_scenario_id, PayloadChoice};
pub use error::{ProtobufError, Result, WomdError};
pub use partition::Partition;
pub use reader::{read_scenarios, FileReport, IdFilter, IdReader, ReadOptions, ScenarioReader};
pub use scenario::*;
pub use shards::expand_paths;
pub use summary::{summarize_file, summarize_files, FileSummary, ScenarioSummary};
pub use tfrecord::{ReadMode, Record, RecordLocation, TfRecordReader, TfRecordWriter};
pub use write::{encode_scenario, write_scenarios};
