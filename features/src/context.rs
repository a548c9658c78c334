//! Static per-scenario context, computed once and shared by every step's extraction:
//! lane centrelines (ids, exit connectivity, resampled points), traffic signals by lane
//! id per step, and the SDC's logged positions (for the goal).

use std::collections::HashMap;

use womd::{FeatureKind, Scenario, SignalState};

use crate::error::{FeaturesError, Result};
use crate::geometry::{resample, Aabb};
use crate::layout::LANE_POINTS;

/// One lane centreline in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneGeom {
    /// Map feature id.
    pub id: i64,
    /// Polyline vertices (x, y); never empty.
    pub points: Vec<[f64; 2]>,
    /// Bounding box of `points`.
    pub bbox: Aabb,
    /// `points` resampled to `LANE_POINTS` equally spaced in arc length.
    pub resampled: [[f64; 2]; LANE_POINTS],
    /// Indices (into [`SceneContext::lanes`]) of the exit lanes present in the map.
    pub exits: Vec<usize>,
}

/// One traffic signal at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalAt {
    /// Controlled lane's map feature id.
    pub lane_id: i64,
    /// Index of the controlled lane in [`SceneContext::lanes`], if the map has it.
    pub lane: Option<usize>,
    /// The signal's state at this step.
    pub state: SignalState,
    /// Stop point (x, y).
    pub stop_point: [f64; 2],
}

/// Everything the extractor needs that does not change during an episode.
#[derive(Debug, Clone)]
pub struct SceneContext {
    /// Scenario id (for error messages and keys).
    pub scenario_id: String,
    /// Steps in the scenario.
    pub num_steps: usize,
    /// Lane centrelines with at least one point, in map order.
    pub lanes: Vec<LaneGeom>,
    /// Whether exit-lane connectivity is present (Scenario payload) or not (tf.Example).
    pub has_connectivity: bool,
    /// Valid signals per step (`signals[t]`).
    pub signals: Vec<Vec<SignalAt>>,
    /// The SDC's logged position per step, `None` where the log is invalid.
    pub sdc_log: Vec<Option<[f64; 2]>>,
}

impl SceneContext {
    /// Builds the context and checks the scenario's array shapes.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        check_shapes(scenario)?;
        let o = &scenario.objects;
        let t_len = o.num_steps;

        let mut lanes = Vec::new();
        let mut exit_ids: Vec<Vec<i64>> = Vec::new();
        for f in &scenario.map_features {
            let FeatureKind::Lane(lane) = &f.kind else {
                continue;
            };
            if f.points.is_empty() {
                continue;
            }
            let points: Vec<[f64; 2]> = f.points.iter().map(|p| [p[0], p[1]]).collect();
            lanes.push(LaneGeom {
                id: f.id,
                bbox: Aabb::of(&points),
                resampled: resample::<LANE_POINTS>(&points),
                points,
                exits: Vec::new(),
            });
            exit_ids.push(lane.exit_lanes.clone().unwrap_or_default());
        }
        // First occurrence wins if a malformed map repeats an id.
        let mut by_id = HashMap::with_capacity(lanes.len());
        for (i, l) in lanes.iter().enumerate() {
            by_id.entry(l.id).or_insert(i);
        }
        for (lane, ids) in lanes.iter_mut().zip(&exit_ids) {
            lane.exits = ids.iter().filter_map(|id| by_id.get(id).copied()).collect();
        }

        let s = &scenario.signals;
        let mut signals = vec![Vec::new(); t_len];
        for (t, at) in signals.iter_mut().enumerate().take(s.num_steps.min(t_len)) {
            for (k, &lane_id) in s.lane_ids.iter().enumerate() {
                let i = s.idx(k, t);
                if s.valid[i] {
                    at.push(SignalAt {
                        lane_id,
                        lane: by_id.get(&lane_id).copied(),
                        state: s.state[i],
                        stop_point: [s.stop_point[i][0], s.stop_point[i][1]],
                    });
                }
            }
        }

        let sdc = scenario.sdc_index;
        let sdc_log = (0..t_len)
            .map(|t| {
                let i = o.idx(sdc, t);
                o.valid[i].then(|| [o.x[i], o.y[i]])
            })
            .collect();

        Ok(Self {
            scenario_id: scenario.id.clone(),
            num_steps: t_len,
            lanes,
            has_connectivity: scenario.has_lane_connectivity(),
            signals,
            sdc_log,
        })
    }
}

fn check_shapes(s: &Scenario) -> Result<()> {
    let bad = |reason: String| {
        Err(FeaturesError::MalformedScenario {
            scenario: s.id.clone(),
            reason,
        })
    };
    let o = &s.objects;
    let n = o.num_objects * o.num_steps;
    let lens = [
        ("x", o.x.len()),
        ("y", o.y.len()),
        ("yaw", o.yaw.len()),
        ("vel_x", o.vel_x.len()),
        ("vel_y", o.vel_y.len()),
        ("length", o.length.len()),
        ("width", o.width.len()),
        ("valid", o.valid.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return bad(format!(
                "objects.{name} has {len} values, expected {} x {} = {n}",
                o.num_objects, o.num_steps
            ));
        }
    }
    if o.object_type.len() != o.num_objects {
        return bad(format!(
            "objects.object_type has {} values for {} objects",
            o.object_type.len(),
            o.num_objects
        ));
    }
    if s.sdc_index >= o.num_objects {
        return bad(format!(
            "sdc_index {} >= num_objects {}",
            s.sdc_index, o.num_objects
        ));
    }
    let sg = &s.signals;
    let m = sg.lane_ids.len() * sg.num_steps;
    if sg.state.len() != m || sg.stop_point.len() != m || sg.valid.len() != m {
        return bad(format!(
            "signal arrays do not match {} signals x {} steps",
            sg.lane_ids.len(),
            sg.num_steps
        ));
    }
    Ok(())
}
