//! Checks the simulator against golden vectors computed by the real Waymax
//! (`../shared/golden/*.json`, schema in that folder's README): recomputes every
//! expected field from the file's own `inputs` and reports the worst error per field.
//!
//! Case files (`womd_example_log`, `womd_one_scenario`): `inverse_action.*`,
//! `forward_one_step.*`, `log_metrics.*` (value and valid) and the SDC fields of the
//! `smooth` and `bad` rollouts. Geometry file: every overlap case (both argument
//! orders) and every offroad case (result, corner_xy, corner signed distances).
//! Tolerances: inverse/forward 1e-5 relative or 1e-4 absolute; rollout poses 1e-3 m and
//! 1e-4 rad; binary values exact except entries labelled fragile / near_threshold /
//! boundary (or unstable), which are counted separately.

pub mod inputs;
pub mod json;
pub mod report;

use std::path::Path;
use std::sync::Arc;

use serde_json::Value;

use self::json::{root, Field};
pub use self::report::{FieldCheck, GoldenReport, Outcome, Tolerance};
use crate::agents::{ScriptedPolicy, SimAgents};
use crate::dynamics::{forward, inverse_unclipped, Action};
use crate::error::{Result, SimError};
use crate::geometry::Box2;
use crate::metrics::{compute_metrics, overlap, roadgraph, MetricSet, SimMetric, StepMetrics};
use crate::rollout::{rollout_sequential, RolloutConfig};
use crate::spatial::NearestEdgeIndex;
use crate::state::{Scene, SimState, Trajectory};

/// Reads and parses a JSON file.
pub fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| SimError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Checks one golden file (its layout detected from `case` or its contents), with
/// states built from the file's own `inputs`.
pub fn check_golden_file(path: impl AsRef<Path>) -> Result<GoldenReport> {
    check(path.as_ref(), None)
}

/// Checks a case file's expected fields against a scene built elsewhere (e.g. from the
/// decoded WOMD record), instead of the file's `inputs`.
pub fn check_golden_file_with_scene(
    path: impl AsRef<Path>,
    scene: Arc<Scene>,
) -> Result<GoldenReport> {
    check(path.as_ref(), Some(scene))
}

fn check(path: &Path, scene: Option<Arc<Scene>>) -> Result<GoldenReport> {
    let value = read_json(path)?;
    let file = path.display().to_string();
    let r = root(&file, &value);
    let case = r.get("case")?.as_str()?.to_string();
    let checks = if case == "geometry_cases" || r.has("inputs.overlap_cases") {
        check_geometry(&r)?
    } else if r.has("inputs.objects") && r.has("expected.inverse_action") {
        let scene = match scene {
            Some(s) => s,
            None => Arc::new(inputs::scene(&r.get("inputs")?, &case)?),
        };
        check_log_case(&r, &scene)?
    } else {
        return Err(SimError::UnknownCase { path: file, case });
    };
    Ok(GoldenReport {
        path: file,
        case,
        checks,
    })
}

fn at_ot(o: usize, t: usize) -> impl FnOnce() -> String {
    move || format!("object {o}, t {t}")
}

/// Expected `[N][T]`-shaped arrays of one group, by name.
struct Grid {
    n: usize,
    t: usize,
}

impl Grid {
    fn f32s(&self, f: &Field<'_>, key: &str) -> Result<Vec<f32>> {
        f.get(key)?.f32s(&[self.n, self.t])
    }
    fn bools(&self, f: &Field<'_>, key: &str) -> Result<Vec<bool>> {
        f.get(key)?.bools(&[self.n, self.t])
    }
}

fn check_log_case(r: &Field<'_>, scene: &Arc<Scene>) -> Result<Vec<FieldCheck>> {
    let expected = r.get("expected")?;
    let mut checks = Vec::new();
    checks.extend(check_inverse_forward(scene, &expected)?);
    checks.extend(check_log_metrics(scene, &expected.get("log_metrics")?)?);
    let actions = r.get("inputs.rollout_actions")?;
    for name in ["smooth", "bad"] {
        let a = actions.get(name)?;
        let len = a.get("accel")?.array_len()?;
        let accel = a.get("accel")?.f32s(&[len])?;
        let curvature = a.get("curvature")?.f32s(&[len])?;
        checks.extend(check_rollout(
            scene,
            name,
            &accel,
            &curvature,
            &expected.get(&format!("rollouts.{name}"))?,
        )?);
    }
    Ok(checks)
}

fn check_inverse_forward(scene: &Scene, expected: &Field<'_>) -> Result<Vec<FieldCheck>> {
    let log = &scene.log;
    let g = Grid {
        n: log.num_objects,
        t: log.num_steps - 1,
    };
    let inv = expected.get("inverse_action")?;
    let fwd = expected.get("forward_one_step")?;
    let near = g.bools(&inv, "near_threshold")?;
    let e_accel = g.f32s(&inv, "accel")?;
    let e_curv = g.f32s(&inv, "curvature")?;
    let e_valid = g.bools(&inv, "valid")?;
    let e_accel_u = g.f32s(&inv, "accel_unclipped")?;
    let e_curv_u = g.f32s(&inv, "curvature_unclipped")?;
    let f_fields: Vec<Vec<f32>> = ["x", "y", "yaw", "vel_x", "vel_y"]
        .iter()
        .map(|k| g.f32s(&fwd, k))
        .collect::<Result<_>>()?;
    let f_valid = g.bools(&fwd, "valid")?;

    let tol = Tolerance::ONE_STEP;
    let mut c_accel = FieldCheck::continuous("inverse_action.accel", tol);
    let mut c_curv = FieldCheck::continuous("inverse_action.curvature", tol);
    let mut c_valid = FieldCheck::binary("inverse_action.valid");
    let mut c_accel_u = FieldCheck::continuous("inverse_action.accel_unclipped", tol);
    let mut c_curv_u = FieldCheck::continuous("inverse_action.curvature_unclipped", tol);
    let mut c_fwd: Vec<FieldCheck> = ["x", "y", "yaw", "vel_x", "vel_y"]
        .iter()
        .map(|k| {
            let t = if *k == "yaw" { tol.angular() } else { tol };
            FieldCheck::continuous(format!("forward_one_step.{k}"), t)
        })
        .collect();
    let mut c_fvalid = FieldCheck::binary("forward_one_step.valid");
    let mut c_near = FieldCheck::binary("inverse_action.near_threshold (labelled, not compared)");

    for o in 0..g.n {
        for t in 0..g.t {
            let i = o * g.t + t;
            let (a_u, valid) = inverse_unclipped(log, o, t as i64);
            let a = a_u.clipped();
            // Labelled (discontinuous-branch) entries are compared but cannot fail.
            if near[i] {
                c_near.add_flag(true, true, true, String::new);
                continue;
            }
            c_accel.add_value(a.accel as f64, e_accel[i] as f64, at_ot(o, t));
            c_curv.add_value(a.curvature as f64, e_curv[i] as f64, at_ot(o, t));
            c_valid.add_flag(valid, e_valid[i], false, at_ot(o, t));
            c_accel_u.add_value(a_u.accel as f64, e_accel_u[i] as f64, at_ot(o, t));
            c_curv_u.add_value(a_u.curvature as f64, e_curv_u[i] as f64, at_ot(o, t));
            let s = forward(&log.kinematic(o, t), a);
            let got = [s.x, s.y, s.yaw, s.vel_x, s.vel_y];
            for k in 0..5 {
                c_fwd[k].add_value(got[k] as f64, f_fields[k][i] as f64, at_ot(o, t));
            }
            c_fvalid.add_flag(s.valid && valid, f_valid[i], false, at_ot(o, t));
        }
    }
    let mut out = vec![c_accel, c_curv, c_valid, c_accel_u, c_curv_u];
    out.extend(c_fwd);
    out.push(c_fvalid);
    if c_near.count > 0 {
        out.push(c_near);
    }
    Ok(out)
}

fn check_log_metrics(scene: &Arc<Scene>, lm: &Field<'_>) -> Result<Vec<FieldCheck>> {
    let g = Grid {
        n: scene.num_objects(),
        t: scene.num_steps(),
    };
    let names = [
        "log_divergence",
        "overlap",
        "offroad",
        "kinematic_infeasibility",
    ];
    let label_key = |m: &str| match m {
        "overlap" | "offroad" => Some("fragile"),
        "kinematic_infeasibility" => Some("near_threshold"),
        _ => None,
    };
    let mut expected = Vec::new();
    for m in names {
        let f = lm.get(m)?;
        let labels = match label_key(m) {
            Some(k) => g.bools(&f, k)?,
            None => vec![false; g.n * g.t],
        };
        expected.push((g.f32s(&f, "value")?, g.bools(&f, "valid")?, labels));
    }
    let mut checks: Vec<(FieldCheck, FieldCheck)> = names
        .iter()
        .map(|m| {
            let value = if *m == "log_divergence" {
                FieldCheck::continuous(format!("log_metrics.{m}.value"), Tolerance::ONE_STEP)
            } else {
                FieldCheck::binary(format!("log_metrics.{m}.value"))
            };
            (value, FieldCheck::binary(format!("log_metrics.{m}.valid")))
        })
        .collect();
    let mut state = SimState::on_log(Arc::clone(scene), 0);
    for t in 0..g.t {
        state.timestep = t;
        let m = compute_metrics(&state, MetricSet::ALL);
        // `expected` holds the metrics in SimMetric::ALL's order.
        for (k, metric) in SimMetric::ALL.into_iter().enumerate() {
            let Some(res) = &m[metric] else { continue };
            let (ev, evalid, labels) = &expected[k];
            let (cv, cvalid) = &mut checks[k];
            for o in 0..g.n {
                let i = o * g.t + t;
                if k == 0 {
                    cv.add_value(res.value[o] as f64, ev[i] as f64, at_ot(o, t));
                } else {
                    cv.add_flag(res.value[o] > 0.5, ev[i] > 0.5, labels[i], at_ot(o, t));
                }
                cvalid.add_flag(res.valid[o], evalid[i], false, at_ot(o, t));
            }
        }
    }
    Ok(checks.into_iter().flat_map(|(a, b)| [a, b]).collect())
}

/// The SDC fields Waymax recorded at one rollout step.
struct SdcRecord {
    x: f32,
    y: f32,
    yaw: f32,
    vel_x: f32,
    vel_y: f32,
    valid: bool,
    metrics: [(f32, bool); 4],
    kin_action: Action,
}

fn sdc_record(traj: &Trajectory, sdc: usize, m: &StepMetrics) -> SdcRecord {
    let s = traj.kinematic(sdc, m.timestep);
    let pick = |r: &Option<crate::metrics::MetricResult>| {
        r.as_ref()
            .map_or((f32::NAN, false), |r| (r.value[sdc], r.valid[sdc]))
    };
    SdcRecord {
        x: s.x,
        y: s.y,
        yaw: s.yaw,
        vel_x: s.vel_x,
        vel_y: s.vel_y,
        valid: s.valid,
        metrics: SimMetric::ALL.map(|metric| pick(&m[metric])),
        kin_action: m
            .kinematic_action
            .as_ref()
            .map_or(Action::default(), |a| a[sdc]),
    }
}

fn check_rollout(
    scene: &Arc<Scene>,
    name: &str,
    accel: &[f32],
    curvature: &[f32],
    expected: &Field<'_>,
) -> Result<Vec<FieldCheck>> {
    let mut policy = ScriptedPolicy {
        actions: accel
            .iter()
            .zip(curvature)
            .map(|(&accel, &curvature)| Action { accel, curvature })
            .collect(),
        start_timestep: crate::env::INIT_STEPS - 1,
    };
    let cfg = RolloutConfig {
        num_steps: accel.len(),
        sim_agents: SimAgents::LogReplay,
        metrics: MetricSet::ALL,
    };
    let ep = rollout_sequential(Arc::clone(scene), &mut policy, &cfg)?;
    let sdc = scene.sdc_index();
    let traj = &ep.state.sim;
    let pre = format!("rollouts.{name}");
    let metric_names = [
        "log_divergence",
        "overlap",
        "offroad",
        "kinematic_infeasibility",
    ];
    let mut pose: Vec<FieldCheck> = ["x", "y", "yaw", "vel_x", "vel_y"]
        .iter()
        .map(|k| {
            let t = if *k == "yaw" {
                Tolerance::ROLLOUT_RAD
            } else {
                Tolerance::ROLLOUT_M
            };
            FieldCheck::continuous(format!("{pre}.{k}"), t)
        })
        .collect();
    let mut c_valid = FieldCheck::binary(format!("{pre}.valid"));
    let mut c_timestep = FieldCheck::binary(format!("{pre}.timestep"));
    let mut c_metric: Vec<(FieldCheck, FieldCheck)> = metric_names
        .iter()
        .map(|m| {
            let v = if *m == "log_divergence" {
                FieldCheck::continuous(format!("{pre}.{m}"), Tolerance::ROLLOUT_M)
            } else {
                FieldCheck::binary(format!("{pre}.{m}"))
            };
            (v, FieldCheck::binary(format!("{pre}.{m}_valid")))
        })
        .collect();
    let kin_tol = Tolerance {
        abs: 1e-3,
        rel: 1e-4,
        angular: false,
    };
    let mut c_kin_a = FieldCheck::continuous(format!("{pre}.kin_accel_unclipped"), kin_tol);
    let mut c_kin_k = FieldCheck::continuous(format!("{pre}.kin_curvature_unclipped"), kin_tol);

    // Entry 0 is `initial`, then one per step.
    let steps_f = expected.get("steps")?;
    let n_steps = steps_f.get("x")?.array_len()?;
    if n_steps != ep.steps.len() {
        return Err(SimError::GoldenField {
            path: steps_f.file.to_string(),
            field: steps_f.path.clone(),
            reason: format!("{n_steps} steps, rollout made {}", ep.steps.len()),
        });
    }
    let initial = expected.get("initial")?;
    let scalar = |k: usize, key: &str| -> Result<Field<'_>> {
        if k == 0 {
            initial.get(key)
        } else {
            steps_f.get(key)?.at(k - 1)
        }
    };
    for k in 0..=n_steps {
        let m = if k == 0 {
            &ep.initial
        } else {
            &ep.steps[k - 1]
        };
        let rec = sdc_record(traj, sdc, m);
        let at = |k: usize| move || format!("step {k} (timestep {})", 10 + k);
        let got = [rec.x, rec.y, rec.yaw, rec.vel_x, rec.vel_y];
        for (j, key) in ["x", "y", "yaw", "vel_x", "vel_y"].iter().enumerate() {
            pose[j].add_value(got[j] as f64, scalar(k, key)?.as_f64()?, at(k));
        }
        c_valid.add_flag(rec.valid, scalar(k, "valid")?.as_bool()?, false, at(k));
        let e_t = scalar(k, "timestep")?.as_usize()?;
        c_timestep.add_flag(m.timestep == e_t, true, false, at(k));
        for (j, mname) in metric_names.iter().enumerate() {
            let (v, valid) = rec.metrics[j];
            let ev = scalar(k, mname)?.as_f64()?;
            let label = match *mname {
                "overlap" => scalar(k, "overlap_fragile")?.as_bool()?,
                "offroad" => scalar(k, "offroad_fragile")?.as_bool()?,
                "kinematic_infeasibility" => {
                    scalar(k, "kinematic_infeasibility_near_threshold")?.as_bool()?
                }
                _ => false,
            };
            let (cv, cvalid) = &mut c_metric[j];
            if j == 0 {
                cv.add_value(v as f64, ev, at(k));
            } else {
                cv.add_flag(v > 0.5, ev > 0.5, label, at(k));
            }
            let evalid = scalar(k, &format!("{mname}_valid"))?.as_bool()?;
            cvalid.add_flag(valid, evalid, false, at(k));
        }
        c_kin_a.add_value(
            rec.kin_action.accel as f64,
            scalar(k, "kin_accel_unclipped")?.as_f64()?,
            at(k),
        );
        c_kin_k.add_value(
            rec.kin_action.curvature as f64,
            scalar(k, "kin_curvature_unclipped")?.as_f64()?,
            at(k),
        );
    }
    let mut out = pose;
    out.push(c_valid);
    out.push(c_timestep);
    out.extend(c_metric.into_iter().flat_map(|(a, b)| [a, b]));
    out.push(c_kin_a);
    out.push(c_kin_k);
    Ok(out)
}

fn read_box(f: &Field<'_>) -> Result<(Box2, f32)> {
    let z = if f.has("z") {
        f.get("z")?.as_f32()?
    } else {
        0.0
    };
    Ok((
        Box2 {
            x: f.get("x")?.as_f32()?,
            y: f.get("y")?.as_f32()?,
            yaw: f.get("yaw")?.as_f32()?,
            length: f.get("length")?.as_f32()?,
            width: f.get("width")?.as_f32()?,
        },
        z,
    ))
}

fn check_geometry(r: &Field<'_>) -> Result<Vec<FieldCheck>> {
    let mut c_overlap = FieldCheck::binary("overlap (has_overlap(a,b), has_overlap(b,a), metric)");
    let cases = r.get("inputs.overlap_cases")?;
    let exp = r.get("expected.overlap")?;
    for i in 0..cases.array_len()? {
        let c = cases.at(i)?;
        let e = exp.at(i)?;
        let name = c.get("name")?.as_str()?;
        let (a, _) = read_box(&c.get("box_a")?)?;
        let (b, _) = read_box(&c.get("box_b")?)?;
        let expected = e.get("overlap")?.as_bool()?;
        let labelled = e.get("boundary")?.as_bool()?
            || !e.get("stable_under_1cm_1mrad_perturbation")?.as_bool()?;
        // The metric on a two-object state, both valid.
        let mut tr = Trajectory::filled_invalid(2, 1);
        for (o, bx) in [a, b].iter().enumerate() {
            tr.x[o] = bx.x;
            tr.y[o] = bx.y;
            tr.yaw[o] = bx.yaw;
            tr.length[o] = bx.length;
            tr.width[o] = bx.width;
            tr.height[o] = 1.5;
            tr.valid[o] = true;
        }
        let metric = overlap::overlap(&tr, 0);
        for got in [
            overlap::has_overlap(&a, &b),
            overlap::has_overlap(&b, &a),
            metric.value[0] > 0.5,
            metric.value[1] > 0.5,
        ] {
            c_overlap.add_flag(got, expected, labelled, || name.to_string());
        }
    }

    let maps = r.get("inputs.roadgraph_maps")?;
    let cases = r.get("inputs.offroad_cases")?;
    let exp = r.get("expected.offroad")?;
    let mut c_off = FieldCheck::binary("offroad");
    let mut c_corner = FieldCheck::continuous("offroad.corner_xy", Tolerance::GEOMETRY);
    let mut c_sd = FieldCheck::continuous("offroad.corner_signed_distance", Tolerance::ONE_STEP);
    let mut c_sign = FieldCheck::binary("offroad.corner_signed_distance sign");
    let mut built: std::collections::HashMap<
        String,
        (crate::state::RoadgraphPoints, NearestEdgeIndex),
    > = std::collections::HashMap::new();
    for i in 0..cases.array_len()? {
        let c = cases.at(i)?;
        let e = exp.at(i)?;
        let name = c.get("name")?.as_str()?.to_string();
        let map = c.get("map")?.as_str()?.to_string();
        if !built.contains_key(&map) {
            let rg = inputs::roadgraph(&maps.get(&map)?)?;
            rg.validate()?;
            let idx = NearestEdgeIndex::build(&rg);
            built.insert(map.clone(), (rg, idx));
        }
        let (rg, idx) = &built[&map];
        let (b, z) = read_box(&c.get("box")?)?;
        let stable = e.get("stable_under_1cm_1mrad_perturbation")?.as_bool()?;
        let got = roadgraph::is_offroad(&b, z, rg, idx);
        c_off.add_flag(got, e.get("offroad")?.as_bool()?, !stable, || name.clone());
        let e_corners = e.get("corner_xy")?.f32s(&[4, 2])?;
        for (k, corner) in b.corners().iter().enumerate() {
            for d in 0..2 {
                c_corner.add_value(corner[d] as f64, e_corners[k * 2 + d] as f64, || {
                    format!("{name} corner {k}")
                });
            }
        }
        let e_sd = e.get("corner_signed_distance")?.f32s(&[4])?;
        let sd = roadgraph::corner_signed_distances(&b, z, rg, idx);
        for k in 0..4 {
            c_sd.add_value(sd[k] as f64, e_sd[k] as f64, || {
                format!("{name} corner {k}")
            });
            c_sign.add_flag(sd[k] > 0.0, e_sd[k] > 0.0, !stable, || {
                format!("{name} corner {k}")
            });
        }
    }
    Ok(vec![c_overlap, c_off, c_corner, c_sd, c_sign])
}
