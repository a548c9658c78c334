//! Planar distances from a point to map polylines (lanes, road lines, road edges), brute force
//! over segments: the realism statistics run on a few hundred scenarios, where an index
//! would cost more to build than it saves.

/// Distance from (px, py) to the segment a–b, and the segment's direction (rad).
fn segment_distance(px: f64, py: f64, a: &[f64; 3], b: &[f64; 3]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        (((px - a[0]) * dx + (py - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a[0] + u * dx, a[1] + u * dy);
    ((px - qx).hypot(py - qy), dy.atan2(dx))
}

/// Distance from (px, py) to the polyline `points` (a single point counts as a polyline);
/// `None` for an empty polyline.
pub fn distance(px: f64, py: f64, points: &[[f64; 3]]) -> Option<f64> {
    match points {
        [] => None,
        [p] => Some((px - p[0]).hypot(py - p[1])),
        _ => points
            .windows(2)
            .map(|w| segment_distance(px, py, &w[0], &w[1]).0)
            .reduce(f64::min),
    }
}

/// Distance from (px, py) to the nearest segment of `points` whose direction lies within
/// `max_angle` (rad) of `heading`; `None` when no segment is that well aligned.
pub fn aligned_distance(
    px: f64,
    py: f64,
    heading: f64,
    max_angle: f64,
    points: &[[f64; 3]],
) -> Option<f64> {
    points
        .windows(2)
        .filter_map(|w| {
            let (d, dir) = segment_distance(px, py, &w[0], &w[1]);
            (crate::geom::wrap(dir - heading).abs() <= max_angle).then_some(d)
        })
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]];

    #[test]
    fn distance_to_the_nearest_segment() {
        assert_eq!(distance(5.0, 2.0, &LINE), Some(2.0));
        assert_eq!(distance(13.0, 5.0, &LINE), Some(3.0));
        assert_eq!(distance(-3.0, -4.0, &LINE), Some(5.0));
        assert_eq!(distance(1.0, 1.0, &[]), None);
        assert_eq!(distance(3.0, 4.0, &[[0.0, 0.0, 0.0]]), Some(5.0));
    }

    #[test]
    fn aligned_distance_ignores_segments_facing_elsewhere() {
        // Heading east: only the first segment qualifies.
        assert_eq!(aligned_distance(9.0, 5.0, 0.0, 0.5, &LINE), Some(5.0));
        // Heading north: the second segment.
        let north = std::f64::consts::FRAC_PI_2;
        assert_eq!(aligned_distance(9.0, 5.0, north, 0.5, &LINE), Some(1.0));
        // Heading west: none.
        assert_eq!(aligned_distance(9.0, 5.0, 3.0, 0.5, &LINE), None);
    }
}
