//! Map features: the `feature_data` oneof with protobuf's merge rules, points straight
//! into each feature's point vector.

use super::{f64_at, i32_of, invalid, packed_varints, Known};
use crate::error::Result;
use crate::scenario::*;
use crate::tfrecord::RecordLocation;
use crate::wire::{Reader, WireResult};

const MAP_POINT: &Known = &[
    (1, "x", "fixed64"),
    (2, "y", "fixed64"),
    (3, "z", "fixed64"),
];
const MAP_FEATURE: &Known = &[
    (1, "id", "varint"),
    (3, "lane", "length-delimited"),
    (4, "road_line", "length-delimited"),
    (5, "road_edge", "length-delimited"),
    (7, "stop_sign", "length-delimited"),
    (8, "crosswalk", "length-delimited"),
    (9, "speed_bump", "length-delimited"),
    (10, "driveway", "length-delimited"),
];
const LANE: &Known = &[
    (1, "speed_limit_mph", "fixed64"),
    (2, "type", "varint"),
    (3, "interpolating", "varint"),
    (8, "polyline", "length-delimited"),
    (9, "entry_lanes", "varint or packed"),
    (10, "exit_lanes", "varint or packed"),
    (11, "left_neighbors", "length-delimited"),
    (12, "right_neighbors", "length-delimited"),
    (13, "left_boundaries", "length-delimited"),
    (14, "right_boundaries", "length-delimited"),
];
const BOUNDARY: &Known = &[
    (1, "lane_start_index", "varint"),
    (2, "lane_end_index", "varint"),
    (3, "boundary_feature_id", "varint"),
    (4, "boundary_type", "varint"),
];
const NEIGHBOR: &Known = &[
    (1, "feature_id", "varint"),
    (2, "self_start_index", "varint"),
    (3, "self_end_index", "varint"),
    (4, "neighbor_start_index", "varint"),
    (5, "neighbor_end_index", "varint"),
    (6, "boundaries", "length-delimited"),
];
const LINE: &Known = &[(1, "type", "varint"), (2, "polyline", "length-delimited")];
const STOP_SIGN: &Known = &[
    (1, "lane", "varint or packed"),
    (2, "position", "length-delimited"),
];
const POLYGON: &Known = &[(1, "polygon", "length-delimited")];

/// Canonical `MapPoint` body: three keyed doubles.
const POINT_LEN: usize = 27;

/// Bytes of one canonically encoded `MapPoint` field (key, length, three keyed doubles):
/// used only to size point vectors.
const POINT_FIELD_BYTES: usize = 29;

/// Merges a `MapPoint` into `p`: coordinates it holds replace those in `p`.
#[inline(always)]
pub(super) fn merge_point(mut r: Reader, budget: u32, p: &mut [f64; 3]) -> WireResult<()> {
    let b = r.remaining();
    if b.len() == POINT_LEN && b[0] == 0x09 && b[9] == 0x11 && b[18] == 0x19 {
        *p = [f64_at(b, 1), f64_at(b, 10), f64_at(b, 19)];
        return Ok(());
    }
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x09 => p[0] = r.f64().map_err(|e| e.in_field("x"))?,
            0x11 => p[1] = r.f64().map_err(|e| e.in_field("y"))?,
            0x19 => p[2] = r.f64().map_err(|e| e.in_field("z"))?,
            k => r.other_field(k, at, MAP_POINT, budget)?,
        }
    }
    Ok(())
}

/// One element of a repeated `MapPoint` field, appended to `points`.
#[inline(always)]
fn push_point(
    r: &mut Reader,
    budget: u32,
    points: &mut Vec<[f64; 3]>,
    name: &'static str,
) -> WireResult<()> {
    if let Some(b) = r.peek_short(POINT_LEN as u8) {
        if b[0] == 0x09 && b[9] == 0x11 && b[18] == 0x19 {
            points.push([f64_at(b, 1), f64_at(b, 10), f64_at(b, 19)]);
            r.consume_short(POINT_LEN as u8);
            return Ok(());
        }
    }
    let n = points.len();
    let p = r.sub().map_err(|e| e.at_index(n).in_field(name))?;
    let mut v = [0.0; 3];
    merge_point(p, budget, &mut v).map_err(|e| e.at_index(n).in_field(name))?;
    points.push(v);
    Ok(())
}

/// A run of `MapPoint` fields with the one-byte key `key`, the first key already read.
#[inline(always)]
fn push_points(
    r: &mut Reader,
    key: u8,
    budget: u32,
    points: &mut Vec<[f64; 3]>,
    name: &'static str,
) -> WireResult<()> {
    loop {
        push_point(r, budget, points, name)?;
        if !r.take_key_byte(key) {
            return Ok(());
        }
    }
}

/// The `feature_data` oneof as it is being merged.
enum Data {
    None,
    Lane(Lane),
    RoadLine(i32),
    RoadEdge(i32),
    StopSign(Vec<i64>),
    Crosswalk,
    SpeedBump,
    Driveway,
}

/// A decoded `MapFeature`, before its semantic checks.
pub(super) struct FeatureParts {
    id: Option<i64>,
    data: Data,
    points: Vec<[f64; 3]>,
    /// For a stop sign: whether `position` was present (its point).
    position: Option<[f64; 3]>,
}

impl FeatureParts {
    pub(super) fn finish(self, i: usize, loc: &RecordLocation) -> Result<MapFeature> {
        let id = self
            .id
            .ok_or_else(|| invalid(loc, format!("map_features[{i}].id"), "missing"))?;
        let mut points = self.points;
        let kind = match self.data {
            Data::None => {
                return Err(invalid(
                    loc,
                    format!("map_features[{i}]"),
                    "no feature data (lane, road_line, ...)",
                ))
            }
            Data::Lane(l) => FeatureKind::Lane(l),
            Data::RoadLine(line_type) => FeatureKind::RoadLine { line_type },
            Data::RoadEdge(edge_type) => FeatureKind::RoadEdge { edge_type },
            Data::StopSign(lanes) => {
                points = self.position.into_iter().collect();
                FeatureKind::StopSign { lanes }
            }
            Data::Crosswalk => FeatureKind::Crosswalk,
            Data::SpeedBump => FeatureKind::SpeedBump,
            Data::Driveway => FeatureKind::Driveway,
        };
        Ok(MapFeature { id, kind, points })
    }
}

fn new_lane() -> Lane {
    Lane {
        lane_type: 0,
        speed_limit_mph: None,
        interpolating: false,
        entry_lanes: Some(Vec::new()),
        exit_lanes: Some(Vec::new()),
        left_neighbors: Vec::new(),
        right_neighbors: Vec::new(),
        left_boundaries: Vec::new(),
        right_boundaries: Vec::new(),
    }
}

pub(super) fn map_feature(mut r: Reader, budget: u32) -> WireResult<FeatureParts> {
    let mut f = FeatureParts {
        id: None,
        data: Data::None,
        points: Vec::new(),
        position: None,
    };
    while !r.at_end() {
        let at = r.offset();
        let key = r.key()?;
        // A variant other than the current one starts afresh; the same one merges.
        let variant = match key {
            0x08 => {
                f.id = Some(r.varint().map_err(|e| e.in_field("id"))? as i64);
                continue;
            }
            0x1a => 3,
            0x22 => 4,
            0x2a => 5,
            0x3a => 7,
            0x42 => 8,
            0x4a => 9,
            0x52 => 10,
            k => {
                r.other_field(k, at, MAP_FEATURE, budget)?;
                continue;
            }
        };
        let name = MAP_FEATURE
            .iter()
            .find(|k| k.0 == variant)
            .map_or("feature_data", |k| k.1);
        let sub = r.sub().map_err(|e| e.in_field(name))?;
        let same = matches!(
            (&f.data, variant),
            (Data::Lane(_), 3)
                | (Data::RoadLine(_), 4)
                | (Data::RoadEdge(_), 5)
                | (Data::StopSign(_), 7)
                | (Data::Crosswalk, 8)
                | (Data::SpeedBump, 9)
                | (Data::Driveway, 10)
        );
        if !same {
            f.points = if variant == 7 {
                Vec::new()
            } else {
                Vec::with_capacity(sub.remaining().len() / POINT_FIELD_BYTES)
            };
            f.position = None;
            f.data = match variant {
                3 => Data::Lane(new_lane()),
                4 => Data::RoadLine(0),
                5 => Data::RoadEdge(0),
                7 => Data::StopSign(Vec::new()),
                8 => Data::Crosswalk,
                9 => Data::SpeedBump,
                _ => Data::Driveway,
            };
        }
        let b = budget - 1;
        let points = &mut f.points;
        match &mut f.data {
            Data::Lane(l) => lane(sub, b, l, points),
            Data::RoadLine(ty) | Data::RoadEdge(ty) => line(sub, b, ty, points),
            Data::StopSign(lanes) => stop_sign(sub, b, lanes, &mut f.position),
            _ => polygon(sub, b, points),
        }
        .map_err(|e| e.in_field(name))?;
    }
    Ok(f)
}

fn lane(mut r: Reader, budget: u32, l: &mut Lane, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x42 => push_points(&mut r, 0x42, budget - 1, points, "polyline")?,
            0x09 => l.speed_limit_mph = Some(r.f64().map_err(|e| e.in_field("speed_limit_mph"))?),
            0x10 => l.lane_type = i32_of(r.varint().map_err(|e| e.in_field("type"))?),
            0x18 => l.interpolating = r.varint().map_err(|e| e.in_field("interpolating"))? != 0,
            k @ (0x48 | 0x4a | 0x50 | 0x52) => {
                let (list, name) = if k >> 3 == 9 {
                    (l.entry_lanes.get_or_insert_with(Vec::new), "entry_lanes")
                } else {
                    (l.exit_lanes.get_or_insert_with(Vec::new), "exit_lanes")
                };
                int64s(&mut r, k, list).map_err(|e| e.in_field(name))?
            }
            0x5a => l.left_neighbors.push(neighbor_field(
                &mut r,
                budget,
                l.left_neighbors.len(),
                "left_neighbors",
            )?),
            0x62 => l.right_neighbors.push(neighbor_field(
                &mut r,
                budget,
                l.right_neighbors.len(),
                "right_neighbors",
            )?),
            0x6a => l.left_boundaries.push(boundary_field(
                &mut r,
                budget,
                l.left_boundaries.len(),
                "left_boundaries",
            )?),
            0x72 => l.right_boundaries.push(boundary_field(
                &mut r,
                budget,
                l.right_boundaries.len(),
                "right_boundaries",
            )?),
            k => r.other_field(k, at, LANE, budget)?,
        }
    }
    Ok(())
}

/// A repeated int64 field, packed or not, by the wire type of its key.
fn int64s(r: &mut Reader, key: u32, out: &mut Vec<i64>) -> WireResult<()> {
    if key & 7 == 2 {
        packed_varints(r, |v| out.push(v as i64))
    } else {
        out.push(r.varint()? as i64);
        Ok(())
    }
}

fn neighbor_field(
    r: &mut Reader,
    budget: u32,
    i: usize,
    name: &'static str,
) -> WireResult<LaneNeighbor> {
    let sub = r.sub().map_err(|e| e.at_index(i).in_field(name))?;
    neighbor(sub, budget - 1).map_err(|e| e.at_index(i).in_field(name))
}

fn boundary_field(
    r: &mut Reader,
    budget: u32,
    i: usize,
    name: &'static str,
) -> WireResult<BoundarySegment> {
    let sub = r.sub().map_err(|e| e.at_index(i).in_field(name))?;
    boundary(sub, budget - 1).map_err(|e| e.at_index(i).in_field(name))
}

fn neighbor(mut r: Reader, budget: u32) -> WireResult<LaneNeighbor> {
    let mut n = LaneNeighbor {
        feature_id: 0,
        self_start_index: 0,
        self_end_index: 0,
        neighbor_start_index: 0,
        neighbor_end_index: 0,
        boundaries: Vec::new(),
    };
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => n.feature_id = r.varint().map_err(|e| e.in_field("feature_id"))? as i64,
            0x10 => {
                n.self_start_index = i32_of(r.varint().map_err(|e| e.in_field("self_start_index"))?)
            }
            0x18 => {
                n.self_end_index = i32_of(r.varint().map_err(|e| e.in_field("self_end_index"))?)
            }
            0x20 => {
                n.neighbor_start_index =
                    i32_of(r.varint().map_err(|e| e.in_field("neighbor_start_index"))?)
            }
            0x28 => {
                n.neighbor_end_index =
                    i32_of(r.varint().map_err(|e| e.in_field("neighbor_end_index"))?)
            }
            0x32 => n.boundaries.push(boundary_field(
                &mut r,
                budget,
                n.boundaries.len(),
                "boundaries",
            )?),
            k => r.other_field(k, at, NEIGHBOR, budget)?,
        }
    }
    Ok(n)
}

fn boundary(mut r: Reader, budget: u32) -> WireResult<BoundarySegment> {
    let mut b = BoundarySegment {
        lane_start_index: 0,
        lane_end_index: 0,
        boundary_feature_id: 0,
        boundary_type: 0,
    };
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x08 => {
                b.lane_start_index = i32_of(r.varint().map_err(|e| e.in_field("lane_start_index"))?)
            }
            0x10 => {
                b.lane_end_index = i32_of(r.varint().map_err(|e| e.in_field("lane_end_index"))?)
            }
            0x18 => {
                b.boundary_feature_id =
                    r.varint().map_err(|e| e.in_field("boundary_feature_id"))? as i64
            }
            0x20 => b.boundary_type = i32_of(r.varint().map_err(|e| e.in_field("boundary_type"))?),
            k => r.other_field(k, at, BOUNDARY, budget)?,
        }
    }
    Ok(b)
}

/// `RoadLine` or `RoadEdge` (same shape).
fn line(mut r: Reader, budget: u32, ty: &mut i32, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x12 => push_points(&mut r, 0x12, budget - 1, points, "polyline")?,
            0x08 => *ty = i32_of(r.varint().map_err(|e| e.in_field("type"))?),
            k => r.other_field(k, at, LINE, budget)?,
        }
    }
    Ok(())
}

fn stop_sign(
    mut r: Reader,
    budget: u32,
    lanes: &mut Vec<i64>,
    position: &mut Option<[f64; 3]>,
) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            k @ (0x08 | 0x0a) => int64s(&mut r, k, lanes).map_err(|e| e.in_field("lane"))?,
            0x12 => {
                let p = r.sub().map_err(|e| e.in_field("position"))?;
                let pos = position.get_or_insert([0.0; 3]);
                merge_point(p, budget - 1, pos).map_err(|e| e.in_field("position"))?
            }
            k => r.other_field(k, at, STOP_SIGN, budget)?,
        }
    }
    Ok(())
}

/// `Crosswalk`, `SpeedBump` or `Driveway`.
fn polygon(mut r: Reader, budget: u32, points: &mut Vec<[f64; 3]>) -> WireResult<()> {
    while !r.at_end() {
        let at = r.offset();
        match r.key()? {
            0x0a => push_points(&mut r, 0x0a, budget - 1, points, "polygon")?,
            k => r.other_field(k, at, POLYGON, budget)?,
        }
    }
    Ok(())
}
