//! The learner stage: the goal-conditioned CQL agent and the behaviour-cloning scouts on
//! libtorch through tch (CUDA when present, CPU otherwise). Input: batches assembled by the
//! featurizer's samplers; output: safetensors checkpoints, training curves and predictions.
//! This is the only crate that links libtorch.

#![warn(missing_docs)]

pub mod amp;
pub mod batch;
pub mod config;
pub mod cql;
pub mod device;
pub mod encoder;
pub mod error;
pub mod layers;
pub mod nets;
pub mod normalize;
pub mod optim;
pub mod parallel;
pub mod scout;
pub mod seeding;
pub mod train;

pub use batch::{Batch, Obs, ObsSlices};
pub use config::{CqlConfig, NetConfig, ObsShape, ScoutConfig};
pub use cql::{Cql, StepLog, UpdateNoise};
pub use error::{LearnError, Result};
pub use normalize::{batch_from_features, ObsNormalizer};
pub use parallel::parallel_runs;
