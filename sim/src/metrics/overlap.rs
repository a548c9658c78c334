//! `overlap` (Waymax `OverlapMetric`): 1 if an object's box overlaps the box of any
//! other valid object; valid is the object's own validity. The value is computed for
//! every object, invalid and padded ones included (from their −1-filled boxes).
//!
//! Overlap is the separating-axis test on the four box axes, strict: on every axis
//! `min(maxA, maxB) − max(minA, minB) > 0`, so touching is not overlap. It runs in
//! float32 in Waymax's operation order (corners in world coordinates, then projected
//! as `x·c + y·s` and `x·(−s) + y·c` on the first box's axes, in both directions),
//! so fragile touching cases come out as Waymax's do where `sin`/`cos` agree.

use super::MetricResult;
use crate::geometry::Box2;
use crate::state::Trajectory;

/// A box with its heading's cosine/sine and corners precomputed.
#[derive(Debug, Clone, Copy)]
pub struct PreparedBox {
    /// The box itself.
    pub b: Box2,
    c: f32,
    s: f32,
    corners: [[f32; 2]; 4],
    /// Own corners projected on own axes: (min, max) per axis.
    own_lo: [f32; 2],
    own_hi: [f32; 2],
    radius: f64,
}

impl PreparedBox {
    /// Precomputes the trigonometry and corners of `b`.
    #[inline]
    pub fn new(b: Box2) -> Self {
        let (s, c) = b.yaw.sin_cos();
        let mut p = Self {
            b,
            c,
            s,
            corners: b.corners_with(c, s),
            own_lo: [0.0; 2],
            own_hi: [0.0; 2],
            radius: b.radius() as f64,
        };
        (p.own_lo, p.own_hi) = p.project(&p.corners);
        p
    }

    /// Min and max of the corners' projections on this box's two axes.
    #[inline]
    fn project(&self, corners: &[[f32; 2]; 4]) -> ([f32; 2], [f32; 2]) {
        let mut lo = [f32::INFINITY; 2];
        let mut hi = [f32::NEG_INFINITY; 2];
        let ns = -self.s;
        for p in corners {
            let u = p[1].mul_add(self.s, p[0] * self.c);
            let v = p[1].mul_add(self.c, p[0] * ns);
            lo[0] = min_nan(lo[0], u);
            hi[0] = max_nan(hi[0], u);
            lo[1] = min_nan(lo[1], v);
            hi[1] = max_nan(hi[1], v);
        }
        (lo, hi)
    }

    /// The projection test of `other` onto this box's axes (Waymax `_overlap_a_over_b`).
    #[inline]
    fn overlaps_on_own_axes(&self, other: &PreparedBox) -> bool {
        let (lo_b, hi_b) = self.project(&other.corners);
        (0..2).all(|k| min_nan(self.own_hi[k], hi_b[k]) - max_nan(self.own_lo[k], lo_b[k]) > 0.0)
    }

    /// Whether the circumscribed circles are so far apart that no float32 rounding can
    /// make the separating-axis test report overlap.
    /// Whether the sweep can place the box: a finite centre and circumscribed radius.
    fn sweepable(&self) -> bool {
        self.b.x.is_finite() && self.b.y.is_finite() && self.radius.is_finite()
    }

    #[inline]
    fn certainly_apart(&self, other: &PreparedBox) -> bool {
        let dx = self.b.x as f64 - other.b.x as f64;
        let dy = self.b.y as f64 - other.b.y as f64;
        let scale = self
            .b
            .x
            .abs()
            .max(self.b.y.abs())
            .max(other.b.x.abs())
            .max(other.b.y.abs()) as f64;
        let reach = self.radius + other.radius + 1e-3 + 1e-5 * scale;
        dx * dx + dy * dy > reach * reach
    }
}

/// jax's `min` propagates NaN; so does this.
#[inline]
fn min_nan(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else {
        a.min(b)
    }
}

#[inline]
fn max_nan(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else {
        a.max(b)
    }
}

/// Waymax's `has_overlap` for two prepared boxes (symmetric).
#[inline]
pub fn has_overlap_prepared(a: &PreparedBox, b: &PreparedBox) -> bool {
    if a.certainly_apart(b) {
        return false;
    }
    a.overlaps_on_own_axes(b) && b.overlaps_on_own_axes(a)
}

/// Waymax's `has_overlap(a, b)`.
pub fn has_overlap(a: &Box2, b: &Box2) -> bool {
    has_overlap_prepared(&PreparedBox::new(*a), &PreparedBox::new(*b))
}

/// The overlap metric of every object at step `t` (value 1.0 where its box overlaps a
/// valid other's). Pairs are found by a sweep along x: boxes sorted by centre x, each
/// tested only against those whose centre lies within the widest reach any pair could
/// have (the circumscribed-circle prefilter's, with room for rounding), so a step costs about
/// N log N plus the close pairs rather than N²; a pair the sweep skips is one the all-pairs
/// test would have ruled apart, so the result is the same (a test checks it against all pairs).
pub fn overlap(traj: &Trajectory, t: usize) -> MetricResult {
    let (boxes, valid) = prepared(traj, t);
    let n = boxes.len();
    let mut hit = vec![false; n];
    let test = |i: usize, j: usize, hit: &mut [bool]| {
        let gains_i = valid[j] && !hit[i];
        let gains_j = valid[i] && !hit[j];
        if (gains_i || gains_j) && has_overlap_prepared(&boxes[i], &boxes[j]) {
            // i counts j only if j is valid, and vice versa.
            hit[i] |= valid[j];
            hit[j] |= valid[i];
        }
    };
    // Boxes with a non-finite centre or size take the all-pairs test (they never
    // overlap, but the sweep's bound is not defined for them).
    let (regular, irregular): (Vec<usize>, Vec<usize>) =
        (0..n).partition(|&o| boxes[o].sweepable());
    for &i in &irregular {
        for j in 0..n {
            if j != i {
                test(i, j, &mut hit);
            }
        }
    }
    let mut order = regular;
    order.sort_by(|&a, &b| boxes[a].b.x.total_cmp(&boxes[b].b.x));
    let (max_radius, max_coord) = order.iter().fold((0.0f64, 0.0f64), |(r, c), &o| {
        let b = &boxes[o];
        (r.max(b.radius), c.max(b.b.x.abs().max(b.b.y.abs()) as f64))
    });
    for (k, &i) in order.iter().enumerate() {
        // The largest reach of i with any box, a hair wider than certainly_apart's so
        // rounding in its squared distances cannot matter.
        let reach = (boxes[i].radius + max_radius + 1e-3 + 1e-5 * max_coord) * (1.0 + 1e-9) + 1e-9;
        let xi = boxes[i].b.x as f64;
        for &j in &order[k + 1..] {
            if boxes[j].b.x as f64 - xi > reach {
                break;
            }
            test(i, j, &mut hit);
        }
    }
    MetricResult {
        value: hit.iter().map(|&h| if h { 1.0 } else { 0.0 }).collect(),
        valid,
    }
}

/// The step's prepared boxes and validity, per object.
fn prepared(traj: &Trajectory, t: usize) -> (Vec<PreparedBox>, Vec<bool>) {
    let n = traj.num_objects;
    let boxes = (0..n)
        .map(|o| PreparedBox::new(traj.box_at(o, t)))
        .collect();
    let valid = (0..n).map(|o| traj.valid[traj.idx(o, t)]).collect();
    (boxes, valid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`overlap`] by testing every pair (Waymax's N² formulation): the reference the sweep
    /// is checked against.
    fn overlap_all_pairs(traj: &Trajectory, t: usize) -> MetricResult {
        let (boxes, valid) = prepared(traj, t);
        let n = boxes.len();
        let mut hit = vec![false; n];
        for i in 0..n {
            for j in i + 1..n {
                if has_overlap_prepared(&boxes[i], &boxes[j]) {
                    hit[i] |= valid[j];
                    hit[j] |= valid[i];
                }
            }
        }
        MetricResult {
            value: hit.iter().map(|&h| if h { 1.0 } else { 0.0 }).collect(),
            valid,
        }
    }

    fn bx(x: f32, y: f32, yaw: f32, length: f32, width: f32) -> Box2 {
        Box2 {
            x,
            y,
            yaw,
            length,
            width,
        }
    }

    #[test]
    fn touching_is_not_overlap() {
        // Axis-aligned 4×2 boxes sharing the edge x = 2.
        let a = bx(0.0, 0.0, 0.0, 4.0, 2.0);
        assert!(!has_overlap(&a, &bx(4.0, 0.0, 0.0, 4.0, 2.0)));
        assert!(has_overlap(&a, &bx(3.99, 0.0, 0.0, 4.0, 2.0)));
        // Corners touching exactly.
        assert!(!has_overlap(&a, &bx(4.0, 2.0, 0.0, 4.0, 2.0)));
    }

    #[test]
    fn nested_and_rotated() {
        let big = bx(0.0, 0.0, 0.3, 10.0, 6.0);
        let small = bx(0.5, -0.2, 1.2, 1.0, 0.5);
        assert!(has_overlap(&big, &small));
        assert!(has_overlap(&small, &big));
        // A diamond whose tip stops 1 cm short of the face x = 2.
        let tip = 2.0f32.sqrt();
        let diamond = bx(2.0 + tip + 0.01, 0.0, std::f32::consts::FRAC_PI_4, 2.0, 2.0);
        let a = bx(0.0, 0.0, 0.0, 4.0, 2.0);
        assert!(!has_overlap(&a, &diamond));
        let diamond_in = bx(2.0 + tip - 0.01, 0.0, std::f32::consts::FRAC_PI_4, 2.0, 2.0);
        assert!(has_overlap(&a, &diamond_in));
        // Axis-aligned bounding boxes overlap but the rotated boxes do not: SAT on the
        // rotated box's axes separates them.
        let r = bx(3.0, 3.0, std::f32::consts::FRAC_PI_4, 4.0, 0.2);
        assert!(!has_overlap(&bx(0.0, 0.0, 0.0, 2.0, 2.0), &r));
    }

    #[test]
    fn metric_ignores_invalid_others_but_scores_invalid_self() {
        let mut tr = Trajectory::filled_invalid(3, 1);
        for (o, x) in [(0usize, 0.0f32), (1, 1.0), (2, 0.5)] {
            let i = tr.idx(o, 0);
            tr.x[i] = x;
            tr.y[i] = 0.0;
            tr.yaw[i] = 0.0;
            tr.length[i] = 2.0;
            tr.width[i] = 1.0;
            tr.valid[i] = o != 2;
        }
        let r = overlap(&tr, 0);
        // 0 and 1 overlap; 2 (invalid) overlaps both but counts for neither, and itself
        // scores 1 from the valid ones.
        assert_eq!(r.value, vec![1.0, 1.0, 1.0]);
        assert_eq!(r.valid, vec![true, true, false]);
        let i = tr.idx(1, 0);
        tr.valid[i] = false;
        let r = overlap(&tr, 0);
        assert_eq!(r.value, vec![0.0, 1.0, 1.0]);
    }

    #[test]
    fn the_sweep_finds_exactly_the_pairs_of_the_all_pairs_test() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..300 {
            let n = rng.gen_range(1..160);
            let mut tr = Trajectory::filled_invalid(n, 1);
            // Crowded, spread and far-from-origin scenes; boxes of cars to buses.
            let spread = [5.0f32, 60.0, 400.0][case % 3];
            let origin = if case % 5 == 0 { 4.0e5 } else { 0.0 };
            for o in 0..n {
                let i = tr.idx(o, 0);
                if rng.gen_bool(0.1) {
                    continue; // padding: the −1 box, invalid
                }
                tr.x[i] = origin + rng.gen_range(-spread..spread);
                tr.y[i] = origin + rng.gen_range(-spread..spread) * 0.2;
                tr.yaw[i] = rng.gen_range(-3.2..3.2);
                tr.length[i] = rng.gen_range(0.5..18.0);
                tr.width[i] = rng.gen_range(0.5..3.0);
                tr.valid[i] = rng.gen_bool(0.9);
                if rng.gen_bool(0.02) {
                    tr.x[i] = f32::NAN;
                }
                if rng.gen_bool(0.02) {
                    tr.length[i] = f32::INFINITY;
                }
            }
            // Touching pairs: a copy of a box shifted by exactly its length.
            if n >= 2 && tr.valid[tr.idx(0, 0)] {
                let (a, b) = (tr.idx(0, 0), tr.idx(1, 0));
                tr.y[b] = tr.y[a];
                tr.yaw[b] = 0.0;
                tr.yaw[a] = 0.0;
                tr.width[b] = tr.width[a];
                tr.length[b] = tr.length[a];
                tr.x[b] = tr.x[a] + tr.length[a];
            }
            assert_eq!(overlap(&tr, 0), overlap_all_pairs(&tr, 0), "case {case}");
        }
    }
}
