//! Backend parity: the same episodes, the same SDC driver, stepped by two
//! [`StepBackend`]s (the native simulator and the real Waymax), compared step by step.
//!
//! Per scenario and step (the reset step 10, then 11..=90) it records the SDC's pose
//! difference, the largest pose difference over the objects valid in both, the objects
//! whose validity differs, and per Waymax metric the objects whose (value, valid) differ
//! (log divergence: the largest absolute difference). Per scenario and object it records
//! whether each backend's sim agents control it and the largest pose, heading and
//! velocity differences over the steps (`parity_objects.csv`). The verdict applies the
//! simulator's tolerances: pose within 1e-3 m and 1e-4 rad, velocity within 1e-3 m/s,
//! 0/1 metrics exact, the same controlled objects.

use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use sim::env::EPISODE_STEPS;
use sim::geometry::angle_diff_abs;
use sim::metrics::{MetricResult, MetricSet, SimMetric, StepMetrics};
use sim::rollout::{Episode, RolloutConfig};
use sim::state::{KinematicState, Scene, Trajectory};
use womd::Scenario;

use crate::backend::StepBackend;
use crate::episode::{prepare, roll, EvalConfig, Prepared};
use crate::error::{io_err, EvalError, Result};
use crate::policy::SdcDriver;

/// Pose tolerance (m) of the simulator issue: rollout SDC pose after 80 steps.
pub const POSE_TOL_M: f64 = 1e-3;
/// Heading tolerance (rad).
pub const YAW_TOL_RAD: f64 = 1e-4;
/// Velocity tolerance (m/s), as the golden rollout checks apply it.
pub const VEL_TOL_MPS: f64 = 1e-3;
/// Log-divergence tolerance (m): it is a distance between poses, so the pose tolerance.
pub const LOG_DIVERGENCE_TOL_M: f64 = POSE_TOL_M;

/// The differences at one step of one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepDiff {
    /// The scenario compared.
    pub scenario_id: String,
    /// The step (10, the reset step, then 11..=90).
    pub timestep: usize,
    /// ‖xy_a − xy_b‖ of the SDC (0 when it is invalid in both).
    pub sdc_pos_m: f64,
    /// Absolute heading difference of the SDC (rad; 0 unless it is valid in both).
    pub sdc_yaw_rad: f64,
    /// Largest ‖xy_a − xy_b‖ over objects valid in both.
    pub max_pos_m: f64,
    /// Largest absolute heading difference over objects valid in both (rad).
    pub max_yaw_rad: f64,
    /// ‖v_a − v_b‖ of the SDC's velocity vector (m/s).
    pub sdc_vel_mps: f64,
    /// Largest ‖v_a − v_b‖ over objects valid in both.
    pub max_vel_mps: f64,
    /// Objects valid in one trajectory and not the other.
    pub valid_mismatch: usize,
    /// Objects whose overlap metric (value, valid) differs.
    pub overlap_mismatch: usize,
    /// Objects whose offroad metric (value, valid) differs.
    pub offroad_mismatch: usize,
    /// Objects whose kinematic-infeasibility metric (value, valid) differs.
    pub kinematic_infeasibility_mismatch: usize,
    /// Objects whose log-divergence validity differs.
    pub log_divergence_valid_mismatch: usize,
    /// Largest |value_a − value_b| of log divergence over objects valid in both.
    pub log_divergence_max_abs: f64,
    /// Whether the SDC's overlap or offroad flag differs.
    pub sdc_flag_mismatch: bool,
}

/// The differences of one object over the compared steps of one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectDiff {
    /// The scenario compared.
    pub scenario_id: String,
    /// The object's index in the scene.
    pub object: usize,
    /// Whether the object is the SDC.
    pub is_sdc: bool,
    /// Whether each backend's sim agents control the object (None: the backend does not say).
    pub controlled: [Option<bool>; 2],
    /// Controlled, and brought in by the log after the reset step (see
    /// [`injected_while_controlled`]): reported, left out of the verdict.
    pub injected_while_controlled: bool,
    /// Steps at which the object is valid in both.
    pub steps_valid: usize,
    /// Steps at which it is valid in one trajectory and not the other.
    pub valid_mismatch_steps: usize,
    /// Largest position difference over the steps valid in both (m).
    pub max_pos_m: f64,
    /// Largest absolute heading difference over the steps valid in both (rad).
    pub max_yaw_rad: f64,
    /// Largest velocity-vector difference over the steps valid in both (m/s).
    pub max_vel_mps: f64,
    /// The first step whose pose or velocity difference is beyond tolerance, or whose
    /// validity differs.
    pub first_step_beyond: Option<usize>,
}

impl ObjectDiff {
    /// Whether the backends disagree on who controls it.
    pub fn controlled_mismatch(&self) -> bool {
        matches!(self.controlled, [Some(a), Some(b)] if a != b)
    }

    /// Beyond tolerance in pose, velocity, validity or control (an object injected while
    /// controlled is judged on its control only).
    pub fn beyond_tolerance(&self) -> bool {
        (self.first_step_beyond.is_some() && !self.injected_while_controlled)
            || self.controlled_mismatch()
    }
}

/// One backend's timing on the parity episodes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// The backend's name.
    pub backend: String,
    /// `all` (the four Waymax metrics each step) or `none` (stepping only, as evaluation runs).
    pub metrics: String,
    /// Wall seconds of the rollout, compilation excluded.
    pub seconds: f64,
    /// Seconds spent compiling (JIT) in that rollout.
    pub compile_seconds: f64,
    /// Scenario steps (episodes × 80) per second of `seconds`.
    pub scenario_steps_per_s: f64,
}

/// The verdict over every compared step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParitySummary {
    /// Episodes compared.
    pub episodes: usize,
    /// Steps compared, over all episodes (81 per episode).
    pub steps: usize,
    /// Largest SDC position difference over every step (m).
    pub max_sdc_pos_m: f64,
    /// Largest SDC heading difference over every step (rad).
    pub max_sdc_yaw_rad: f64,
    /// Largest position difference of any object valid in both (m).
    pub max_pos_m: f64,
    /// Largest heading difference of any object valid in both (rad).
    pub max_yaw_rad: f64,
    /// Largest SDC velocity difference over every step (m/s).
    pub max_sdc_vel_mps: f64,
    /// Largest velocity difference of any object valid in both (m/s).
    pub max_vel_mps: f64,
    /// Validity mismatches summed over objects and steps.
    pub valid_mismatches: usize,
    /// Overlap-metric mismatches summed over objects and steps.
    pub overlap_mismatches: usize,
    /// Offroad-metric mismatches summed over objects and steps.
    pub offroad_mismatches: usize,
    /// Kinematic-infeasibility mismatches summed over objects and steps.
    pub kinematic_infeasibility_mismatches: usize,
    /// Log-divergence validity mismatches summed over objects and steps.
    pub log_divergence_valid_mismatches: usize,
    /// Largest log-divergence difference over every step (m).
    pub max_log_divergence_abs: f64,
    /// Steps at which the SDC's overlap or offroad flag differs.
    pub sdc_flag_mismatch_steps: usize,
    /// Objects each backend's sim agents control, summed over the episodes (None: the
    /// backend does not say).
    pub controlled: [Option<usize>; 2],
    /// Objects whose control differs between the backends.
    pub controlled_mismatches: usize,
    /// Objects (over all episodes) with a pose, velocity, validity or control difference
    /// beyond tolerance.
    pub objects_beyond_tolerance: usize,
    /// Objects [`injected_while_controlled`] (left out of the verdict), and the largest
    /// pose and velocity differences among them.
    pub injected_controlled_objects: usize,
    /// Largest position difference among the injected objects (m).
    pub injected_max_pos_m: f64,
    /// Largest velocity difference among the injected objects (m/s).
    pub injected_max_vel_mps: f64,
    /// Poses within [`POSE_TOL_M`] / [`YAW_TOL_RAD`], log divergence within
    /// [`LOG_DIVERGENCE_TOL_M`], no validity, 0/1 metric or control mismatch.
    pub within_tolerance: bool,
}

/// Everything [`run_parity`] finds.
#[derive(Debug, Clone, Serialize)]
pub struct ParityReport {
    /// The two backends' names, in comparison order (a, b).
    pub backends: [String; 2],
    /// The verdict and its maxima and counts.
    pub summary: ParitySummary,
    /// Each backend's timing with all metrics, then stepping only (a, b, a, b).
    pub timings: Vec<Timing>,
    /// Scenarios that could not be set up (id, reason); they are not compared.
    pub skipped: Vec<(String, String)>,
    /// Every step's differences (`parity_steps.csv`), not serialised in the JSON.
    #[serde(skip)]
    pub steps: Vec<StepDiff>,
    /// Every object's differences (`parity_objects.csv`), not serialised in the JSON.
    #[serde(skip)]
    pub objects: Vec<ObjectDiff>,
}

/// Whether object `o` is left out of the step comparison.
fn left_out(skip: &[bool], o: usize) -> bool {
    skip.get(o).copied().unwrap_or(false)
}

fn flag_mismatch(
    a: &Option<MetricResult>,
    b: &Option<MetricResult>,
    skip: &[bool],
) -> (usize, bool, bool) {
    match (a, b) {
        (Some(a), Some(b)) => {
            let mut n = 0;
            for i in (0..a.value.len().min(b.value.len())).filter(|&i| !left_out(skip, i)) {
                let differs = a.valid[i] != b.valid[i] || (a.valid[i] && a.value[i] != b.value[i]);
                n += differs as usize;
            }
            n += a.value.len().abs_diff(b.value.len());
            (n, true, false)
        }
        (None, None) => (0, false, false),
        _ => (0, true, true),
    }
}

fn sdc_flag_differs(a: &Option<MetricResult>, b: &Option<MetricResult>, sdc: usize) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a.value.get(sdc) != b.value.get(sdc),
        _ => false,
    }
}

/// Compares the state and metrics of two episodes of the same scene at one step.
/// Position (m), heading (rad) and velocity (m/s) differences of two states of one object.
fn pose_diff(a: &KinematicState, b: &KinematicState) -> (f64, f64, f64) {
    let pos = (a.x as f64 - b.x as f64).hypot(a.y as f64 - b.y as f64);
    let vel = (a.vel_x as f64 - b.vel_x as f64).hypot(a.vel_y as f64 - b.vel_y as f64);
    (pos, angle_diff_abs(a.yaw as f64, b.yaw as f64), vel)
}

fn diff_step(
    id: &str,
    sdc: usize,
    skip: &[bool],
    (ta, tb): (&Trajectory, &Trajectory),
    (ma, mb): (&StepMetrics, &StepMetrics),
) -> Result<StepDiff> {
    let t = ma.timestep;
    if mb.timestep != t {
        return Err(EvalError::Input(format!(
            "{id}: backends disagree on the step ({t} against {})",
            mb.timestep
        )));
    }
    if ta.num_objects != tb.num_objects {
        return Err(EvalError::Input(format!(
            "{id}: backends hold {} and {} objects",
            ta.num_objects, tb.num_objects
        )));
    }
    let pose = |o: usize| {
        let (a, b) = (ta.kinematic(o, t), tb.kinematic(o, t));
        let (pos, yaw, vel) = pose_diff(&a, &b);
        (pos, yaw, vel, a.valid, b.valid)
    };
    let mut d = StepDiff {
        scenario_id: id.to_string(),
        timestep: t,
        sdc_pos_m: 0.0,
        sdc_yaw_rad: 0.0,
        max_pos_m: 0.0,
        max_yaw_rad: 0.0,
        sdc_vel_mps: 0.0,
        max_vel_mps: 0.0,
        valid_mismatch: 0,
        overlap_mismatch: 0,
        offroad_mismatch: 0,
        kinematic_infeasibility_mismatch: 0,
        log_divergence_valid_mismatch: 0,
        log_divergence_max_abs: 0.0,
        sdc_flag_mismatch: false,
    };
    for o in (0..ta.num_objects).filter(|&o| !left_out(skip, o)) {
        let (pos, yaw, vel, va, vb) = pose(o);
        if va != vb {
            d.valid_mismatch += 1;
        } else if va {
            d.max_pos_m = d.max_pos_m.max(pos);
            d.max_yaw_rad = d.max_yaw_rad.max(yaw);
            d.max_vel_mps = d.max_vel_mps.max(vel);
            if o == sdc {
                d.sdc_pos_m = pos;
                d.sdc_yaw_rad = yaw;
                d.sdc_vel_mps = vel;
            }
        }
    }
    let missing =
        |name: &str| EvalError::Input(format!("{id}: step {t}: only one backend computed {name}"));
    use SimMetric::{KinematicInfeasibility, LogDivergence, Offroad, Overlap};
    for (slot, metric) in [
        (&mut d.overlap_mismatch, Overlap),
        (&mut d.offroad_mismatch, Offroad),
        (
            &mut d.kinematic_infeasibility_mismatch,
            KinematicInfeasibility,
        ),
    ] {
        let (n, _, one_sided) = flag_mismatch(&ma[metric], &mb[metric], skip);
        if one_sided {
            return Err(missing(metric.name()));
        }
        *slot = n;
    }
    d.sdc_flag_mismatch = sdc_flag_differs(&ma[Overlap], &mb[Overlap], sdc)
        || sdc_flag_differs(&ma[Offroad], &mb[Offroad], sdc);
    match (&ma[LogDivergence], &mb[LogDivergence]) {
        (Some(a), Some(b)) => {
            for i in (0..a.value.len().min(b.value.len())).filter(|&i| !left_out(skip, i)) {
                if a.valid[i] != b.valid[i] {
                    d.log_divergence_valid_mismatch += 1;
                } else if a.valid[i] {
                    let diff = (a.value[i] as f64 - b.value[i] as f64).abs();
                    d.log_divergence_max_abs = d.log_divergence_max_abs.max(diff);
                }
            }
        }
        (None, None) => {}
        _ => return Err(missing(LogDivergence.name())),
    }
    Ok(d)
}

/// Step-by-step differences of two rollouts of the same scenes (same order), leaving out
/// the objects marked in `skip[episode]` (an empty or short list leaves out none).
pub fn compare_episodes(a: &[Episode], b: &[Episode], skip: &[Vec<bool>]) -> Result<Vec<StepDiff>> {
    if a.len() != b.len() {
        return Err(EvalError::Input(format!(
            "backends returned {} and {} episodes",
            a.len(),
            b.len()
        )));
    }
    let per_episode: Vec<Result<Vec<StepDiff>>> = a
        .par_iter()
        .zip(b.par_iter())
        .enumerate()
        .map(|(e, (ea, eb))| {
            let id = &ea.scenario_id;
            let skip = skip.get(e).map_or(&[][..], Vec::as_slice);
            if eb.scenario_id != *id || ea.steps.len() != eb.steps.len() {
                return Err(EvalError::Input(format!(
                    "episode {id}: backends disagree on the scenario or the number of steps"
                )));
            }
            let sdc = ea.state.scene.sdc_index();
            let trajs = (&ea.state.sim, &eb.state.sim);
            std::iter::once((&ea.initial, &eb.initial))
                .chain(ea.steps.iter().zip(eb.steps.iter()))
                .map(|m| diff_step(id, sdc, skip, trajs, m))
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    for r in per_episode {
        out.extend(r?);
    }
    Ok(out)
}

fn within(pos: f64, yaw: f64, vel: f64) -> bool {
    pos <= POSE_TOL_M && yaw <= YAW_TOL_RAD && vel <= VEL_TOL_MPS
}

/// The objects of one scene that the sim agents control (`controlled`) and that its log
/// brings in after `reset_step` (invalid there, valid at a later step). For them Waymax's
/// `StateDynamics` writes its sim agent's update of an invalid object, the −1 fill
/// (x = y = yaw = −1, velocity (−1, −1)), with the log's validity, so they appear at
/// (−1, −1) and are driven by IDM from there; the native simulator injects them at their
/// logged pose. This intended difference is reported per object and left out of the
/// verdict (docs/waymax-backend.md).
pub fn injected_while_controlled(
    log: &Trajectory,
    controlled: &[bool],
    reset_step: usize,
) -> Vec<bool> {
    (0..log.num_objects)
        .map(|o| {
            controlled.get(o).copied().unwrap_or(false)
                && reset_step < log.num_steps
                && !log.valid[log.idx(o, reset_step)]
                && (reset_step + 1..log.num_steps).any(|t| log.valid[log.idx(o, t)])
        })
        .collect()
}

/// Per-object differences of two rollouts of the same scenes over the compared steps
/// (the reset step, then every stepped one), with each backend's controlled objects and
/// the objects [`injected_while_controlled`] (`injected[episode]`).
pub fn compare_objects(
    a: &[Episode],
    b: &[Episode],
    controlled: [Option<&[Vec<bool>]>; 2],
    injected: &[Vec<bool>],
) -> Vec<ObjectDiff> {
    let mut out = Vec::new();
    for (e, (ea, eb)) in a.iter().zip(b).enumerate() {
        let (ta, tb) = (&ea.state.sim, &eb.state.sim);
        let first = ea.initial.timestep;
        let last = ea.steps.last().map_or(first, |m| m.timestep);
        let sdc = ea.state.scene.sdc_index();
        for o in 0..ta.num_objects.min(tb.num_objects) {
            let mut d = ObjectDiff {
                scenario_id: ea.scenario_id.clone(),
                object: o,
                is_sdc: o == sdc,
                controlled: controlled.map(|c| c.and_then(|c| c.get(e)?.get(o).copied())),
                injected_while_controlled: injected.get(e).is_some_and(|v| left_out(v, o)),
                steps_valid: 0,
                valid_mismatch_steps: 0,
                max_pos_m: 0.0,
                max_yaw_rad: 0.0,
                max_vel_mps: 0.0,
                first_step_beyond: None,
            };
            for t in first..=last {
                let (sa, sb) = (ta.kinematic(o, t), tb.kinematic(o, t));
                let ok = if sa.valid != sb.valid {
                    d.valid_mismatch_steps += 1;
                    false
                } else if sa.valid {
                    d.steps_valid += 1;
                    let (pos, yaw, vel) = pose_diff(&sa, &sb);
                    d.max_pos_m = d.max_pos_m.max(pos);
                    d.max_yaw_rad = d.max_yaw_rad.max(yaw);
                    d.max_vel_mps = d.max_vel_mps.max(vel);
                    within(pos, yaw, vel)
                } else {
                    true
                };
                if !ok && d.first_step_beyond.is_none() {
                    d.first_step_beyond = Some(t);
                }
            }
            out.push(d);
        }
    }
    out
}

/// The verdict over `steps` and `objects`.
pub fn summarize(steps: &[StepDiff], objects: &[ObjectDiff], episodes: usize) -> ParitySummary {
    let max = |f: fn(&StepDiff) -> f64| steps.iter().map(f).fold(0.0, f64::max);
    let sum = |f: fn(&StepDiff) -> usize| steps.iter().map(f).sum::<usize>();
    let injected = objects.iter().filter(|d| d.injected_while_controlled);
    let mut s = ParitySummary {
        episodes,
        steps: steps.len(),
        max_sdc_pos_m: max(|d| d.sdc_pos_m),
        max_sdc_yaw_rad: max(|d| d.sdc_yaw_rad),
        max_pos_m: max(|d| d.max_pos_m),
        max_yaw_rad: max(|d| d.max_yaw_rad),
        max_sdc_vel_mps: max(|d| d.sdc_vel_mps),
        max_vel_mps: max(|d| d.max_vel_mps),
        valid_mismatches: sum(|d| d.valid_mismatch),
        overlap_mismatches: sum(|d| d.overlap_mismatch),
        offroad_mismatches: sum(|d| d.offroad_mismatch),
        kinematic_infeasibility_mismatches: sum(|d| d.kinematic_infeasibility_mismatch),
        log_divergence_valid_mismatches: sum(|d| d.log_divergence_valid_mismatch),
        max_log_divergence_abs: max(|d| d.log_divergence_max_abs),
        sdc_flag_mismatch_steps: steps.iter().filter(|d| d.sdc_flag_mismatch).count(),
        controlled: [0, 1].map(|k| {
            objects
                .iter()
                .map(|d| d.controlled[k].map(usize::from))
                .sum::<Option<usize>>()
        }),
        controlled_mismatches: objects.iter().filter(|d| d.controlled_mismatch()).count(),
        objects_beyond_tolerance: objects.iter().filter(|d| d.beyond_tolerance()).count(),
        injected_controlled_objects: injected.clone().count(),
        injected_max_pos_m: injected.clone().map(|d| d.max_pos_m).fold(0.0, f64::max),
        injected_max_vel_mps: injected.map(|d| d.max_vel_mps).fold(0.0, f64::max),
        within_tolerance: false,
    };
    s.within_tolerance = s.max_pos_m <= POSE_TOL_M
        && s.max_yaw_rad <= YAW_TOL_RAD
        && s.max_vel_mps <= VEL_TOL_MPS
        && s.max_log_divergence_abs <= LOG_DIVERGENCE_TOL_M
        && s.valid_mismatches == 0
        && s.overlap_mismatches == 0
        && s.offroad_mismatches == 0
        && s.kinematic_infeasibility_mismatches == 0
        && s.log_divergence_valid_mismatches == 0
        && s.controlled_mismatches == 0;
    s
}

fn controlled_objects(
    backend: &mut dyn StepBackend,
    scenes: &[Arc<Scene>],
    cfg: &RolloutConfig,
) -> Result<Option<Vec<Vec<bool>>>> {
    backend
        .controlled_objects(scenes, cfg)
        .map_err(|source| EvalError::Backend {
            backend: backend.name().to_string(),
            source,
        })
}

fn timed(
    backend: &mut dyn StepBackend,
    ready: &[&Prepared],
    driver: &mut SdcDriver,
    cfg: &RolloutConfig,
    policy_rows: usize,
) -> Result<(Vec<Episode>, Timing)> {
    let start = Instant::now();
    let (episodes, _) = roll(ready, driver, cfg, policy_rows, backend)?;
    let wall = start.elapsed().as_secs_f64();
    let compile = backend.compile_seconds();
    let seconds = (wall - compile).max(0.0);
    let timing = Timing {
        backend: backend.name().to_string(),
        metrics: if cfg.metrics == MetricSet::NONE {
            "none"
        } else {
            "all"
        }
        .to_string(),
        seconds,
        compile_seconds: compile,
        // Set once the steps of every batch are summed (run_parity).
        scenario_steps_per_s: 0.0,
    };
    Ok((episodes, timing))
}

/// Rolls the scenarios out with `driver` on both backends, all four Waymax metrics
/// recorded each step, compares them and times each backend with and without metrics
/// (one batch of `cfg.batch_size` at most per call, as evaluation does).
pub fn run_parity(
    scenarios: &[Scenario],
    mut driver: SdcDriver,
    cfg: &EvalConfig,
    a: &mut dyn StepBackend,
    b: &mut dyn StepBackend,
) -> Result<ParityReport> {
    if cfg.batch_size == 0 {
        return Err(EvalError::Input("batch_size must be at least 1".into()));
    }
    let need_ctx = matches!(driver, SdcDriver::Policy(_));
    let mut skipped = Vec::new();
    let mut steps = Vec::new();
    let mut objects = Vec::new();
    let mut episodes = 0;
    // Slots: a with metrics, b with metrics, a stepping only, b stepping only (summed
    // over batches; by position, since two backends may share a name).
    let mut timings: Vec<Timing> = Vec::new();
    let mut add_timing = |slot: usize, t: Timing| match timings.get_mut(slot) {
        Some(x) => {
            x.seconds += t.seconds;
            x.compile_seconds += t.compile_seconds;
        }
        None => timings.push(t),
    };
    let mut total_steps = 0usize;
    for chunk in scenarios.chunks(cfg.batch_size) {
        let prepared: Vec<_> = chunk
            .par_iter()
            .map(|s| prepare(s, need_ctx, &cfg.convert))
            .collect();
        let mut ready = Vec::new();
        for (s, p) in chunk.iter().zip(&prepared) {
            match p {
                Ok(p) => ready.push(p),
                Err(reason) => skipped.push((s.id.clone(), reason.clone())),
            }
        }
        if ready.is_empty() {
            continue;
        }
        let with_metrics = RolloutConfig {
            num_steps: EPISODE_STEPS,
            sim_agents: cfg.sim_agents.to_sim(),
            metrics: MetricSet::ALL,
        };
        let stepping_only = RolloutConfig {
            metrics: MetricSet::NONE,
            ..with_metrics
        };
        let (ea, ta) = timed(a, &ready, &mut driver, &with_metrics, cfg.batch_size)?;
        let (eb, tb) = timed(b, &ready, &mut driver, &with_metrics, cfg.batch_size)?;
        let scenes: Vec<Arc<Scene>> = ready.iter().map(|p| Arc::clone(&p.scene)).collect();
        let ca = controlled_objects(a, &scenes, &with_metrics)?;
        let cb = controlled_objects(b, &scenes, &with_metrics)?;
        let injected: Vec<Vec<bool>> = scenes
            .iter()
            .enumerate()
            .map(|(e, scene)| {
                let either: Vec<bool> = (0..scene.num_objects())
                    .map(|o| {
                        [&ca, &cb].iter().any(|c| {
                            c.as_ref()
                                .and_then(|c| c.get(e)?.get(o).copied())
                                .unwrap_or(false)
                        })
                    })
                    .collect();
                injected_while_controlled(&scene.log, &either, sim::env::INIT_STEPS - 1)
            })
            .collect();
        steps.extend(compare_episodes(&ea, &eb, &injected)?);
        objects.extend(compare_objects(
            &ea,
            &eb,
            [ca.as_deref(), cb.as_deref()],
            &injected,
        ));
        episodes += ea.len();
        add_timing(0, ta);
        add_timing(1, tb);
        let (_, ta) = timed(a, &ready, &mut driver, &stepping_only, cfg.batch_size)?;
        add_timing(2, ta);
        let (_, tb) = timed(b, &ready, &mut driver, &stepping_only, cfg.batch_size)?;
        add_timing(3, tb);
        total_steps += ready.len() * EPISODE_STEPS;
    }
    for t in &mut timings {
        t.scenario_steps_per_s = if t.seconds > 0.0 {
            total_steps as f64 / t.seconds
        } else {
            0.0
        };
    }
    Ok(ParityReport {
        backends: [a.name().to_string(), b.name().to_string()],
        summary: summarize(&steps, &objects, episodes),
        timings,
        skipped,
        steps,
        objects,
    })
}

/// Writes the per-step differences as CSV.
pub fn write_steps_csv(path: &Path, steps: &[StepDiff]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io_err(path))?);
    let mut text = String::from(
        "scenario_id,timestep,sdc_pos_m,sdc_yaw_rad,max_pos_m,max_yaw_rad,sdc_vel_mps,max_vel_mps,valid_mismatch,\
         overlap_mismatch,offroad_mismatch,kinematic_infeasibility_mismatch,\
         log_divergence_valid_mismatch,log_divergence_max_abs,sdc_flag_mismatch\n",
    );
    for d in steps {
        text.push_str(&format!(
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{:e},{}\n",
            crate::table::csv_field(&d.scenario_id),
            d.timestep,
            d.sdc_pos_m,
            d.sdc_yaw_rad,
            d.max_pos_m,
            d.max_yaw_rad,
            d.sdc_vel_mps,
            d.max_vel_mps,
            d.valid_mismatch,
            d.overlap_mismatch,
            d.offroad_mismatch,
            d.kinematic_infeasibility_mismatch,
            d.log_divergence_valid_mismatch,
            d.log_divergence_max_abs,
            d.sdc_flag_mismatch as u8
        ));
    }
    f.write_all(text.as_bytes()).map_err(io_err(path))?;
    f.flush().map_err(io_err(path))
}

/// Writes the per-object differences as CSV (`controlled_*`: 1, 0, or empty when the
/// backend does not say; `first_step_beyond`: empty when within tolerance throughout).
pub fn write_objects_csv(
    path: &Path,
    objects: &[ObjectDiff],
    backends: &[String; 2],
) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io_err(path))?);
    let mut text = format!(
        "scenario_id,object,is_sdc,controlled_{},controlled_{},injected_while_controlled,steps_valid,\
         valid_mismatch_steps,max_pos_m,max_yaw_rad,max_vel_mps,first_step_beyond\n",
        crate::table::csv_field(&backends[0]),
        crate::table::csv_field(&backends[1]),
    );
    let flag = |c: Option<bool>| c.map_or(String::new(), |c| u8::from(c).to_string());
    for d in objects {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{:e},{:e},{:e},{}\n",
            crate::table::csv_field(&d.scenario_id),
            d.object,
            u8::from(d.is_sdc),
            flag(d.controlled[0]),
            flag(d.controlled[1]),
            u8::from(d.injected_while_controlled),
            d.steps_valid,
            d.valid_mismatch_steps,
            d.max_pos_m,
            d.max_yaw_rad,
            d.max_vel_mps,
            d.first_step_beyond.map_or(String::new(), |t| t.to_string()),
        ));
    }
    f.write_all(text.as_bytes()).map_err(io_err(path))?;
    f.flush().map_err(io_err(path))
}
