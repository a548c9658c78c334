//! Procedural road maps: the lane graph the traffic model drives on, and its conversion to
//! WOMD map features (lane centres, road lines, road edges, crosswalks).
//!
//! Conventions: lane centrelines are sampled every ≤ 0.5 m; road edges are oriented so the
//! drivable area lies on their left; feature ids are unique within a scenario.

mod corridor;
mod intersection;
mod merge;
#[cfg(test)]
mod tests;

pub use corridor::{build_curved, build_straight};
pub use intersection::build_intersection;
pub use merge::build_merge;

use crate::config::Family;
use crate::geom::{Path, Pose};
use crate::signals::SignalPlan;
use womd::{BoundarySegment, FeatureKind, LaneNeighbor, MapFeature};

/// Spacing of every emitted polyline (WOMD samples lanes and edges about every 0.5 m).
pub const SAMPLE_SPACING_M: f64 = 0.5;
/// m/s per mph.
pub const MPS_PER_MPH: f64 = 0.44704;

/// WOMD lane types.
pub const LANE_FREEWAY: i32 = 1;
pub const LANE_SURFACE_STREET: i32 = 2;
/// WOMD road-line types.
pub const LINE_BROKEN_SINGLE_WHITE: i32 = 1;
pub const LINE_SOLID_SINGLE_WHITE: i32 = 2;
pub const LINE_BROKEN_SINGLE_YELLOW: i32 = 4;
pub const LINE_SOLID_DOUBLE_YELLOW: i32 = 7;
/// WOMD road-edge types.
pub const EDGE_BOUNDARY: i32 = 1;
pub const EDGE_MEDIAN: i32 = 2;

/// What moves on a lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LaneKind {
    /// A road lane (emitted as a WOMD lane centre).
    Road {
        lane_type: i32,
        speed_limit_mps: f64,
    },
    /// A pedestrian walkway (not emitted; WOMD has no sidewalk features).
    Walk,
}

/// The signal controlling a connector lane through an intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalHead {
    /// Approach (arm) index in the signal plan.
    pub approach: usize,
    /// Left turns show arrow states.
    pub left_turn: bool,
}

/// One lane of the internal graph.
#[derive(Debug, Clone)]
pub struct Lane {
    pub id: i64,
    pub path: Path,
    pub kind: LaneKind,
    pub width: f64,
    pub successors: Vec<usize>,
    pub predecessors: Vec<usize>,
    /// Same-direction neighbours a vehicle may change into (several where the neighbour is split).
    pub left: Vec<usize>,
    pub right: Vec<usize>,
    /// Whether discretionary lane changes out of this lane are allowed.
    pub lane_change: bool,
    /// Vehicles on this lane must change left before its end (acceleration lane).
    pub mandatory_merge_before: Option<f64>,
    pub signal: Option<SignalHead>,
    /// A pedestrian crossing released by the signal plan's walk phase.
    pub crossing: bool,
    /// Inside an intersection (WOMD `interpolating`).
    pub interpolating: bool,
    pub left_boundary: Option<(i64, i32)>,
    pub right_boundary: Option<(i64, i32)>,
}

impl Lane {
    pub fn speed_limit(&self) -> f64 {
        match self.kind {
            LaneKind::Road {
                speed_limit_mps, ..
            } => speed_limit_mps,
            LaneKind::Walk => 1.5,
        }
    }
}

/// A polyline feature (road line or road edge) with its type.
#[derive(Debug, Clone)]
pub struct Polyline {
    pub id: i64,
    pub kind: i32,
    pub points: Vec<[f64; 3]>,
}

/// A straight road piece with known lateral extent, for placing parked cars and crossing pedestrians.
#[derive(Debug, Clone)]
pub struct Corridor {
    /// Reference line; forward lanes lie to its right, backward lanes to its left.
    pub reference: Path,
    /// Lateral offset of the right and left road edges (right negative).
    pub right_edge: f64,
    pub left_edge: f64,
    pub forward_lanes: Vec<usize>,
    pub backward_lanes: Vec<usize>,
    /// Whether pedestrians and parked cars belong here (surface streets).
    pub urban: bool,
}

/// A complete procedural map.
#[derive(Debug, Clone)]
pub struct RoadMap {
    pub family: Family,
    pub lanes: Vec<Lane>,
    pub lines: Vec<Polyline>,
    pub edges: Vec<Polyline>,
    pub crosswalks: Vec<Polyline>,
    pub corridors: Vec<Corridor>,
    pub signals: Option<SignalPlan>,
    next_id: i64,
}

impl RoadMap {
    /// The acceleration lane of a merge map (the lane that must merge before its end).
    pub fn acceleration_lane(&self) -> Option<usize> {
        self.lanes
            .iter()
            .position(|l| l.mandatory_merge_before.is_some())
    }

    /// The lanes beside `lane`, left ones first.
    pub fn neighbours(&self, lane: usize) -> Vec<usize> {
        let l = &self.lanes[lane];
        l.left.iter().chain(&l.right).copied().collect()
    }

    pub fn new(family: Family, first_id: i64) -> Self {
        Self {
            family,
            lanes: Vec::new(),
            lines: Vec::new(),
            edges: Vec::new(),
            crosswalks: Vec::new(),
            corridors: Vec::new(),
            signals: None,
            next_id: first_id,
        }
    }

    fn fresh_id(&mut self) -> i64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Adds a lane with no connections; returns its index.
    pub fn add_lane(&mut self, path: Path, kind: LaneKind, width: f64) -> usize {
        let id = self.fresh_id();
        self.lanes.push(Lane {
            id,
            path,
            kind,
            width,
            successors: Vec::new(),
            predecessors: Vec::new(),
            left: Vec::new(),
            right: Vec::new(),
            lane_change: false,
            mandatory_merge_before: None,
            signal: None,
            crossing: false,
            interpolating: false,
            left_boundary: None,
            right_boundary: None,
        });
        self.lanes.len() - 1
    }

    /// Connects `from` → `to`.
    pub fn connect(&mut self, from: usize, to: usize) {
        self.lanes[from].successors.push(to);
        self.lanes[to].predecessors.push(from);
    }

    /// Adds a road line along `path`; returns its feature id.
    pub fn add_line(&mut self, path: &Path, kind: i32) -> i64 {
        let id = self.fresh_id();
        self.lines.push(Polyline {
            id,
            kind,
            points: path.sample(SAMPLE_SPACING_M),
        });
        id
    }

    /// Adds a road edge through the given pieces in order (drivable area on the left).
    pub fn add_edge(&mut self, pieces: &[Vec<[f64; 3]>], kind: i32) -> i64 {
        let id = self.fresh_id();
        let mut points: Vec<[f64; 3]> = Vec::new();
        for piece in pieces {
            for p in piece {
                let dup = points
                    .last()
                    .is_some_and(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < 0.05);
                if !dup {
                    points.push(*p);
                }
            }
        }
        self.edges.push(Polyline { id, kind, points });
        id
    }

    /// Adds a crosswalk polygon.
    pub fn add_crosswalk(&mut self, polygon: Vec<[f64; 3]>) -> i64 {
        let id = self.fresh_id();
        self.crosswalks.push(Polyline {
            id,
            kind: 0,
            points: polygon,
        });
        id
    }

    /// WOMD map features: road lanes, road lines, road edges and crosswalks.
    pub fn to_features(&self) -> Vec<MapFeature> {
        let samples: Vec<Vec<[f64; 3]>> = self
            .lanes
            .iter()
            .map(|l| l.path.sample(SAMPLE_SPACING_M))
            .collect();
        let last = |i: usize| samples[i].len() as i32 - 1;
        let neighbours = |me: usize, others: &[usize]| -> Vec<LaneNeighbor> {
            others
                .iter()
                .map(|&o| {
                    // The index ranges where the two lanes run side by side.
                    let (a, b) = overlap_range(&self.lanes[me].path, &self.lanes[o].path);
                    let n_me = last(me) as f64;
                    let n_o = last(o) as f64;
                    let (oa, ob) = overlap_range(&self.lanes[o].path, &self.lanes[me].path);
                    LaneNeighbor {
                        feature_id: self.lanes[o].id,
                        self_start_index: (a * n_me).round() as i32,
                        self_end_index: (b * n_me).round() as i32,
                        neighbor_start_index: (oa * n_o).round() as i32,
                        neighbor_end_index: (ob * n_o).round() as i32,
                        boundaries: Vec::new(),
                    }
                })
                .collect()
        };
        let mut out = Vec::new();
        for (i, lane) in self.lanes.iter().enumerate() {
            let LaneKind::Road {
                lane_type,
                speed_limit_mps,
            } = lane.kind
            else {
                continue;
            };
            let boundary = |b: Option<(i64, i32)>| -> Vec<BoundarySegment> {
                b.map(|(id, t)| BoundarySegment {
                    lane_start_index: 0,
                    lane_end_index: last(i),
                    boundary_feature_id: id,
                    boundary_type: t,
                })
                .into_iter()
                .collect()
            };
            let road_only = |v: &[usize]| -> Vec<i64> {
                v.iter()
                    .filter(|&&j| matches!(self.lanes[j].kind, LaneKind::Road { .. }))
                    .map(|&j| self.lanes[j].id)
                    .collect()
            };
            out.push(MapFeature {
                id: lane.id,
                kind: FeatureKind::Lane(womd::Lane {
                    lane_type,
                    speed_limit_mph: Some((speed_limit_mps / MPS_PER_MPH).round()),
                    interpolating: lane.interpolating,
                    entry_lanes: Some(road_only(&lane.predecessors)),
                    exit_lanes: Some(road_only(&lane.successors)),
                    left_neighbors: neighbours(i, &lane.left),
                    right_neighbors: neighbours(i, &lane.right),
                    left_boundaries: boundary(lane.left_boundary),
                    right_boundaries: boundary(lane.right_boundary),
                }),
                points: samples[i].clone(),
            });
        }
        for l in &self.lines {
            out.push(MapFeature {
                id: l.id,
                kind: FeatureKind::RoadLine { line_type: l.kind },
                points: l.points.clone(),
            });
        }
        for e in &self.edges {
            out.push(MapFeature {
                id: e.id,
                kind: FeatureKind::RoadEdge { edge_type: e.kind },
                points: e.points.clone(),
            });
        }
        for c in &self.crosswalks {
            out.push(MapFeature {
                id: c.id,
                kind: FeatureKind::Crosswalk,
                points: c.points.clone(),
            });
        }
        out
    }
}

/// The fraction range [a, b] of `me` whose points project into the interior of `other`.
fn overlap_range(me: &Path, other: &Path) -> (f64, f64) {
    let n = 40;
    let inside: Vec<bool> = (0..=n)
        .map(|k| {
            let (p, _) = me.eval(me.length() * k as f64 / n as f64);
            let (s, _) = other.project(p.x, p.y);
            s > 1e-6 && s < other.length() - 1e-6
        })
        .collect();
    let first = inside.iter().position(|b| *b).unwrap_or(0);
    let last = inside.iter().rposition(|b| *b).unwrap_or(n);
    (first as f64 / n as f64, last as f64 / n as f64)
}

/// Samples the part [s0, s1] of a path (both ends included, ≤ `SAMPLE_SPACING_M` apart).
pub fn sample_range(path: &Path, s0: f64, s1: f64) -> Vec<[f64; 3]> {
    let n = ((s1 - s0).abs() / SAMPLE_SPACING_M).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| {
            let (p, _) = path.eval(s0 + (s1 - s0) * i as f64 / n as f64);
            [p.x, p.y, 0.0]
        })
        .collect()
}
