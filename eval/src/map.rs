//! The map as the metrics and the rollout logs read it: every map feature as a 2-D
//! polyline with its Waymax map element type, lane connectivity (predecessors) and the
//! SDC's logged path.

use std::collections::HashMap;

use womd::{FeatureKind, Scenario};

/// One map feature as a polyline (a polygon's vertices, or a single point).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Map feature id.
    pub id: i64,
    /// Waymax `MapElementIds` type (1–3 lane centres, 6–13 road lines, 15–16 road edges, …).
    pub kind: i32,
    /// Vertices (x, y) in metres, in the scenario's world frame.
    pub points: Vec<[f64; 2]>,
}

impl Polyline {
    /// Whether this is a lane centreline (types 0–3).
    pub fn is_lane(&self) -> bool {
        (0..=3).contains(&self.kind)
    }
    /// Whether this is a road edge (boundary or median).
    pub fn is_road_edge(&self) -> bool {
        matches!(self.kind, 14..=16)
    }
}

/// The static map of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct MapInfo {
    /// Every map feature of the scenario, in its order.
    pub polylines: Vec<Polyline>,
    /// Lane id → index into `polylines` (first occurrence wins).
    pub lane_index: HashMap<i64, usize>,
    /// Lane id → ids of its predecessor lanes (its entry lanes and every lane that lists
    /// it as an exit), empty without lane connectivity (tf.Example input).
    pub predecessors: HashMap<i64, Vec<i64>>,
    /// The SDC's valid logged positions, in time order.
    pub sdc_log_path: Vec<[f64; 2]>,
}

impl MapInfo {
    /// Builds the map of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let mut polylines = Vec::with_capacity(scenario.map_features.len());
        let mut lane_index = HashMap::new();
        let mut predecessors: HashMap<i64, Vec<i64>> = HashMap::new();
        for f in &scenario.map_features {
            let kind = sim::convert::map_element_type(&f.kind);
            if let FeatureKind::Lane(lane) = &f.kind {
                lane_index.entry(f.id).or_insert(polylines.len());
                for &e in lane.entry_lanes.iter().flatten() {
                    push_unique(predecessors.entry(f.id).or_default(), e);
                }
                for &x in lane.exit_lanes.iter().flatten() {
                    push_unique(predecessors.entry(x).or_default(), f.id);
                }
            }
            polylines.push(Polyline {
                id: f.id,
                kind,
                points: f.points.iter().map(|p| [p[0], p[1]]).collect(),
            });
        }
        let o = &scenario.objects;
        let sdc_log_path = if scenario.sdc_index < o.num_objects {
            (0..o.num_steps)
                .filter_map(|t| {
                    let i = o.idx(scenario.sdc_index, t);
                    o.valid[i].then(|| [o.x[i], o.y[i]])
                })
                .collect()
        } else {
            Vec::new()
        };
        Self {
            polylines,
            lane_index,
            predecessors,
            sdc_log_path,
        }
    }

    /// The lane centreline with map feature id `id`.
    pub fn lane(&self, id: i64) -> Option<&Polyline> {
        self.lane_index.get(&id).map(|&i| &self.polylines[i])
    }
}

fn push_unique(v: &mut Vec<i64>, x: i64) {
    if !v.contains(&x) {
        v.push(x);
    }
}
