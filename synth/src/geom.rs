//! Analytic plane curves made of straight and circular pieces: exact position, heading and
//! curvature at any arc length, lateral offsets, reversal, projection and 0.5 m sampling.

use std::f64::consts::PI;

/// A planar pose: position and heading (radians, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub h: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, h: f64) -> Self {
        Self { x, y, h }
    }
    /// Unit tangent.
    pub fn dir(&self) -> (f64, f64) {
        (self.h.cos(), self.h.sin())
    }
    /// The point `along` ahead and `lat` to the left.
    pub fn offset(&self, along: f64, lat: f64) -> (f64, f64) {
        let (c, s) = self.dir();
        (self.x + along * c - lat * s, self.y + along * s + lat * c)
    }
}

/// One curve piece: a straight segment or a circular arc of signed curvature (left positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prim {
    Line { len: f64 },
    Arc { len: f64, k: f64 },
}

impl Prim {
    pub fn len(&self) -> f64 {
        match *self {
            Prim::Line { len } | Prim::Arc { len, .. } => len,
        }
    }
    pub fn curvature(&self) -> f64 {
        match *self {
            Prim::Line { .. } => 0.0,
            Prim::Arc { k, .. } => k,
        }
    }
    /// Pose after travelling `u` from `p` along this piece.
    fn advance(&self, p: &Pose, u: f64) -> Pose {
        let k = self.curvature();
        if k.abs() < 1e-12 {
            let (c, s) = p.dir();
            Pose::new(p.x + u * c, p.y + u * s, p.h)
        } else {
            let h1 = p.h + k * u;
            Pose::new(
                p.x + (h1.sin() - p.h.sin()) / k,
                p.y - (h1.cos() - p.h.cos()) / k,
                h1,
            )
        }
    }
}

/// A G1-continuous curve: a start pose and a chain of pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    prims: Vec<Prim>,
    /// Start pose of each piece (and the end pose as the last entry).
    poses: Vec<Pose>,
    /// Arc length at the start of each piece (and the total as the last entry).
    cum: Vec<f64>,
}

impl Path {
    /// Builds a path; pieces of non-positive length are dropped.
    pub fn new(start: Pose, prims: Vec<Prim>) -> Self {
        let prims: Vec<Prim> = prims.into_iter().filter(|p| p.len() > 1e-9).collect();
        let mut poses = vec![start];
        let mut cum = vec![0.0];
        for p in &prims {
            let last = poses[poses.len() - 1];
            poses.push(p.advance(&last, p.len()));
            cum.push(cum[cum.len() - 1] + p.len());
        }
        Self { prims, poses, cum }
    }
    /// A straight segment between two points.
    pub fn segment(a: (f64, f64), b: (f64, f64)) -> Self {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        Self::new(
            Pose::new(a.0, a.1, dy.atan2(dx)),
            vec![Prim::Line { len: dx.hypot(dy) }],
        )
    }
    pub fn length(&self) -> f64 {
        self.cum[self.cum.len() - 1]
    }
    pub fn start(&self) -> Pose {
        self.poses[0]
    }
    pub fn end(&self) -> Pose {
        self.poses[self.poses.len() - 1]
    }
    pub fn prims(&self) -> &[Prim] {
        &self.prims
    }
    /// Each piece with the arc length at which it starts.
    pub fn pieces(&self) -> impl Iterator<Item = (f64, &Prim)> {
        self.cum.iter().copied().zip(self.prims.iter())
    }

    fn piece_at(&self, s: f64) -> usize {
        if self.prims.is_empty() {
            return 0;
        }
        let i = self.cum.partition_point(|c| *c <= s);
        i.saturating_sub(1).min(self.prims.len() - 1)
    }

    /// Pose and curvature at arc length `s`; outside [0, length] the end tangents are extended.
    pub fn eval(&self, s: f64) -> (Pose, f64) {
        if self.prims.is_empty() {
            return (self.poses[0], 0.0);
        }
        if s <= 0.0 {
            let p = self.poses[0];
            let (x, y) = p.offset(s, 0.0);
            return (Pose::new(x, y, p.h), 0.0);
        }
        if s >= self.length() {
            let p = self.end();
            let (x, y) = p.offset(s - self.length(), 0.0);
            return (Pose::new(x, y, p.h), 0.0);
        }
        let i = self.piece_at(s);
        let prim = self.prims[i];
        (
            prim.advance(&self.poses[i], s - self.cum[i]),
            prim.curvature(),
        )
    }

    /// The path shifted `d` to the left (an offset of an arc is a concentric arc).
    pub fn offset(&self, d: f64) -> Path {
        let p0 = self.poses[0];
        let (x, y) = p0.offset(0.0, d);
        let prims = self
            .prims
            .iter()
            .map(|p| match *p {
                Prim::Line { len } => Prim::Line { len },
                Prim::Arc { len, k } => {
                    let f = (1.0 - k * d).max(1e-6);
                    Prim::Arc {
                        len: len * f,
                        k: k / f,
                    }
                }
            })
            .collect();
        Path::new(Pose::new(x, y, p0.h), prims)
    }

    /// The same curve traversed the other way.
    pub fn reversed(&self) -> Path {
        let e = self.end();
        let prims = self
            .prims
            .iter()
            .rev()
            .map(|p| match *p {
                Prim::Line { len } => Prim::Line { len },
                Prim::Arc { len, k } => Prim::Arc { len, k: -k },
            })
            .collect();
        Path::new(Pose::new(e.x, e.y, e.h + PI), prims)
    }

    /// Nearest point: (arc length, signed lateral offset, left positive), clamped to the path.
    pub fn project(&self, x: f64, y: f64) -> (f64, f64) {
        let mut best = (0.0, 0.0, f64::INFINITY);
        for (i, prim) in self.prims.iter().enumerate() {
            let p = self.poses[i];
            let k = prim.curvature();
            let u = if k.abs() < 1e-12 {
                let (c, s) = p.dir();
                ((x - p.x) * c + (y - p.y) * s).clamp(0.0, prim.len())
            } else {
                let (cx, cy) = (p.x - p.h.sin() / k, p.y + p.h.cos() / k);
                let a0 = (p.y - cy).atan2(p.x - cx);
                let a1 = (y - cy).atan2(x - cx);
                let mut da = a1 - a0;
                // Travel direction: counter-clockwise for k > 0.
                if k < 0.0 {
                    da = -da;
                }
                da = da.rem_euclid(2.0 * PI);
                // Points behind the start map to the start rather than wrapping to the far end.
                if da > PI + 0.5 * prim.len() * k.abs() {
                    da -= 2.0 * PI;
                }
                (da / k.abs()).clamp(0.0, prim.len())
            };
            let q = prim.advance(&p, u);
            let (dx, dy) = (x - q.x, y - q.y);
            let d2 = dx * dx + dy * dy;
            if d2 < best.2 {
                let (c, s) = q.dir();
                best = (self.cum[i] + u, c * dy - s * dx, d2);
            }
        }
        (best.0, best.1)
    }

    /// Points spaced at most `spacing` apart, equally, including both ends (z = 0).
    pub fn sample(&self, spacing: f64) -> Vec<[f64; 3]> {
        let n = (self.length() / spacing).ceil().max(1.0) as usize;
        (0..=n)
            .map(|i| {
                let (p, _) = self.eval(self.length() * i as f64 / n as f64);
                [p.x, p.y, 0.0]
            })
            .collect()
    }
}

pub use sim::geometry::wrap_angle as wrap;

/// Quintic smoothstep on [0, 1] and its derivative (zero slope and curvature at both ends).
pub fn smoothstep(x: f64) -> (f64, f64) {
    let x = x.clamp(0.0, 1.0);
    let x2 = x * x;
    (
        x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
        30.0 * x2 * (1.0 - 2.0 * x + x2),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() < tol
    }

    #[test]
    fn quarter_circle_ends_where_geometry_says() {
        // Radius 10 left turn from the origin heading +x ends at (10, 10) heading +y.
        let p = Path::new(
            Pose::new(0.0, 0.0, 0.0),
            vec![Prim::Arc {
                len: 10.0 * PI / 2.0,
                k: 0.1,
            }],
        );
        let e = p.end();
        assert!(close(e.x, 10.0, 1e-9) && close(e.y, 10.0, 1e-9));
        assert!(close(e.h, PI / 2.0, 1e-12));
    }

    #[test]
    fn offset_of_arc_is_concentric() {
        let p = Path::new(
            Pose::new(0.0, 0.0, 0.0),
            vec![
                Prim::Line { len: 5.0 },
                Prim::Arc {
                    len: 20.0 * PI / 2.0,
                    k: 0.05,
                },
            ],
        );
        let o = p.offset(2.0);
        // Inner arc radius 18 around (5, 20): ends at (5 + 18, 20) = (23, 20).
        let e = o.end();
        assert!(close(e.x, 23.0, 1e-9) && close(e.y, 20.0, 1e-9), "{e:?}");
        let (s, d) = p.project(e.x, e.y);
        assert!(close(s, p.length(), 1e-9) && close(d, 2.0, 1e-9));
    }

    #[test]
    fn reversal_and_projection_round_trip() {
        let p = Path::new(
            Pose::new(1.0, 2.0, 0.3),
            vec![
                Prim::Arc {
                    len: 12.0,
                    k: -0.04,
                },
                Prim::Line { len: 7.0 },
            ],
        );
        let r = p.reversed();
        assert!(close(r.length(), p.length(), 1e-12));
        let (a, _) = p.eval(4.0);
        let (b, _) = r.eval(p.length() - 4.0);
        assert!(close(a.x, b.x, 1e-9) && close(a.y, b.y, 1e-9));
        assert!(close(wrap(a.h - b.h + PI), 0.0, 1e-9));
        let (x, y) = a.offset(0.0, -1.5);
        let (s, d) = p.project(x, y);
        assert!(close(s, 4.0, 1e-9) && close(d, -1.5, 1e-9));
    }

    #[test]
    fn samples_are_at_most_half_a_metre_apart() {
        let p = Path::segment((0.0, 0.0), (10.2, 0.0));
        let pts = p.sample(0.5);
        assert_eq!(pts.len(), 22);
        assert!(pts.windows(2).all(|w| (w[1][0] - w[0][0]) <= 0.5 + 1e-12));
    }

    #[test]
    fn smoothstep_has_flat_ends() {
        assert_eq!(smoothstep(0.0), (0.0, 0.0));
        assert_eq!(smoothstep(1.0), (1.0, 0.0));
        assert!(close(smoothstep(0.5).0, 0.5, 1e-12));
    }
}
