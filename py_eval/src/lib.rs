//! The Waymax backend of evaluation: the orchestrator embeds Python (pyo3, never as an
//! extension module) and drives batched rollouts of the real Waymax, the policy staying
//! in Rust. This is the only crate that links Python.
//!
//! Inputs: converted [`sim::state::Scene`]s (the same ones the native backend steps) and
//! an SDC [`sim::agents::BatchPolicy`]. Outputs: [`sim::rollout::Episode`]s whose
//! trajectories are Waymax's and whose per-step metrics are Waymax's own.
//!
//! [`interpreter`] chooses and reports the interpreter and the venv whose packages it
//! sees; [`arrays`] turns scenes into the arrays of a Waymax `SimulatorState`;
//! [`backend::WaymaxBackend`] implements eval's [`eval::StepBackend`] on the Python half
//! (`py_eval/python/py_eval`: state building, jitted batched steps, metrics).

#![warn(missing_docs)]

pub mod arrays;
pub mod backend;
pub mod error;
pub mod interpreter;

pub use backend::{WaymaxBackend, WAYMAX};
pub use error::{PyEvalError, Result};
pub use interpreter::{InterpreterReport, PythonChoice, PYTHON_ENV_VAR};
