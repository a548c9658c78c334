//! The features stage: turns scenarios into what the learner reads.
//!
//! Inputs are columnar [`womd::Scenario`]s (training) or simulator states (closed-loop
//! evaluation); outputs are ego-frame state features with masks (method §4), expert
//! actions and rewards (§5), an on-disk transition store (fixed-size records, positioned reads) with
//! normalisation statistics, and samplers that assemble training batches from it (§7).
//!
//! - [`extract::extract`] featurizes "the world at step t" through a [`view::WorldView`]
//!   ([`view::LogView`] for logs, [`sim_view::SimView`] for simulator states) with a
//!   precomputed [`context::SceneContext`].
//! - [`transitions::featurize_scenario`] produces one scenario's observations, actions,
//!   rewards and `done` flags.
//! - [`store`] writes and opens the sharded store; [`sampler`] draws [`sampler::Batch`]es.

#![warn(missing_docs)]

pub mod actions;
pub mod context;
pub mod error;
pub mod extract;
pub mod geometry;
pub mod layout;
pub mod reward;
pub mod sampler;
pub mod sim_view;
pub mod store;
pub mod testing;
pub mod transitions;
pub mod view;

pub use context::SceneContext;
pub use error::{FeaturesError, Result};
pub use extract::extract;
pub use layout::{Observation, FEATURE_LEN, KEYS, MASK_LEN, OBS_LEN};
pub use sim_view::{extract_sim, SimView};
pub use view::{LogView, WorldView};
