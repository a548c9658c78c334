//! Which lanes the SDC drove on (the nearest heading-aligned lane centre at each logged
//! step), and what follows from them: the traffic signals on its route and its lane changes.

use super::polyline;
use std::collections::BTreeSet;
use womd::{FeatureKind, Lane, Scenario};

/// A step matches a lane whose centre is at most this far from the SDC's centre (m).
pub const LANE_MATCH_RADIUS_M: f64 = 2.5;
/// … and whose direction there is within this angle of the SDC's heading (rad, 35°).
pub const LANE_MATCH_ANGLE_RAD: f64 = 0.61;
/// A lane counts as driven on (for lane changes) only when matched this many steps in a
/// row (1 s), so flicker at a lane boundary is not a lane change.
pub const MIN_LANE_RUN_STEPS: usize = 10;

/// Axis-aligned bounds of a polyline, to skip far features cheaply.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds {
    min: [f64; 2],
    max: [f64; 2],
}

impl Bounds {
    pub(crate) fn of(points: &[[f64; 3]]) -> Self {
        let mut b = Bounds {
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        };
        for p in points {
            b.min = [b.min[0].min(p[0]), b.min[1].min(p[1])];
            b.max = [b.max[0].max(p[0]), b.max[1].max(p[1])];
        }
        b
    }
    /// Distance from (x, y) to the box (0 inside); a lower bound on the distance to the polyline.
    pub(crate) fn distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(x - self.max[0]).max(0.0);
        let dy = (self.min[1] - y).max(y - self.max[1]).max(0.0);
        dx.hypot(dy)
    }
}

/// The lane-centre features of a scenario with their bounds: (feature index, lane, bounds).
fn lanes(s: &Scenario) -> Vec<(usize, &Lane, Bounds)> {
    s.map_features
        .iter()
        .enumerate()
        .filter_map(|(i, f)| match &f.kind {
            FeatureKind::Lane(l) if f.points.len() >= 2 => Some((i, l, Bounds::of(&f.points))),
            _ => None,
        })
        .collect()
}

/// Map-feature index of the lane matched at each step of the SDC (None: invalid or no lane
/// within [`LANE_MATCH_RADIUS_M`] and [`LANE_MATCH_ANGLE_RAD`]).
pub fn sdc_lanes(s: &Scenario) -> Vec<Option<usize>> {
    let lanes = lanes(s);
    let o = &s.objects;
    (0..s.num_steps())
        .map(|t| {
            let k = o.idx(s.sdc_index, t);
            if !o.valid[k] {
                return None;
            }
            let (x, y, h) = (o.x[k], o.y[k], o.yaw[k] as f64);
            let mut best: Option<(usize, f64)> = None;
            for (i, _, b) in &lanes {
                if b.distance(x, y) > LANE_MATCH_RADIUS_M {
                    continue;
                }
                let pts = &s.map_features[*i].points;
                if let Some(d) = polyline::aligned_distance(x, y, h, LANE_MATCH_ANGLE_RAD, pts) {
                    if d <= LANE_MATCH_RADIUS_M && best.is_none_or(|(_, bd)| d < bd) {
                        best = Some((*i, d));
                    }
                }
            }
            best.map(|(i, _)| i)
        })
        .collect()
}

/// Whether a controlled signal lies on the SDC's route, and whether one of them shows red.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RouteSignals {
    /// A signal controls a lane the SDC drove on, or an exit of the last lane it drove on
    /// (so an SDC waiting at a stop line counts).
    pub controlled: bool,
    /// One of those signals is red (ARROW_STOP, STOP, FLASHING_STOP) at some valid step.
    pub red: bool,
}

/// The signals on the SDC's route, from the lanes [`sdc_lanes`] matched.
pub fn route_signals(s: &Scenario, matched: &[Option<usize>]) -> RouteSignals {
    let mut ids: BTreeSet<i64> = matched
        .iter()
        .flatten()
        .map(|&i| s.map_features[i].id)
        .collect();
    if let Some(&last) = matched.iter().flatten().last() {
        if let FeatureKind::Lane(l) = &s.map_features[last].kind {
            ids.extend(l.exit_lanes.iter().flatten());
        }
    }
    let sig = &s.signals;
    let mut out = RouteSignals {
        controlled: false,
        red: false,
    };
    for (j, lane) in sig.lane_ids.iter().enumerate() {
        if !ids.contains(lane) {
            continue;
        }
        for t in 0..sig.num_steps {
            let k = sig.idx(j, t);
            if sig.valid[k] {
                out.controlled = true;
                out.red |= sig.state[k].is_red();
            }
        }
    }
    out
}

/// Lane changes of the SDC: transitions between runs of at least [`MIN_LANE_RUN_STEPS`]
/// matched steps on two lanes that are left/right neighbours. `None` without lane
/// connectivity (tf.Example input carries no neighbours).
pub fn lane_changes(s: &Scenario, matched: &[Option<usize>]) -> Option<usize> {
    if !s.has_lane_connectivity() {
        return None;
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &m in matched {
        match (m, runs.last_mut()) {
            (Some(l), Some((rl, n))) if *rl == l => *n += 1,
            (Some(l), _) => runs.push((l, 1)),
            (None, _) => {}
        }
    }
    let mut kept: Vec<usize> = Vec::new();
    for (l, n) in runs {
        if n >= MIN_LANE_RUN_STEPS && kept.last() != Some(&l) {
            kept.push(l);
        }
    }
    let neighbours = |a: usize, b: usize| match &s.map_features[a].kind {
        FeatureKind::Lane(l) => {
            let id = s.map_features[b].id;
            l.left_neighbors
                .iter()
                .chain(&l.right_neighbors)
                .any(|n| n.feature_id == id)
        }
        _ => false,
    };
    Some(
        kept.windows(2)
            .filter(|w| neighbours(w[0], w[1]) || neighbours(w[1], w[0]))
            .count(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realism::scenario_stats::tests::known_scenario;
    use womd::{LaneNeighbor, MapFeature};

    /// The known scenario with a second lane 3.5 m to the left of the first, its neighbour,
    /// and the SDC on it from step 60; a one-step flicker back at step 80 is ignored.
    fn with_lane_change() -> Scenario {
        let mut s = known_scenario();
        let FeatureKind::Lane(mut left) = s.map_features[0].kind.clone() else {
            unreachable!()
        };
        let neighbour = |id| LaneNeighbor {
            feature_id: id,
            self_start_index: 0,
            self_end_index: 1,
            neighbor_start_index: 0,
            neighbor_end_index: 1,
            boundaries: vec![],
        };
        left.right_neighbors = vec![neighbour(1)];
        s.map_features.push(MapFeature {
            id: 5,
            kind: FeatureKind::Lane(left),
            points: vec![[-10.0, 3.5, 0.0], [100.0, 3.5, 0.0]],
        });
        for t in 60..91 {
            let k = s.objects.idx(0, t);
            s.objects.y[k] = if t == 80 { 0.0 } else { 3.5 };
        }
        s
    }

    #[test]
    fn lanes_are_matched_by_position_and_heading() {
        let s = with_lane_change();
        let m = sdc_lanes(&s);
        assert_eq!(m[0], Some(0));
        assert_eq!(m[70], Some(4));
        // Facing west, no lane is aligned.
        let mut w = s.clone();
        let k = w.objects.idx(0, 5);
        w.objects.yaw[k] = std::f32::consts::PI;
        assert_eq!(sdc_lanes(&w)[5], None);
    }

    #[test]
    fn a_neighbour_transition_is_one_lane_change() {
        let s = with_lane_change();
        assert_eq!(lane_changes(&s, &sdc_lanes(&s)), Some(1));
        let mut no_links = s.clone();
        no_links.payload = womd::Payload::TfExample;
        assert_eq!(lane_changes(&no_links, &sdc_lanes(&no_links)), None);
    }

    #[test]
    fn signals_off_the_route_do_not_count() {
        let mut s = known_scenario();
        s.signals.lane_ids = vec![99];
        let sig = route_signals(&s, &sdc_lanes(&s));
        assert!(!sig.controlled && !sig.red);
    }
}
