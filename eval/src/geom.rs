//! Small 2-D geometry in f64 shared by the metric protocols: angle wrapping,
//! point-to-segment distances and projections onto polylines.

pub use sim::geometry::point_segment;
pub use sim::geometry::wrap_angle as wrap;

/// Euclidean distance between two points.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The projection of a point onto a polyline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Distance from the point to the polyline.
    pub distance: f64,
    /// Arc length from the polyline's first vertex to the projected point.
    pub arc_length: f64,
    /// Index of the segment (vertex `segment` to `segment + 1`) the projection lies on.
    pub segment: usize,
}

/// Projects `p` onto the polyline `pts` (the nearest point; ties keep the first segment).
/// A single vertex is a degenerate polyline; `None` when `pts` is empty.
pub fn project(p: [f64; 2], pts: &[[f64; 2]]) -> Option<Projection> {
    match pts.len() {
        0 => None,
        1 => Some(Projection {
            distance: dist(p, pts[0]),
            arc_length: 0.0,
            segment: 0,
        }),
        _ => {
            let mut best: Option<Projection> = None;
            let mut s0 = 0.0;
            for (k, w) in pts.windows(2).enumerate() {
                let seg_len = dist(w[0], w[1]);
                let (d, u) = point_segment(p, w[0], w[1]);
                if !best.is_some_and(|b| b.distance <= d) {
                    best = Some(Projection {
                        distance: d,
                        arc_length: s0 + u * seg_len,
                        segment: k,
                    });
                }
                s0 += seg_len;
            }
            best
        }
    }
}

/// Unit direction of segment `a`–`b`, `None` for a zero-length segment.
pub fn unit(a: [f64; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let n = d[0].hypot(d[1]);
    (n > 0.0).then(|| [d[0] / n, d[1] / n])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_range() {
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap(PI), -PI);
        assert!((wrap(-0.25) + 0.25).abs() < 1e-15);
    }

    #[test]
    fn projection_on_an_l_shape() {
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let pr = project([4.0, 1.0], &l).unwrap();
        assert!((pr.distance - 1.0).abs() < 1e-12);
        assert!((pr.arc_length - 4.0).abs() < 1e-12);
        let pr = project([12.0, 5.0], &l).unwrap();
        assert!((pr.distance - 2.0).abs() < 1e-12);
        assert!((pr.arc_length - 15.0).abs() < 1e-12);
        assert_eq!(pr.segment, 1);
        // Past the end: distance to the last vertex.
        let pr = project([10.0, 13.0], &l).unwrap();
        assert!((pr.distance - 3.0).abs() < 1e-12);
        assert!((pr.arc_length - 20.0).abs() < 1e-12);
        assert!(project([0.0, 0.0], &[]).is_none());
    }
}
