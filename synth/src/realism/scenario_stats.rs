//! The realism statistics of one scenario, computed from the logged [`womd::Scenario`]
//! alone, so they mean the same for a synthetic and a real WOMD record.

use super::polyline;
use super::route::{lane_changes, route_signals, sdc_lanes, Bounds};
use crate::checks::sdc_actions;
use serde::{Deserialize, Serialize};
use womd::{FeatureKind, Scenario};

/// The SDC counts as stationary below this speed (m/s).
pub const STATIONARY_SPEED_MPS: f64 = 0.5;
/// A stop is a run of stationary steps at least this long (s).
pub const MIN_STOP_S: f64 = 1.0;
/// The study's horizon: progression is the straight-line distance between these log steps.
pub const HORIZON_STEPS: (usize, usize) = (10, 90);
/// Upper edges (m) of the distance bins for objects around the SDC at the current step;
/// the last bin is open.
pub const DISTANCE_BIN_EDGES_M: [f64; 4] = [10.0, 30.0, 50.0, 90.0];
/// Pedestrians closer than this to the SDC at the current step count as near (m).
pub const NEAR_PEDESTRIAN_M: f64 = 30.0;
/// WOMD road-line types that are solid: SOLID_SINGLE_WHITE (2), SOLID_DOUBLE_WHITE (3),
/// SOLID_SINGLE_YELLOW (6), SOLID_DOUBLE_YELLOW (7), PASSING_DOUBLE_YELLOW (8).
pub const SOLID_LINE_TYPES: [i32; 5] = [2, 3, 6, 7, 8];
/// Log step interval (s).
const DT_S: f64 = 0.1;

/// What the realism report measures in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioStats {
    /// The scenario id.
    pub id: String,
    /// SDC speed |v| at every valid step (m/s).
    pub sdc_speeds: Vec<f64>,
    /// Straight-line SDC distance from step 10 to step 90 (m); None if either is invalid.
    pub progression_m: Option<f64>,
    /// The SDC's expert actions (bicycle-model inverse, unclipped) over valid transitions.
    pub accels: Vec<f64>,
    /// Their curvatures (1/m).
    pub curvatures: Vec<f64>,
    /// Durations of the SDC's stops (runs of valid steps below [`STATIONARY_SPEED_MPS`]
    /// lasting at least [`MIN_STOP_S`]), in s; runs at the log's ends are cut there.
    pub stop_durations_s: Vec<f64>,
    /// Longest run below [`STATIONARY_SPEED_MPS`] (s).
    pub longest_stationary_s: f64,
    /// Tracks by type (SDC included), indexed by `ObjectType as usize`.
    pub objects_by_type: [usize; 5],
    /// Other objects valid at the current step by distance to the SDC (bins of
    /// [`DISTANCE_BIN_EDGES_M`], the last open).
    pub objects_by_distance: [usize; 5],
    /// Pedestrians within [`NEAR_PEDESTRIAN_M`] of the SDC at the current step.
    pub pedestrians_near: usize,
    /// A controlled signal on the SDC's route.
    pub signal_on_route: bool,
    /// A red phase on one of them.
    pub red_on_route: bool,
    /// Lane changes of the SDC (None without lane connectivity: tf.Example input).
    pub lane_changes: Option<usize>,
    /// Smallest distance of the SDC's centre to a solid road line over its valid steps
    /// (m); None when the map has none.
    pub min_solid_line_m: Option<f64>,
    /// The same to a road edge.
    pub min_road_edge_m: Option<f64>,
}

/// Smallest distance of the SDC's valid positions to the features `keep` selects.
fn min_distance(s: &Scenario, keep: impl Fn(&FeatureKind) -> bool) -> Option<f64> {
    let features: Vec<(&[[f64; 3]], Bounds)> = s
        .map_features
        .iter()
        .filter(|f| keep(&f.kind) && !f.points.is_empty())
        .map(|f| (f.points.as_slice(), Bounds::of(&f.points)))
        .collect();
    let o = &s.objects;
    let mut best: Option<f64> = None;
    for t in 0..s.num_steps() {
        let k = o.idx(s.sdc_index, t);
        if !o.valid[k] {
            continue;
        }
        for (pts, b) in &features {
            if best.is_some_and(|d| b.distance(o.x[k], o.y[k]) >= d) {
                continue;
            }
            if let Some(d) = polyline::distance(o.x[k], o.y[k], pts) {
                best = Some(best.map_or(d, |b| b.min(d)));
            }
        }
    }
    best
}

/// Runs of consecutive valid stationary steps, in steps.
fn stationary_runs(speeds: &[Option<f64>]) -> Vec<usize> {
    let mut runs = Vec::new();
    let mut n = 0;
    for v in speeds {
        if v.is_some_and(|v| v < STATIONARY_SPEED_MPS) {
            n += 1;
        } else if n > 0 {
            runs.push(n);
            n = 0;
        }
    }
    if n > 0 {
        runs.push(n);
    }
    runs
}

impl ScenarioStats {
    /// Measures `s` (any payload; fields the payload lacks come out `None`).
    pub fn of(s: &Scenario) -> Self {
        let o = &s.objects;
        let sdc = s.sdc_index;
        let speed_at: Vec<Option<f64>> = (0..s.num_steps())
            .map(|t| {
                let k = o.idx(sdc, t);
                o.valid[k].then(|| (o.vel_x[k] as f64).hypot(o.vel_y[k] as f64))
            })
            .collect();
        let (t0, t1) = HORIZON_STEPS;
        let progression_m = (t1 < s.num_steps())
            .then(|| (o.idx(sdc, t0), o.idx(sdc, t1)))
            .filter(|&(a, b)| o.valid[a] && o.valid[b])
            .map(|(a, b)| (o.x[b] - o.x[a]).hypot(o.y[b] - o.y[a]));
        let actions: Vec<_> = sdc_actions(s).into_iter().flatten().collect();
        let runs = stationary_runs(&speed_at);
        let min_stop = (MIN_STOP_S / DT_S).round() as usize;

        let mut objects_by_distance = [0; 5];
        let mut pedestrians_near = 0;
        let now = s.current_time_index.min(s.num_steps().saturating_sub(1));
        let ks = o.idx(sdc, now);
        if o.valid[ks] {
            for a in (0..o.num_objects).filter(|&a| a != sdc) {
                let k = o.idx(a, now);
                if !o.valid[k] {
                    continue;
                }
                let d = (o.x[k] - o.x[ks]).hypot(o.y[k] - o.y[ks]);
                objects_by_distance[DISTANCE_BIN_EDGES_M.partition_point(|e| *e <= d)] += 1;
                if o.object_type[a] == womd::ObjectType::Pedestrian && d < NEAR_PEDESTRIAN_M {
                    pedestrians_near += 1;
                }
            }
        }
        let matched = sdc_lanes(s);
        let signals = route_signals(s, &matched);
        Self {
            id: s.id.clone(),
            sdc_speeds: speed_at.iter().flatten().copied().collect(),
            progression_m,
            accels: actions.iter().map(|a| a.accel as f64).collect(),
            curvatures: actions.iter().map(|a| a.curvature as f64).collect(),
            stop_durations_s: runs
                .iter()
                .filter(|&&n| n >= min_stop)
                .map(|&n| n as f64 * DT_S)
                .collect(),
            longest_stationary_s: runs.iter().max().map_or(0.0, |&n| n as f64 * DT_S),
            objects_by_type: s.tracks_by_type(),
            objects_by_distance,
            pedestrians_near,
            signal_on_route: signals.controlled,
            red_on_route: signals.red,
            lane_changes: lane_changes(s, &matched),
            min_solid_line_m: min_distance(
                s,
                |k| matches!(k, FeatureKind::RoadLine { line_type } if SOLID_LINE_TYPES.contains(line_type)),
            ),
            min_road_edge_m: min_distance(s, |k| matches!(k, FeatureKind::RoadEdge { .. })),
        }
    }

    /// Whether the SDC stood below [`STATIONARY_SPEED_MPS`] for at least `secs` in a row.
    pub fn stationary_for(&self, secs: f64) -> bool {
        self.longest_stationary_s + 1e-9 >= secs
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use womd::{Lane, MapFeature, ObjectType, Objects, Payload, SignalState, Signals};

    const T: usize = 91;

    fn lane() -> Lane {
        Lane {
            lane_type: 2,
            speed_limit_mph: Some(25.0),
            interpolating: false,
            entry_lanes: Some(vec![]),
            exit_lanes: Some(vec![]),
            left_neighbors: vec![],
            right_neighbors: vec![],
            left_boundaries: vec![],
            right_boundaries: vec![],
        }
    }

    /// An SDC that stands for 3 s (steps 0–29), then drives east at 5 m/s on a lane along
    /// the x axis, with a solid line 1.5 m to its left, a road edge 2 m to its right, a red
    /// signal on its lane, a pedestrian 10 m and a car 40 m away at t = 10.
    pub(crate) fn known_scenario() -> Scenario {
        let n = 3 * T;
        let mut o = Objects {
            num_objects: 3,
            num_steps: T,
            id: vec![7, 8, 9],
            object_type: vec![
                ObjectType::Vehicle,
                ObjectType::Pedestrian,
                ObjectType::Vehicle,
            ],
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            yaw: vec![0.0; n],
            length: vec![4.8; n],
            width: vec![2.1; n],
            height: vec![1.7; n],
            vel_x: vec![0.0; n],
            vel_y: vec![0.0; n],
            valid: vec![true; n],
        };
        for t in 0..T {
            let k = o.idx(0, t);
            o.x[k] = 0.5 * t.saturating_sub(30) as f64;
            o.vel_x[k] = if t >= 30 { 5.0 } else { 0.0 };
            let p = o.idx(1, t);
            o.y[p] = 10.0;
            let c = o.idx(2, t);
            o.x[c] = 40.0;
        }
        let line = |y: f64| vec![[-10.0, y, 0.0], [100.0, y, 0.0]];
        Scenario {
            id: "known".into(),
            payload: Payload::Scenario,
            timestamps_seconds: (0..T).map(|t| t as f64 * 0.1).collect(),
            current_time_index: 10,
            sdc_index: 0,
            objects: o,
            tracks_to_predict: vec![],
            objects_of_interest: vec![],
            map_features: vec![
                MapFeature {
                    id: 1,
                    kind: FeatureKind::Lane(lane()),
                    points: line(0.0),
                },
                MapFeature {
                    id: 2,
                    kind: FeatureKind::RoadLine { line_type: 2 },
                    points: line(1.5),
                },
                MapFeature {
                    id: 3,
                    kind: FeatureKind::RoadEdge { edge_type: 1 },
                    points: line(-2.0),
                },
                MapFeature {
                    id: 4,
                    kind: FeatureKind::RoadLine { line_type: 1 },
                    points: line(0.5),
                },
            ],
            roadgraph_samples: None,
            signals: Signals {
                num_steps: T,
                lane_ids: vec![1],
                state: vec![SignalState::Stop; T],
                stop_point: vec![[90.0, 0.0, 0.0]; T],
                valid: vec![true; T],
            },
        }
    }

    #[test]
    fn known_scenario_statistics() {
        let s = ScenarioStats::of(&known_scenario());
        let p = s.progression_m.unwrap();
        assert!((p - 30.0).abs() < 1e-9, "progression {p}");
        assert_eq!(s.sdc_speeds.len(), T);
        assert_eq!(s.sdc_speeds.iter().filter(|&&v| v < 0.5).count(), 30);
        assert!((s.longest_stationary_s - 3.0).abs() < 1e-9);
        assert_eq!(s.stop_durations_s.len(), 1);
        assert!(s.stationary_for(2.0) && !s.stationary_for(3.5));
        assert_eq!(s.objects_by_type[ObjectType::Vehicle as usize], 2);
        assert_eq!(s.objects_by_type[ObjectType::Pedestrian as usize], 1);
        // Pedestrian at 10 m falls in [10, 30), the car 40 m away in [30, 50).
        assert_eq!(s.objects_by_distance, [0, 1, 1, 0, 0]);
        assert_eq!(s.pedestrians_near, 1);
        assert!(s.signal_on_route && s.red_on_route);
        assert_eq!(s.lane_changes, Some(0));
        // The broken line at 0.5 m is not solid.
        assert!((s.min_solid_line_m.unwrap() - 1.5).abs() < 1e-9);
        assert!((s.min_road_edge_m.unwrap() - 2.0).abs() < 1e-9);
        assert_eq!(s.accels.len(), T - 1);
    }

    #[test]
    fn invalid_horizon_end_leaves_progression_unmeasured() {
        let mut sc = known_scenario();
        let k = sc.objects.idx(0, 90);
        sc.objects.valid[k] = false;
        assert_eq!(ScenarioStats::of(&sc).progression_m, None);
    }
}
