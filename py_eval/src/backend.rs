//! [`WaymaxBackend`]: eval's [`StepBackend`] on the real Waymax.
//!
//! Per batch ([`StepBackend::start`] gives sim's rollout loop a session): the scenes
//! become numpy arrays ([`crate::arrays`], one move of each buffer, no per-element
//! conversion), `py_eval.rollout.BatchRollout` builds and resets the Waymax state, and every step the Rust policy sees the states Waymax produced
//! (copied back from numpy into the episodes' [`SimState`]s), returns the SDC actions,
//! and Waymax steps the batch. Waymax's own metrics come back each step as arrays.
//! The other objects replay their log, or (`SimAgents::Idm` at Waymax's defaults) are
//! driven by Waymax's own `IDMRoutePolicy`, which also decides which objects it controls
//! ([`StepBackend::controlled_objects`]). A rollout that cannot go on (past the log's end,
//! the wrong number of actions) stays a typed [`SimError`] inside [`PyEvalError::Sim`].

use std::sync::Arc;

use eval::backend::{boxed, BackendError, BackendSession, StepBackend};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::agents::{IdmParams, SimAgents};
use sim::metrics::{MetricResult, MetricSet, SimMetric, StepMetrics};
use sim::rollout::{RolloutConfig, Session};
use sim::state::{Scene, SimState, Trajectory};
use sim::{Action, SimError};

use crate::arrays::{state_arrays, Column};
use crate::error::{PyEvalError, Result};
use crate::interpreter::{py_error, Bridge, PythonChoice};

/// Name of this backend.
pub const WAYMAX: &str = eval::backend::BackendKind::Waymax.name();

/// The real Waymax, stepped through the embedded interpreter.
pub struct WaymaxBackend {
    bridge: &'static Bridge,
    rollout_class: Py<PyAny>,
    compile_seconds: f64,
}

/// Waymax's names of the metrics in `set` (`py_eval.rollout` refuses any other name).
fn metric_names(set: MetricSet) -> Vec<&'static str> {
    set.iter().map(SimMetric::name).collect()
}

/// The name `py_eval.rollout` gives `agents`: log replay, or Waymax's own
/// `IDMRoutePolicy` with its defaults (the native `idm` agents' [`IdmParams::default`]).
fn sim_agents_name(agents: &SimAgents) -> Result<&'static str> {
    match agents {
        SimAgents::LogReplay => Ok("log_replay"),
        SimAgents::Idm(p) if *p == IdmParams::default() => Ok("idm"),
        SimAgents::Idm(_) => Err(PyEvalError::SimAgents {
            asked: agents.name(),
            reason: "Waymax's IDMRoutePolicy runs here with its own defaults only \
                     (v0 30 m/s, s0 2 m, T 2 s, a 2 m/s², b 4 m/s², δ 4, 10 m look-ahead)",
        }),
        SimAgents::ConstantVelocity => Err(PyEvalError::SimAgents {
            asked: agents.name(),
            reason: "the Waymax backend runs the other objects on log replay or Waymax's \
                     IDMRoutePolicy",
        }),
    }
}

/// The array `name` of a returned dict, checked to have `len` elements.
fn item<'py, T: numpy::Element>(
    d: &Bound<'py, PyDict>,
    name: &str,
    len: usize,
) -> Result<PyReadonlyArrayDyn<'py, T>> {
    let returned = |reason: String| PyEvalError::Returned {
        what: name.to_string(),
        reason,
    };
    let v = d
        .get_item(name)
        .map_err(|e| returned(e.to_string()))?
        .ok_or_else(|| returned("missing".into()))?;
    let a: PyReadonlyArrayDyn<'py, T> = v.extract().map_err(|e| {
        returned(format!(
            "not an array of {}: {e}",
            std::any::type_name::<T>()
        ))
    })?;
    if a.len() != len || !a.is_c_contiguous() {
        return Err(returned(format!(
            "{} elements (contiguous: {}), expected {len}",
            a.len(),
            a.is_c_contiguous()
        )));
    }
    Ok(a)
}

fn slice<'a, T: numpy::Element>(a: &'a PyReadonlyArrayDyn<'_, T>, name: &str) -> Result<&'a [T]> {
    a.as_slice().map_err(|e| PyEvalError::Returned {
        what: name.to_string(),
        reason: e.to_string(),
    })
}

/// Waymax's metrics `[B, N]` of episode `b` as the simulator's [`StepMetrics`].
fn step_metrics(
    d: &Bound<'_, PyDict>,
    set: MetricSet,
    timestep: usize,
    batch: usize,
    n: usize,
) -> Result<Vec<StepMetrics>> {
    let mut out: Vec<StepMetrics> = (0..batch).map(|_| StepMetrics::at(timestep)).collect();
    for metric in set.iter() {
        let name = metric.name();
        let value_name = format!("{name}.value");
        let valid_name = format!("{name}.valid");
        let value = item::<f32>(d, &value_name, batch * n)?;
        let valid = item::<bool>(d, &valid_name, batch * n)?;
        let (value, valid) = (slice(&value, &value_name)?, slice(&valid, &valid_name)?);
        for (b, m) in out.iter_mut().enumerate() {
            let r = MetricResult {
                value: value[b * n..(b + 1) * n].to_vec(),
                valid: valid[b * n..(b + 1) * n].to_vec(),
            };
            m[metric] = Some(r);
        }
    }
    Ok(out)
}

/// The trajectory fields Waymax returns, in [`Trajectory`] order.
const FIELDS: [&str; 10] = [
    "x", "y", "z", "vel_x", "vel_y", "yaw", "length", "width", "height", "valid",
];

fn traj_field<'t>(t: &'t mut Trajectory, name: &str) -> &'t mut Vec<f32> {
    match name {
        "x" => &mut t.x,
        "y" => &mut t.y,
        "z" => &mut t.z,
        "vel_x" => &mut t.vel_x,
        "vel_y" => &mut t.vel_y,
        "yaw" => &mut t.yaw,
        "length" => &mut t.length,
        "width" => &mut t.width,
        _ => &mut t.height,
    }
}

/// Writes Waymax's returned arrays into the episodes' trajectories: the whole `[B, N, T]`
/// trajectory (`step = None`, after reset) or one step `[B, N]`.
fn write_back(
    d: &Bound<'_, PyDict>,
    prefix: &str,
    states: &mut [SimState],
    step: Option<usize>,
) -> Result<()> {
    let (n, t) = (states[0].sim.num_objects, states[0].sim.num_steps);
    let per = if step.is_some() { n } else { n * t };
    let len = states.len() * per;
    for name in FIELDS {
        let key = format!("{prefix}{name}");
        if name == "valid" {
            let a = item::<bool>(d, &key, len)?;
            let v = slice(&a, &key)?;
            for (b, s) in states.iter_mut().enumerate() {
                let src = &v[b * per..(b + 1) * per];
                match step {
                    None => s.sim.valid.copy_from_slice(src),
                    Some(k) => (0..n).for_each(|o| s.sim.valid[o * t + k] = src[o]),
                }
            }
        } else {
            let a = item::<f32>(d, &key, len)?;
            let v = slice(&a, &key)?;
            for (b, s) in states.iter_mut().enumerate() {
                let src = &v[b * per..(b + 1) * per];
                let dst = traj_field(&mut s.sim, name);
                match step {
                    None => dst.copy_from_slice(src),
                    Some(k) => (0..n).for_each(|o| dst[o * t + k] = src[o]),
                }
            }
        }
    }
    Ok(())
}

/// What `py_eval.rollout` returned from `what` (`reset`, `step`), as the dict it must be.
fn returned_dict<'py>(out: Bound<'py, PyAny>, what: &str) -> Result<Bound<'py, PyDict>> {
    out.cast_into::<PyDict>()
        .map_err(|e| PyEvalError::Returned {
            what: what.into(),
            reason: e.to_string(),
        })
}

/// The timesteps `[B]` of a returned dict; they must all equal `expected`.
fn check_timestep(d: &Bound<'_, PyDict>, batch: usize, expected: usize) -> Result<()> {
    let a = item::<i32>(d, "timestep", batch)?;
    let v = slice(&a, "timestep")?;
    if let Some(&bad) = v.iter().find(|&&x| x as i64 != expected as i64) {
        return Err(PyEvalError::Returned {
            what: "timestep".into(),
            reason: format!("{bad}, expected {expected}"),
        });
    }
    Ok(())
}

fn to_pydict<'py>(py: Python<'py>, scenes: &[Arc<Scene>]) -> Result<Bound<'py, PyDict>> {
    let arrays = state_arrays(scenes)?;
    let dict = PyDict::new(py);
    let ctx = |e: PyErr| py_error(py, "passing the scene arrays", e);
    for f in arrays.fields {
        let shape = f.shape.clone();
        let array = match f.data {
            Column::F32(v) => PyArray1::from_vec(py, v)
                .reshape(shape)
                .map(|a| a.into_any()),
            Column::I32(v) => PyArray1::from_vec(py, v)
                .reshape(shape)
                .map(|a| a.into_any()),
            Column::Bool(v) => PyArray1::from_vec(py, v)
                .reshape(shape)
                .map(|a| a.into_any()),
        }
        .map_err(ctx)?;
        dict.set_item(f.name, array).map_err(ctx)?;
    }
    Ok(dict)
}

impl WaymaxBackend {
    /// Starts (or reuses) the embedded interpreter with `choice` and imports Waymax; a
    /// clear error says how to install it when it is missing.
    pub fn new(choice: &PythonChoice) -> Result<Self> {
        let bridge = crate::interpreter::start(choice)?;
        let place = match &choice.venv {
            Some(v) => format!("the venv {} ({})", v.display(), choice.chosen_by),
            None => format!(
                "the embedded interpreter (prefix {}, no venv chosen)",
                bridge.report.base_prefix
            ),
        };
        let rollout_class = Python::attach(|py| -> Result<Py<PyAny>> {
            let env = py
                .import("py_eval.environment")
                .map_err(|e| py_error(py, "importing py_eval.environment", e))?;
            if let Err(e) = env.call_method0("require_waymax") {
                if e.is_instance_of::<pyo3::exceptions::PyImportError>(py) {
                    return Err(PyEvalError::MissingWaymax {
                        place,
                        reason: e.to_string(),
                    });
                }
                return Err(py_error(py, "importing Waymax", e));
            }
            let module = py
                .import("py_eval.rollout")
                .map_err(|e| py_error(py, "importing py_eval.rollout", e))?;
            let class = module
                .getattr("BatchRollout")
                .map_err(|e| py_error(py, "py_eval.rollout", e))?;
            Ok(class.unbind())
        })?;
        Ok(Self {
            bridge,
            rollout_class,
            compile_seconds: 0.0,
        })
    }

    /// The interpreter this backend runs in.
    pub fn bridge(&self) -> &'static Bridge {
        self.bridge
    }
}

/// A batch on the real Waymax: the `py_eval.rollout.BatchRollout` holds the state in
/// Python between steps; [`Session::states`] are the copies the policy reads.
struct WaymaxSession<'a> {
    backend: &'a mut WaymaxBackend,
    scenes: Vec<Arc<Scene>>,
    metrics: MetricSet,
    sim_agents: &'static str,
    controls_sdc: bool,
    rollout: Option<Py<PyAny>>,
    states: Vec<SimState>,
}

impl Session for WaymaxSession<'_> {
    type Error = PyEvalError;

    fn reset(&mut self) -> Result<Vec<StepMetrics>> {
        if self.scenes.is_empty() {
            return Ok(Vec::new());
        }
        let (batch, n) = (self.scenes.len(), self.scenes[0].num_objects());
        let t0 = sim::env::INIT_STEPS - 1;
        let mut states: Vec<SimState> = self
            .scenes
            .iter()
            .map(|s| SimState {
                scene: Arc::clone(s),
                sim: Trajectory::filled_invalid(s.num_objects(), s.num_steps()),
                timestep: t0,
            })
            .collect();
        let names = metric_names(self.metrics);
        let (rollout, initial, compile) = Python::attach(|py| -> Result<_> {
            let arrays = to_pydict(py, &self.scenes)?;
            let names = PyList::new(py, &names).map_err(|e| py_error(py, "metric names", e))?;
            let r = self
                .backend
                .rollout_class
                .bind(py)
                .call1((arrays, names, self.controls_sdc, self.sim_agents))
                .map_err(|e| py_error(py, "building the Waymax state", e))?;
            let out = r
                .call_method0("reset")
                .map_err(|e| py_error(py, "Waymax reset", e))?;
            let out = returned_dict(out, "reset")?;
            check_timestep(&out, batch, t0)?;
            write_back(&out, "trajectory.", &mut states, None)?;
            let initial = step_metrics(&out, self.metrics, t0, batch, n)?;
            let compile: f64 = r
                .getattr("compile_seconds")
                .and_then(|v| v.extract())
                .map_err(|e| py_error(py, "compile_seconds", e))?;
            Ok((r.unbind(), initial, compile))
        })?;
        self.backend.compile_seconds = compile;
        self.rollout = Some(rollout);
        self.states = states;
        Ok(initial)
    }

    fn states(&self) -> &[SimState] {
        &self.states
    }

    fn step(&mut self, actions: &[Option<Action>]) -> Result<Vec<StepMetrics>> {
        let (Some(rollout), Some(first)) = (&self.rollout, self.states.first()) else {
            return Ok(Vec::new());
        };
        let (batch, n) = (self.states.len(), first.sim.num_objects);
        let t = first.timestep;
        if t + 1 >= first.sim.num_steps {
            return Err(SimError::PastEnd {
                scenario_id: first.scene.scenario_id.clone(),
                timestep: t,
                num_steps: first.sim.num_steps,
            }
            .into());
        }
        let flat: Vec<f32> = actions
            .iter()
            .flat_map(|a| {
                let a = a.unwrap_or_default();
                [a.accel, a.curvature]
            })
            .collect();
        let metrics = self.metrics;
        let states = &mut self.states;
        let out = Python::attach(|py| -> Result<Vec<StepMetrics>> {
            let arr = PyArray1::from_vec(py, flat)
                .reshape([batch, 2])
                .map_err(|e| py_error(py, "passing the SDC actions", e))?;
            let out = rollout
                .bind(py)
                .call_method1("step", (arr,))
                .map_err(|e| py_error(py, &format!("Waymax step {t} -> {}", t + 1), e))?;
            let out = returned_dict(out, "step")?;
            check_timestep(&out, batch, t + 1)?;
            write_back(&out, "", states, Some(t + 1))?;
            step_metrics(&out, metrics, t + 1, batch, n)
        })?;
        for s in states.iter_mut() {
            s.timestep = t + 1;
        }
        Ok(out)
    }

    fn finish(&mut self) -> Vec<SimState> {
        self.rollout = None;
        std::mem::take(&mut self.states)
    }
}

impl WaymaxBackend {
    /// The objects Waymax's sim agents control in each of `scenes` (`[B][N]`), from
    /// the same function the rollout merges them with.
    fn controlled(&self, scenes: &[Arc<Scene>], agents: &SimAgents) -> Result<Vec<Vec<bool>>> {
        let sim_agents = sim_agents_name(agents)?;
        if scenes.is_empty() {
            return Ok(Vec::new());
        }
        let (batch, n) = (scenes.len(), scenes[0].num_objects());
        Python::attach(|py| {
            let arrays = to_pydict(py, scenes)?;
            let module = py
                .import("py_eval.rollout")
                .map_err(|e| py_error(py, "importing py_eval.rollout", e))?;
            let out = module
                .call_method1("controlled_objects", (arrays, sim_agents))
                .map_err(|e| py_error(py, "Waymax's controlled objects", e))?;
            let d = PyDict::new(py);
            d.set_item("controlled", out)
                .map_err(|e| py_error(py, "Waymax's controlled objects", e))?;
            let a = item::<bool>(&d, "controlled", batch * n)?;
            let v = slice(&a, "controlled")?;
            Ok(v.chunks(n).map(<[bool]>::to_vec).collect())
        })
    }
}

impl StepBackend for WaymaxBackend {
    fn name(&self) -> &str {
        WAYMAX
    }

    fn start<'a>(
        &'a mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
        controls_sdc: bool,
    ) -> std::result::Result<BackendSession<'a>, BackendError> {
        let sim_agents = sim_agents_name(&cfg.sim_agents)?;
        Ok(boxed(WaymaxSession {
            backend: self,
            scenes: scenes.to_vec(),
            metrics: cfg.metrics,
            sim_agents,
            controls_sdc,
            rollout: None,
            states: Vec::new(),
        }))
    }

    fn controlled_objects(
        &mut self,
        scenes: &[Arc<Scene>],
        cfg: &RolloutConfig,
    ) -> std::result::Result<Option<Vec<Vec<bool>>>, BackendError> {
        Ok(Some(self.controlled(scenes, &cfg.sim_agents)?))
    }

    fn compile_seconds(&self) -> f64 {
        self.compile_seconds
    }

    fn describe(&self) -> serde_json::Value {
        serde_json::json!({
            "backend": WAYMAX,
            "interpreter": self.bridge.report,
        })
    }
}

/// Passes the arrays of `scenes` to Python exactly as a rollout does and returns the
/// sizes (`B`, `N`, `T`, `P`, `L`) that `py_eval.arrays.check_arrays` reads from them
/// (names, dtypes and shapes checked there). Needs numpy only, not Waymax.
pub fn python_sizes(
    choice: &PythonChoice,
    scenes: &[Arc<Scene>],
) -> Result<std::collections::BTreeMap<String, usize>> {
    crate::interpreter::start(choice)?;
    Python::attach(|py| {
        let arrays = to_pydict(py, scenes)?;
        let module = py
            .import("py_eval.arrays")
            .map_err(|e| py_error(py, "importing py_eval.arrays", e))?;
        module
            .call_method1("check_arrays", (arrays,))
            .and_then(|s| s.extract())
            .map_err(|e| py_error(py, "checking the scene arrays in Python", e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_agents_waymax_runs_and_refuses() {
        assert_eq!(
            sim_agents_name(&SimAgents::LogReplay).unwrap(),
            "log_replay"
        );
        assert_eq!(
            sim_agents_name(&SimAgents::Idm(IdmParams::default())).unwrap(),
            "idm"
        );
        let other = IdmParams {
            desired_speed: 20.0,
            ..IdmParams::default()
        };
        for agents in [SimAgents::ConstantVelocity, SimAgents::Idm(other)] {
            let err = sim_agents_name(&agents).unwrap_err();
            assert!(matches!(err, PyEvalError::SimAgents { .. }), "{err}");
            let msg = err.to_string();
            assert!(
                msg.contains(&format!("--sim-agents {}", agents.name())),
                "{msg}"
            );
            assert!(msg.contains("--backend native"), "{msg}");
            // Named, not Debug-printed.
            assert!(!msg.contains("IdmParams") && !msg.contains('{'), "{msg}");
        }
    }
}
