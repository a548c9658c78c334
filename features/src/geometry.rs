//! Planar geometry: the ego frame, polyline resampling and nearest-point queries.

pub use sim::geometry::wrap_angle as wrap;

/// The SDC-centred frame at one step: x forward along the SDC heading, y to its left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoFrame {
    /// Origin x in world coordinates (m).
    pub x: f64,
    /// Origin y in world coordinates (m).
    pub y: f64,
    /// Heading of the frame's x axis in the world (rad).
    pub yaw: f64,
    cos: f64,
    sin: f64,
}

impl EgoFrame {
    /// The frame of a pose (x, y, yaw).
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self {
            x,
            y,
            yaw,
            cos: yaw.cos(),
            sin: yaw.sin(),
        }
    }
    /// A world point in the frame: subtract the origin, rotate by −yaw.
    #[inline]
    pub fn point(&self, px: f64, py: f64) -> [f64; 2] {
        let (dx, dy) = (px - self.x, py - self.y);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        ]
    }
    /// A world vector (velocity) in the frame: rotate by −yaw.
    #[inline]
    pub fn vector(&self, vx: f64, vy: f64) -> [f64; 2] {
        [
            self.cos * vx + self.sin * vy,
            -self.sin * vx + self.cos * vy,
        ]
    }
    /// A world heading in the frame, wrapped to [−π, π).
    #[inline]
    pub fn heading(&self, h: f64) -> f64 {
        wrap(h - self.yaw)
    }
}

/// Resamples a polyline to `N` points equally spaced in arc length, both ends included.
/// A single-point (or zero-length) polyline gives `N` copies of its first point.
pub fn resample<const N: usize>(points: &[[f64; 2]]) -> [[f64; 2]; N] {
    let mut out = [[0.0; 2]; N];
    let Some(first) = points.first() else {
        return out;
    };
    let mut cum = Vec::with_capacity(points.len());
    cum.push(0.0);
    for w in points.windows(2) {
        let prev = *cum.last().unwrap_or(&0.0);
        cum.push(prev + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = *cum.last().unwrap_or(&0.0);
    if total <= 0.0 || N < 2 {
        return [*first; N];
    }
    let mut seg = 0;
    for (k, o) in out.iter_mut().enumerate() {
        let s = total * k as f64 / (N - 1) as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let len = cum[seg + 1] - cum[seg];
        let u = if len > 0.0 {
            ((s - cum[seg]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (points[seg], points[seg + 1]);
        *o = [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])];
    }
    out
}

/// Axis-aligned bounding box, for pruning nearest-polyline searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower-left corner `[x, y]` (m).
    pub min: [f64; 2],
    /// Upper-right corner `[x, y]` (m).
    pub max: [f64; 2],
}

impl Aabb {
    /// The box of a non-empty point set.
    pub fn of(points: &[[f64; 2]]) -> Self {
        let mut b = Self {
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        };
        for p in points {
            b.min = [b.min[0].min(p[0]), b.min[1].min(p[1])];
            b.max = [b.max[0].max(p[0]), b.max[1].max(p[1])];
        }
        b
    }
    /// Squared distance from a point to the box (0 inside); a lower bound for any point in it.
    #[inline]
    pub fn dist2(&self, p: [f64; 2]) -> f64 {
        let dx = (self.min[0] - p[0]).max(p[0] - self.max[0]).max(0.0);
        let dy = (self.min[1] - p[1]).max(p[1] - self.max[1]).max(0.0);
        dx * dx + dy * dy
    }
}

/// Squared distance from `p` to the nearest vertex of `points`.
pub fn nearest_vertex_dist2(points: &[[f64; 2]], p: [f64; 2]) -> f64 {
    points
        .iter()
        .map(|q| (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Squared distance from `p` to the segment `a`–`b`.
#[inline]
pub fn segment_dist2(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = ux * ux + uy * uy;
    let u = if len2 > 0.0 {
        (((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a[0] + u * ux - p[0], a[1] + u * uy - p[1]);
    qx * qx + qy * qy
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn ego_frame_rotates_by_minus_yaw() {
        // SDC at (10, 5) heading north: a point 3 m north is 3 m ahead, one 2 m east is 2 m to the right.
        let f = EgoFrame::new(10.0, 5.0, PI / 2.0);
        let a = f.point(10.0, 8.0);
        let b = f.point(12.0, 5.0);
        assert!((a[0] - 3.0).abs() < 1e-12 && a[1].abs() < 1e-12);
        assert!(b[0].abs() < 1e-12 && (b[1] + 2.0).abs() < 1e-12);
        let v = f.vector(0.0, 4.0);
        assert!((v[0] - 4.0).abs() < 1e-12 && v[1].abs() < 1e-12);
        assert!((f.heading(-PI / 2.0) - (-PI)).abs() < 1e-12);
    }

    #[test]
    fn wrap_maps_to_half_open_interval() {
        assert_eq!(wrap(PI), -PI);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap(0.25), 0.25);
    }

    #[test]
    fn resample_is_equal_arc_length() {
        // An L: 0→(4,0)→(4,5), total length 9: 10 points every 1 m.
        let pts = [[0.0, 0.0], [4.0, 0.0], [4.0, 5.0]];
        let r = resample::<10>(&pts);
        for (k, p) in r.iter().enumerate() {
            let s = k as f64;
            let want = if s <= 4.0 { [s, 0.0] } else { [4.0, s - 4.0] };
            assert!(
                (p[0] - want[0]).abs() < 1e-12 && (p[1] - want[1]).abs() < 1e-12,
                "{k}: {p:?}"
            );
        }
        assert_eq!(resample::<3>(&[[1.0, 2.0]]), [[1.0, 2.0]; 3]);
    }

    #[test]
    fn segment_distance() {
        assert!((segment_dist2([0.0, 0.0], [10.0, 0.0], [5.0, 3.0]) - 9.0).abs() < 1e-12);
        assert!((segment_dist2([0.0, 0.0], [10.0, 0.0], [13.0, 4.0]) - 25.0).abs() < 1e-12);
        let b = Aabb::of(&[[0.0, 0.0], [2.0, 1.0]]);
        assert_eq!(b.dist2([1.0, 0.5]), 0.0);
        assert!((b.dist2([5.0, 5.0]) - 25.0).abs() < 1e-12);
    }
}
