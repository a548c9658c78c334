//! `offroad` (Waymax `OffroadMetric` / `is_offroad`): 1 if any corner of the object's
//! box lies to the right of its nearest road edge.
//!
//! For each corner (at the object's centre z) the nearest valid type-15/16 sample n
//! minimises dx² + dy² + (2dz)² ([`crate::spatial`]). With p = max(n − 1, 0),
//! r = corner − xy_n and cross(r, d) = r_x·d_y − r_y·d_x: c = cross(r, dir_n), replaced
//! by cross(r, dir_p) when p has the same id and a smaller value. The corner is
//! off-road iff c > 0. Quirks kept from Waymax: valid is always true (invalid and padded
//! objects are scored from their −1 box); a map without candidates uses point 0
//! whatever its type; a polyline's last sample has dir 0 and so gives sign 0 unless
//! its prior sample decides.

use super::MetricResult;
use crate::geometry::Box2;
use crate::spatial::NearestEdgeIndex;
use crate::state::{RoadgraphPoints, Trajectory};

/// The signed distance of one query point to its nearest road-edge sample: the xy
/// distance to that sample times the sign of the (prior-corrected) cross product
/// (Waymax `compute_signed_distance_to_nearest_road_edge_point`).
pub fn signed_distance_to_nearest_edge(
    q: [f32; 3],
    rg: &RoadgraphPoints,
    index: &NearestEdgeIndex,
) -> f32 {
    signed_distance_with_hint(q, rg, index, None).0
}

/// [`signed_distance_to_nearest_edge`] seeded with a search hint; also returns the
/// nearest sample's index (to seed the next corner).
fn signed_distance_with_hint(
    q: [f32; 3],
    rg: &RoadgraphPoints,
    index: &NearestEdgeIndex,
    hint: Option<usize>,
) -> (f32, usize) {
    if rg.is_empty() {
        return (0.0, 0);
    }
    let n = index.nearest_with_hint(q, hint);
    let p = n.saturating_sub(1);
    let rx = q[0] - rg.x[n];
    let ry = q[1] - rg.y[n];
    let cross_n = rx * rg.dir_y[n] - ry * rg.dir_x[n];
    let cross_p = rx * rg.dir_y[p] - ry * rg.dir_x[p];
    let c = if rg.id[n] == rg.id[p] && cross_p < cross_n {
        cross_p
    } else {
        cross_n
    };
    let dx = rg.x[n] - q[0];
    let dy = rg.y[n] - q[1];
    let dist = (dx * dx + dy * dy).sqrt();
    (dist * sign(c), n)
}

/// jnp.sign: −1, 0 or 1 (NaN stays NaN).
#[inline]
fn sign(v: f32) -> f32 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        v
    }
}

/// Signed distances of a box's four corners (front-right, front-left, rear-left, rear-right).
pub fn corner_signed_distances(
    b: &Box2,
    z: f32,
    rg: &RoadgraphPoints,
    index: &NearestEdgeIndex,
) -> [f32; 4] {
    let mut hint = None;
    b.corners().map(|c| {
        let (d, n) = signed_distance_with_hint([c[0], c[1], z], rg, index, hint);
        hint = Some(n);
        d
    })
}

/// Whether a box at height `z` is off-road.
pub fn is_offroad(b: &Box2, z: f32, rg: &RoadgraphPoints, index: &NearestEdgeIndex) -> bool {
    corner_signed_distances(b, z, rg, index)
        .iter()
        .any(|&d| d > 0.0)
}

/// The offroad metric of every object at step `t` (valid always true).
pub fn offroad(
    traj: &Trajectory,
    t: usize,
    rg: &RoadgraphPoints,
    index: &NearestEdgeIndex,
) -> MetricResult {
    let n = traj.num_objects;
    let value = (0..n)
        .map(|o| {
            let z = traj.z[traj.idx(o, t)];
            if is_offroad(&traj.box_at(o, t), z, rg, index) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    MetricResult {
        value,
        valid: vec![true; n],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Polylines given as (id, type, points); dir is the 3-D unit vector to the next
    /// point, 0 at each polyline's last point.
    fn map(polylines: &[(i64, i32, Vec<[f32; 3]>)]) -> RoadgraphPoints {
        let mut rg = RoadgraphPoints::default();
        for (id, kind, pts) in polylines {
            for (k, p) in pts.iter().enumerate() {
                let d = if k + 1 < pts.len() {
                    let q = pts[k + 1];
                    let v = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    [v[0] / l, v[1] / l, v[2] / l]
                } else {
                    [0.0; 3]
                };
                rg.x.push(p[0]);
                rg.y.push(p[1]);
                rg.z.push(p[2]);
                rg.dir_x.push(d[0]);
                rg.dir_y.push(d[1]);
                rg.dir_z.push(d[2]);
                rg.kind.push(*kind);
                rg.id.push(*id);
                rg.valid.push(true);
            }
        }
        rg
    }

    fn line(x0: f32, x1: f32, y: f32, z: f32, step: f32) -> Vec<[f32; 3]> {
        let n = ((x1 - x0) / step).abs().round() as usize;
        let s = if x1 >= x0 { step } else { -step };
        (0..=n).map(|k| [x0 + s * k as f32, y, z]).collect()
    }

    fn car(x: f32, y: f32, yaw: f32) -> Box2 {
        Box2 {
            x,
            y,
            yaw,
            length: 4.0,
            width: 2.0,
        }
    }

    fn off(rg: &RoadgraphPoints, b: Box2, z: f32) -> bool {
        is_offroad(&b, z, rg, &NearestEdgeIndex::build(rg))
    }

    #[test]
    fn left_of_edge_is_road() {
        let rg = map(&[(1, 15, line(-20.0, 20.0, 0.0, 0.0, 1.0))]);
        assert!(!off(&rg, car(0.0, 3.0, 0.0), 0.0));
        assert!(off(&rg, car(0.0, -3.0, 0.0), 0.0));
        // Straddling the edge: the right-hand corners are off-road.
        assert!(off(&rg, car(0.0, 0.5, 0.0), 0.0));
        // A corner exactly on the edge has sign 0: not off-road.
        assert!(!off(&rg, car(0.0, 1.0, 0.0), 0.0));
    }

    #[test]
    fn median_counts_and_other_types_are_ignored() {
        // A lane (type 2) right next to the car must not be used; the median is.
        let rg = map(&[
            (1, 2, line(20.0, -20.0, 1.5, 0.0, 1.0)),
            (2, 16, line(-20.0, 20.0, -5.0, 0.0, 1.0)),
        ]);
        assert!(!off(&rg, car(0.0, 0.0, 0.3), 0.0));
        assert!(off(&rg, car(0.0, -8.0, 0.0), 0.0));
    }

    #[test]
    fn polyline_vertex_uses_prior_segment() {
        // Right turn at (10, 0): (-15,0) → (10,0) → (10,-15); road is left of travel.
        let mut pts = line(-15.0, 10.0, 0.0, 0.0, 1.0);
        pts.extend((1..=15).map(|k| [10.0, -(k as f32), 0.0]));
        let rg = map(&[(1, 15, pts)]);
        // Travel turns from +x to −y, so the road (left) is y > 0 or x > 10 and the
        // pocket x < 10, y < 0 is off-road.
        assert!(off(&rg, car(4.0, -6.0, 0.0), 0.0));
        assert!(!off(&rg, car(0.0, 4.0, 0.0), 0.0));
        assert!(!off(&rg, car(14.0, -5.0, 0.0), 0.0));
        // Just inside the pocket near the vertex both segments agree.
        let b = Box2 {
            x: 9.0,
            y: -1.0,
            yaw: 0.0,
            length: 1.0,
            width: 1.0,
        };
        assert!(off(&rg, b, 0.0));
    }

    #[test]
    fn overpass_separated_by_z() {
        // z = 0 edge along +x (road y > 0), z = 8 edge along −x (road y < 0).
        let rg = map(&[
            (1, 15, line(-20.0, 20.0, 0.0, 0.0, 1.0)),
            (2, 15, line(20.0, -20.0, 0.0, 8.0, 1.0)),
        ]);
        assert!(!off(&rg, car(0.0, 3.0, 0.0), 0.0));
        assert!(off(&rg, car(0.0, 3.0, 0.0), 8.0));
        assert!(!off(&rg, car(0.0, -3.0, 0.0), 8.0));
    }

    #[test]
    fn last_point_dir_zero_gives_sign_zero() {
        // Edge along +x from −20 to 0; a car below and beyond the end. Its nearest
        // sample is the last point (dir 0) and the prior's cross product is not smaller.
        let rg = map(&[(1, 15, line(-20.0, 0.0, 0.0, 0.0, 1.0))]);
        assert!(!off(&rg, car(6.0, -6.0, 0.0), 0.0));
        // Below the start (nearest is point 0, dir +x): off-road.
        assert!(off(&rg, car(-26.0, -6.0, 0.0), 0.0));
    }

    #[test]
    fn no_road_edges_use_point_zero() {
        // Only a lane along +x: point 0 decides, so right of the lane is "off-road".
        let rg = map(&[(1, 2, line(-20.0, 20.0, 0.0, 0.0, 1.0))]);
        assert!(off(&rg, car(0.0, -5.0, 0.0), 0.0));
        assert!(!off(&rg, car(0.0, 5.0, 0.0), 0.0));
    }
}
