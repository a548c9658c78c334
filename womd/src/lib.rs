//! WOMD input/output: the first stage of the pipeline. Reads TFRecord shards of
//! Scenario protos or tf.Examples into the columnar [`Scenario`], and writes
//! Scenario shards (for the synthetic corpus). Needs no TensorFlow, protoc or Python.

pub mod scenario;

pub use scenario::*;
