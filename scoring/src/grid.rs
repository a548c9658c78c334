//! Nearest-segment distance queries over map polylines (road edges, lane centres) on a
//! uniform grid. The answer equals the brute-force minimum exactly: both evaluate the same
//! float64 point-to-segment distance on the same segments and take a minimum, and the ring
//! search stops only when every unvisited segment is provably farther than the best found.

use womd::MapFeature;

/// A 2-D segment from `a` to `b` (a single-point polyline gives `a == b`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start point (x, y), metres.
    pub a: [f64; 2],
    /// End point (x, y), metres.
    pub b: [f64; 2],
}

/// Euclidean distance from `p` to the closest point of segment `s`.
#[inline]
fn distance_to(p: [f64; 2], s: &Segment) -> f64 {
    sim::geometry::point_segment(p, s.a, s.b).0
}

/// The segments of the features `select` accepts: consecutive points of each polyline
/// (a one-point feature contributes a zero-length segment at that point).
pub fn segments_of<F>(features: &[MapFeature], select: F) -> Vec<Segment>
where
    F: Fn(&MapFeature) -> bool,
{
    let mut out = Vec::new();
    for f in features.iter().filter(|f| select(f)) {
        match f.points.len() {
            0 => {}
            1 => {
                let p = [f.points[0][0], f.points[0][1]];
                out.push(Segment { a: p, b: p });
            }
            _ => out.extend(f.points.windows(2).map(|w| Segment {
                a: [w[0][0], w[0][1]],
                b: [w[1][0], w[1][1]],
            })),
        }
    }
    out
}

/// Minimum distance from `p` to any segment by scanning them all (the reference).
pub fn nearest_brute_force(segments: &[Segment], p: [f64; 2]) -> Option<f64> {
    segments
        .iter()
        .map(|s| distance_to(p, s))
        .min_by(f64::total_cmp)
}

/// Largest number of grid cells; the cell size grows for very large maps to stay under it.
const MAX_CELLS: f64 = 4.0e6;

/// A uniform grid listing, per cell, every segment whose bounding box touches the cell.
#[derive(Debug, Clone)]
pub struct SegmentGrid {
    segments: Vec<Segment>,
    origin: [f64; 2],
    cell: f64,
    nx: i64,
    ny: i64,
    /// CSR layout: cell c lists `items[cell_start[c]..cell_start[c + 1]]`.
    cell_start: Vec<u32>,
    items: Vec<u32>,
}

impl SegmentGrid {
    /// Builds the grid with square cells of about `cell_m` metres (non-finite points are dropped).
    pub fn build(segments: Vec<Segment>, cell_m: f64) -> Self {
        let segments: Vec<Segment> = segments
            .into_iter()
            .filter(|s| s.a.iter().chain(&s.b).all(|v| v.is_finite()))
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for s in &segments {
            for d in 0..2 {
                lo[d] = lo[d].min(s.a[d]).min(s.b[d]);
                hi[d] = hi[d].max(s.a[d]).max(s.b[d]);
            }
        }
        if segments.is_empty() {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let mut cell = if cell_m.is_finite() && cell_m > 0.0 {
            cell_m
        } else {
            5.0
        };
        let extent = |c: f64| {
            (
                ((hi[0] - lo[0]) / c).floor() + 1.0,
                ((hi[1] - lo[1]) / c).floor() + 1.0,
            )
        };
        while {
            let (ex, ey) = extent(cell);
            ex * ey > MAX_CELLS
        } {
            cell *= 2.0;
        }
        let (ex, ey) = extent(cell);
        let (nx, ny) = (ex as i64, ey as i64);
        let mut grid = Self {
            segments,
            origin: lo,
            cell,
            nx,
            ny,
            cell_start: Vec::new(),
            items: Vec::new(),
        };
        let ncells = (nx * ny) as usize;
        let mut counts = vec![0u32; ncells + 1];
        for s in &grid.segments {
            let (i0, j0, i1, j1) = grid.bbox_cells(s);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    counts[(j * nx + i) as usize] += 1;
                }
            }
        }
        let mut start = vec![0u32; ncells + 1];
        for c in 0..ncells {
            start[c + 1] = start[c] + counts[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[ncells] as usize];
        for (k, s) in grid.segments.iter().enumerate() {
            let (i0, j0, i1, j1) = grid.bbox_cells(s);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = (j * nx + i) as usize;
                    items[fill[c] as usize] = k as u32;
                    fill[c] += 1;
                }
            }
        }
        grid.cell_start = start;
        grid.items = items;
        grid
    }

    /// The segments, as stored (non-finite ones dropped).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }
    /// Whether there are no segments.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }
    /// Cell size actually used (m).
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.origin[0]) / self.cell).floor() as i64,
            ((y - self.origin[1]) / self.cell).floor() as i64,
        )
    }

    fn bbox_cells(&self, s: &Segment) -> (i64, i64, i64, i64) {
        let (i0, j0) = self.cell_of(s.a[0].min(s.b[0]), s.a[1].min(s.b[1]));
        let (i1, j1) = self.cell_of(s.a[0].max(s.b[0]), s.a[1].max(s.b[1]));
        (
            i0.clamp(0, self.nx - 1),
            j0.clamp(0, self.ny - 1),
            i1.clamp(0, self.nx - 1),
            j1.clamp(0, self.ny - 1),
        )
    }

    #[inline]
    fn scan_cell(&self, i: i64, j: i64, p: [f64; 2], best: &mut f64) {
        let c = (j * self.nx + i) as usize;
        let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
        for &k in &self.items[a..b] {
            let d = distance_to(p, &self.segments[k as usize]);
            if d < *best {
                *best = d;
            }
        }
    }

    /// Distance from `p` to the nearest segment; `None` without segments (or for a NaN query).
    pub fn nearest(&self, p: [f64; 2]) -> Option<f64> {
        self.nearest_within(p, f64::INFINITY)
    }

    /// Distance from `p` to the nearest segment if it is at most `max_m`, else `None`.
    /// Equals `nearest_brute_force(..).filter(|d| d <= max_m)` exactly.
    pub fn nearest_within(&self, p: [f64; 2], max_m: f64) -> Option<f64> {
        if self.segments.is_empty() || !p[0].is_finite() || !p[1].is_finite() {
            return None;
        }
        let (qi, qj) = self.cell_of(p[0], p[1]);
        // Rings closer than the grid hold no cells; the farthest grid cell ends the search.
        let r_start = [qi - (self.nx - 1), -qi, qj - (self.ny - 1), -qj, 0]
            .into_iter()
            .max()
            .unwrap_or(0);
        let r_end = [qi, self.nx - 1 - qi, qj, self.ny - 1 - qj]
            .into_iter()
            .map(i64::abs)
            .max()
            .unwrap_or(0)
            .max(r_start);
        let mut best = f64::INFINITY;
        for r in r_start..=r_end {
            // Every segment not yet scanned lies wholly in cells of ring ≥ r, at least
            // (r − 1)·cell away; the 1e-9 relative slack covers rounding in `cell_of`.
            let bound = ((r - 1) as f64 * self.cell) * (1.0 - 1e-9);
            if best <= bound || bound > max_m {
                break;
            }
            let (j_lo, j_hi) = ((qj - r).max(0), (qj + r).min(self.ny - 1));
            for j in j_lo..=j_hi {
                if j == qj - r || j == qj + r {
                    for i in (qi - r).max(0)..=(qi + r).min(self.nx - 1) {
                        self.scan_cell(i, j, p, &mut best);
                    }
                } else {
                    for i in [qi - r, qi + r] {
                        if (0..self.nx).contains(&i) {
                            self.scan_cell(i, j, p, &mut best);
                        }
                    }
                }
            }
        }
        (best <= max_m).then_some(best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn grid_equals_brute_force_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // Polylines of 0.5 m steps (like WOMD lanes) plus a few long segments and points.
        let mut segs = Vec::new();
        for _ in 0..40 {
            let mut p = [rng.gen_range(-200.0..200.0), rng.gen_range(-150.0..150.0)];
            let h: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            for _ in 0..rng.gen_range(1..120) {
                let q = [p[0] + 0.5 * h.cos(), p[1] + 0.5 * h.sin()];
                segs.push(Segment { a: p, b: q });
                p = q;
            }
        }
        segs.push(Segment {
            a: [-300.0, 0.0],
            b: [300.0, 40.0],
        });
        segs.push(Segment {
            a: [12.0, 12.0],
            b: [12.0, 12.0],
        });
        for cell in [0.7, 5.0, 37.0] {
            let grid = SegmentGrid::build(segs.clone(), cell);
            for _ in 0..3000 {
                // Queries inside, near and far outside the map.
                let p = [rng.gen_range(-700.0..700.0), rng.gen_range(-500.0..500.0)];
                let want = nearest_brute_force(&segs, p);
                assert_eq!(grid.nearest(p), want, "cell {cell} query {p:?}");
                for max in [0.5, 2.0, 30.0] {
                    assert_eq!(
                        grid.nearest_within(p, max),
                        want.filter(|d| *d <= max),
                        "cell {cell} query {p:?} max {max}"
                    );
                }
            }
        }
    }

    #[test]
    fn empty_and_single_point() {
        let g = SegmentGrid::build(Vec::new(), 5.0);
        assert_eq!(g.nearest([0.0, 0.0]), None);
        let p = Segment {
            a: [3.0, 4.0],
            b: [3.0, 4.0],
        };
        let g = SegmentGrid::build(vec![p], 5.0);
        assert_eq!(g.nearest([0.0, 0.0]), Some(5.0));
        assert_eq!(g.nearest([f64::NAN, 0.0]), None);
    }
}
