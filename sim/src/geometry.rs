//! Float32 geometry shared by the dynamics and the metrics: Waymax's yaw wrap and
//! box corners, written in the operation order Waymax uses so results agree bit for bit
//! wherever the transcendental functions do.

/// `f32(π)` = 3.1415927, the constant Waymax's float32 wrap adds and subtracts.
pub const PI_F32: f32 = std::f32::consts::PI;
/// `f32(2π)` = 6.2831855.
pub const TWO_PI_F32: f32 = 2.0 * std::f32::consts::PI;

/// Waymax's `wrap_yaws` in float32: `fmodfloor(h + f32(π), f32(2π)) − f32(π)`.
///
/// The floor-mod takes the sign of the divisor: the truncated remainder (exact) is
/// shifted by `+2π` when it is non-zero and negative, as jax's `%` does. Values already
/// in range can move by an ulp or two; `wrap_yaw(-1.0) == -1.0` exactly.
#[inline]
pub fn wrap_yaw(h: f32) -> f32 {
    let shifted = h + PI_F32;
    let mut r = shifted % TWO_PI_F32;
    if r != 0.0 && r < 0.0 {
        r += TWO_PI_F32;
    }
    r - PI_F32
}

/// Wraps a float64 angle to [−π, π): the one wrap the float64 code of every crate uses
/// (rounding can bring `(a + π) mod 2π − π` to π itself, which maps to −π).
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w >= PI {
        -PI
    } else {
        w
    }
}

/// Absolute angular difference in [0, π], for comparing headings across the ±π seam.
#[inline]
pub fn angle_diff_abs(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// The closest point of segment `a`–`b` to `p`, float64: its Euclidean distance and its
/// fraction along the segment in [0, 1] (0 on a zero-length segment). The one
/// point-to-segment distance of the workspace: the scores' lane and road-edge distances
/// and the study metrics' route projections.
#[inline]
pub fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (px, py) = (p[0] - a[0], p[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (px - u * dx, py - u * dy);
    ((ex * ex + ey * ey).sqrt(), u)
}

/// A 5-DoF box (centre, heading, length along the heading, width across it), float32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Box2 {
    /// Centre x, metres.
    pub x: f32,
    /// Centre y, metres.
    pub y: f32,
    /// Heading, radians.
    pub yaw: f32,
    /// Length along the heading, metres.
    pub length: f32,
    /// Width across the heading, metres.
    pub width: f32,
}

impl Box2 {
    /// Corners counter-clockwise from front-right: front-right, front-left, rear-left,
    /// rear-right (Waymax's `corners_from_bbox`, same operation order).
    #[inline]
    pub fn corners(&self) -> [[f32; 2]; 4] {
        let (s, c) = self.yaw.sin_cos();
        self.corners_with(c, s)
    }

    /// [`Box2::corners`] with the heading's cosine and sine already computed.
    #[inline]
    pub fn corners_with(&self, c: f32, s: f32) -> [[f32; 2]; 4] {
        let hl = self.length / 2.0;
        let hw = self.width / 2.0;
        let lc = hl * c;
        let ls = hl * s;
        let wc = hw * c;
        let ws = hw * s;
        [
            [lc + ws + self.x, ls - wc + self.y],
            [lc - ws + self.x, ls + wc + self.y],
            [-lc - ws + self.x, -ls + wc + self.y],
            [-lc + ws + self.x, -ls - wc + self.y],
        ]
    }

    /// Radius of the circumscribed circle (absolute sizes, so padded −1 boxes work too).
    #[inline]
    pub fn radius(&self) -> f32 {
        0.5 * (self.length * self.length + self.width * self.width).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_segment_hand_cases() {
        let (a, b) = ([0.0, 0.0], [10.0, 0.0]);
        assert_eq!(point_segment([5.0, 3.0], a, b), (3.0, 0.5));
        assert_eq!(point_segment([-3.0, 4.0], a, b), (5.0, 0.0));
        assert_eq!(point_segment([13.0, -4.0], a, b), (5.0, 1.0));
        assert_eq!(
            point_segment([4.0, 5.0], [1.0, 1.0], [1.0, 1.0]),
            (5.0, 0.0)
        );
    }

    /// Emulates the wrap in float64 for values where f32 rounding of h+π is exact-free.
    #[test]
    fn wrap_matches_hand_values() {
        assert_eq!(wrap_yaw(-1.0), -1.0);
        assert_eq!(wrap_yaw(0.0), 0.0);
        // π itself wraps to −π (the interval is [−π, π)).
        assert_eq!(wrap_yaw(PI_F32), -PI_F32);
        // 10.19 rad is 10.19 − 4π ≈ 0.71363 rad.
        let w = wrap_yaw(10.19);
        assert!(
            (w as f64 - (10.19f64 - 4.0 * std::f64::consts::PI)).abs() < 2e-6,
            "{w}"
        );
        let w = wrap_yaw(-4.70);
        assert!(
            (w as f64 - (-4.70f64 + 2.0 * std::f64::consts::PI)).abs() < 2e-6,
            "{w}"
        );
        for i in -1000..1000 {
            let h = i as f32 * 0.013;
            let w = wrap_yaw(h);
            assert!((-PI_F32..PI_F32).contains(&w) || w == PI_F32, "{h} -> {w}");
        }
    }

    #[test]
    fn the_float64_wrap_maps_to_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(-PI), -PI);
        assert_eq!(wrap_angle(0.25), 0.25);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        // Just below π the unguarded form rounds to π itself.
        let below = f64::from_bits(PI.to_bits() - 1);
        assert!(
            (-PI..PI).contains(&wrap_angle(below)),
            "{}",
            wrap_angle(below)
        );
        for i in -3000..3000 {
            let w = wrap_angle(i as f64 * 0.0137);
            assert!((-PI..PI).contains(&w), "{i}: {w}");
        }
    }

    #[test]
    fn corners_axis_aligned() {
        let b = Box2 {
            x: 1.0,
            y: 2.0,
            yaw: 0.0,
            length: 4.0,
            width: 2.0,
        };
        assert_eq!(
            b.corners(),
            [[3.0, 1.0], [3.0, 3.0], [-1.0, 3.0], [-1.0, 1.0]]
        );
    }

    #[test]
    fn angle_diff_wraps() {
        assert!((angle_diff_abs(3.1, -3.1) - (std::f64::consts::TAU - 6.2)).abs() < 1e-12);
        assert!(angle_diff_abs(0.5, 0.25) - 0.25 < 1e-15);
    }
}
