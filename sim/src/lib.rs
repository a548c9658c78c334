//! The simulator stage: a native re-implementation of Waymax's semantics. It builds a
//! Waymax-style state from a [`womd::Scenario`] (or a golden file's inputs), steps it
//! with the invertible bicycle model and sim agents, and computes Waymax's metrics
//! (overlap, offroad, log divergence, kinematic infeasibility) per object and step, in
//! batched rollouts across scenarios. Modules follow Waymax's order:
//! [`state`] → [`dynamics`] → [`metrics`] → [`agents`] → [`env`] / [`rollout`];
//! [`golden`] checks everything against vectors computed by the real Waymax.
#![warn(missing_docs)]

pub mod agents;
pub mod convert;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod geometry;
pub mod golden;
pub mod grid_scene;
pub mod metrics;
pub mod rollout;
pub mod spatial;
pub mod state;

pub use dynamics::{
    inverse, inverse_from_states, inverse_unclipped, Action, DT, MAX_ACCEL, MAX_CURVATURE,
};
pub use error::{Result, SimError};
pub use golden::{check_golden_file, check_golden_file_with_scene, GoldenReport};
pub use state::{KinematicState, Scene, SimState, Trajectory};
