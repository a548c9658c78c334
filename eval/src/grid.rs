//! A uniform-grid index over 2-D points for the exact fixed-radius and k-nearest queries
//! of the `study` protocol (the brute-force answers, found without scanning every point).

use std::collections::HashMap;

/// Points bucketed into square cells.
#[derive(Debug, Clone)]
pub struct GridIndex {
    cell_m: f64,
    pts: Vec<[f64; 2]>,
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl GridIndex {
    /// Indexes `pts` with cells of side `cell_m` (> 0).
    pub fn new(pts: Vec<[f64; 2]>, cell_m: f64) -> Self {
        let mut cells: HashMap<(i64, i64), Vec<u32>> = HashMap::new();
        for (i, p) in pts.iter().enumerate() {
            cells
                .entry(cell_of(p[0], cell_m, p[1]))
                .or_default()
                .push(i as u32);
        }
        Self { cell_m, pts, cells }
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.pts.len()
    }

    /// Whether no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// Calls `f(index, squared distance)` for every point within `r` of `p` (maybe a few beyond).
    fn visit(&self, p: [f64; 2], r: f64, mut f: impl FnMut(u32, f64)) {
        let (x0, y0) = cell_of(p[0] - r, self.cell_m, p[1] - r);
        let (x1, y1) = cell_of(p[0] + r, self.cell_m, p[1] + r);
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                if let Some(ids) = self.cells.get(&(cx, cy)) {
                    for &i in ids {
                        let q = self.pts[i as usize];
                        let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                        f(i, d2);
                    }
                }
            }
        }
    }

    /// Whether some point lies at distance ≤ `r` (or < `r` when `strict`).
    pub fn any_within(&self, p: [f64; 2], r: f64, strict: bool) -> bool {
        let r2 = r * r;
        let mut hit = false;
        self.visit(p, r, |_, d2| hit |= if strict { d2 < r2 } else { d2 <= r2 });
        hit
    }

    /// The `k` nearest points as (squared distance, index), nearest first, ties by index:
    /// the search radius doubles from one cell until `k` points lie within it, up to
    /// `max_r`; `None` when fewer than `k` points lie within `max_r`.
    pub fn k_nearest(&self, p: [f64; 2], k: usize, max_r: f64) -> Option<Vec<(f64, u32)>> {
        let mut r = self.cell_m;
        loop {
            let r2 = r * r;
            let mut found: Vec<(f64, u32)> = Vec::new();
            self.visit(p, r, |i, d2| {
                if d2 <= r2 {
                    found.push((d2, i));
                }
            });
            if found.len() >= k {
                found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                found.truncate(k);
                return Some(found);
            }
            if r >= max_r {
                return None;
            }
            r = (2.0 * r).min(max_r);
        }
    }
}

fn cell_of(x: f64, cell_m: f64, y: f64) -> (i64, i64) {
    ((x / cell_m).floor() as i64, (y / cell_m).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn agrees_with_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<[f64; 2]> = (0..2000)
            .map(|_| [rng.gen_range(-100.0..100.0), rng.gen_range(-100.0..100.0)])
            .collect();
        let g = GridIndex::new(pts.clone(), 2.0);
        for _ in 0..200 {
            let p = [rng.gen_range(-120.0..120.0), rng.gen_range(-120.0..120.0)];
            let mut brute: Vec<(f64, u32)> = pts
                .iter()
                .enumerate()
                .map(|(i, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2), i as u32))
                .collect();
            brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            assert_eq!(g.k_nearest(p, 5, 1e4).unwrap(), brute[..5].to_vec());
            for r in [0.5, 2.5, 5.0] {
                assert_eq!(g.any_within(p, r, false), brute[0].0 <= r * r);
            }
        }
        assert!(g.k_nearest([5000.0, 0.0], 1, 64.0).is_none());
    }
}
