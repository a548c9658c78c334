//! Nearest road-edge sample search for the offroad metric.
//!
//! Waymax takes `argmin` over every roadgraph point of `dx² + dy² + (2·dz)²` (float32),
//! with non-candidates (invalid or not type 15/16) at +∞, so ties go to the lowest
//! index and a map without candidates falls back to point 0. [`nearest_brute_force`]
//! is that definition; [`NearestEdgeIndex`] is a k-d tree over the candidates in
//! (x, y, 2z) that returns exactly the same index: subtrees are pruned only when a
//! float64 lower bound, shrunk by a relative margin far wider than float32 rounding,
//! exceeds the best float32 distance found, and every leaf point is scored with the
//! same float32 expression and tie rule as the brute force.

use crate::state::RoadgraphPoints;

/// Altitude stretch of the offroad distance (Waymax's `z_stretch`).
pub const OFFROAD_Z_STRETCH: f32 = 2.0;
const LEAF_SIZE: usize = 16;
/// Relative slack between the exact distance and its float32 evaluation (≫ a few ulp).
const PRUNE_REL_MARGIN: f64 = 1e-5;

/// The float32 squared distance Waymax uses: `(p − q)` per axis, z scaled by 2, summed x, y, z.
#[inline]
pub fn edge_sq_distance(px: f32, py: f32, pz: f32, q: [f32; 3]) -> f32 {
    let dx = px - q[0];
    let dy = py - q[1];
    let dz = (pz - q[2]) * OFFROAD_Z_STRETCH;
    dx * dx + dy * dy + dz * dz
}

/// Waymax's nearest road-edge sample by scanning every point (the reference definition).
pub fn nearest_brute_force(points: &RoadgraphPoints, q: [f32; 3]) -> usize {
    let mut best = f32::INFINITY;
    let mut best_idx = 0usize;
    let nan_query = q.iter().any(|v| v.is_nan());
    for i in 0..points.len() {
        if !points.is_valid_road_edge(i) {
            continue;
        }
        if nan_query {
            // argmin returns the first NaN, which is the first candidate.
            return i;
        }
        let d = edge_sq_distance(points.x[i], points.y[i], points.z[i], q);
        if d < best {
            best = d;
            best_idx = i;
        }
    }
    best_idx
}

#[derive(Debug, Clone)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    start: u32,
    end: u32,
    /// Child node indices; `u32::MAX` for a leaf.
    left: u32,
    right: u32,
}

/// k-d tree over the valid road-edge samples of one roadgraph.
#[derive(Debug, Clone, Default)]
pub struct NearestEdgeIndex {
    nodes: Vec<Node>,
    /// Candidate coordinates in tree order (z stored unscaled).
    px: Vec<f32>,
    py: Vec<f32>,
    pz: Vec<f32>,
    /// Original roadgraph index of each tree-order point.
    orig: Vec<u32>,
    /// Tree position of each roadgraph point (`u32::MAX` for non-candidates).
    pos: Vec<u32>,
    /// First candidate's index, the answer to a NaN query.
    first_candidate: Option<usize>,
}

impl NearestEdgeIndex {
    /// Builds the index over `points.is_valid_road_edge`.
    pub fn build(points: &RoadgraphPoints) -> Self {
        let mut ids: Vec<u32> = (0..points.len())
            .filter(|&i| points.is_valid_road_edge(i))
            .map(|i| i as u32)
            .collect();
        let first_candidate = ids.first().map(|&i| i as usize);
        let mut index = Self {
            first_candidate,
            ..Self::default()
        };
        if ids.is_empty() {
            return index;
        }
        let coord = |i: u32, d: usize| -> f32 {
            let i = i as usize;
            match d {
                0 => points.x[i],
                1 => points.y[i],
                _ => points.z[i] * OFFROAD_Z_STRETCH,
            }
        };
        let n = ids.len();
        index.build_node(&mut ids, 0, n, &coord);
        index.px = ids.iter().map(|&i| points.x[i as usize]).collect();
        index.py = ids.iter().map(|&i| points.y[i as usize]).collect();
        index.pz = ids.iter().map(|&i| points.z[i as usize]).collect();
        index.pos = vec![u32::MAX; points.len()];
        for (k, &i) in ids.iter().enumerate() {
            index.pos[i as usize] = k as u32;
        }
        index.orig = ids;
        index
    }

    fn build_node(
        &mut self,
        ids: &mut [u32],
        start: usize,
        end: usize,
        coord: &impl Fn(u32, usize) -> f32,
    ) -> u32 {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for &i in &ids[start..end] {
            for d in 0..3 {
                let v = coord(i, d);
                lo[d] = lo[d].min(v);
                hi[d] = hi[d].max(v);
            }
        }
        let node_idx = self.nodes.len() as u32;
        self.nodes.push(Node {
            lo,
            hi,
            start: start as u32,
            end: end as u32,
            left: u32::MAX,
            right: u32::MAX,
        });
        if end - start <= LEAF_SIZE {
            return node_idx;
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = start + (end - start) / 2;
        ids[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            coord(a, axis).total_cmp(&coord(b, axis))
        });
        let left = self.build_node(ids, start, mid, coord);
        let right = self.build_node(ids, mid, end, coord);
        let node = &mut self.nodes[node_idx as usize];
        node.left = left;
        node.right = right;
        node_idx
    }

    /// Tree position of roadgraph point `i`, if it is a candidate.
    #[inline]
    fn tree_pos(&self, i: usize) -> Option<usize> {
        self.pos
            .get(i)
            .copied()
            .filter(|&k| k != u32::MAX)
            .map(|k| k as usize)
    }

    /// Number of candidate points.
    pub fn num_candidates(&self) -> usize {
        self.orig.len()
    }

    /// Exactly [`nearest_brute_force`] on the roadgraph the index was built from.
    pub fn nearest(&self, q: [f32; 3]) -> usize {
        self.nearest_with_hint(q, None)
    }

    /// [`NearestEdgeIndex::nearest`] seeded with a likely answer (e.g. the result for a
    /// neighbouring corner) to prune faster. The result does not depend on the hint: it
    /// only starts the search with a real candidate's distance as the bound, and every
    /// point at or below that bound is still scored with the brute force's tie rule.
    pub fn nearest_with_hint(&self, q: [f32; 3], hint: Option<usize>) -> usize {
        let Some(first) = self.first_candidate else {
            return 0;
        };
        if q.iter().any(|v| v.is_nan()) {
            return first;
        }
        let qs = [
            q[0] as f64,
            q[1] as f64,
            q[2] as f64 * OFFROAD_Z_STRETCH as f64,
        ];
        let mut best = f32::INFINITY;
        let mut best_idx = u32::MAX;
        if let Some(k) = hint.and_then(|h| self.tree_pos(h)) {
            best = edge_sq_distance(self.px[k], self.py[k], self.pz[k], q);
            best_idx = self.orig[k];
        }
        // Depth is about log2(candidates / LEAF_SIZE) and each level pushes at most two
        // entries, so a small fixed stack suffices; it spills to the heap if needed.
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, self.lower_bound(0, &qs)));
        while let Some((ni, lb)) = stack.pop() {
            if self.prunable(lb, best) {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.left == u32::MAX {
                for k in node.start as usize..node.end as usize {
                    let d = edge_sq_distance(self.px[k], self.py[k], self.pz[k], q);
                    let oi = self.orig[k];
                    if d < best || (d == best && oi < best_idx) {
                        best = d;
                        best_idx = oi;
                    }
                }
                continue;
            }
            let lb_l = self.lower_bound(node.left, &qs);
            let lb_r = self.lower_bound(node.right, &qs);
            // Push the farther child first so the nearer one is explored first.
            if lb_l <= lb_r {
                stack.push((node.right, lb_r));
                stack.push((node.left, lb_l));
            } else {
                stack.push((node.left, lb_l));
                stack.push((node.right, lb_r));
            }
        }
        if best_idx == u32::MAX || best == f32::INFINITY {
            // Every float32 distance overflowed: argmin over all +∞ is point 0.
            return 0;
        }
        best_idx as usize
    }

    #[inline]
    fn prunable(&self, lb: f64, best: f32) -> bool {
        best.is_finite() && lb * (1.0 - PRUNE_REL_MARGIN) > best as f64 + 1e-30
    }

    #[inline]
    fn lower_bound(&self, ni: u32, qs: &[f64; 3]) -> f64 {
        let node = &self.nodes[ni as usize];
        let mut s = 0.0;
        for ((&lo, &hi), &q) in node.lo.iter().zip(&node.hi).zip(qs) {
            let (lo, hi) = (lo as f64, hi as f64);
            let e = if q < lo {
                lo - q
            } else if q > hi {
                q - hi
            } else {
                0.0
            };
            s += e * e;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_map(rng: &mut ChaCha8Rng, n: usize, grid: bool) -> RoadgraphPoints {
        let mut p = RoadgraphPoints::default();
        for i in 0..n {
            let (x, y, z) = if grid {
                // Integer lattice: many exact ties.
                (
                    rng.gen_range(-10..10) as f32,
                    rng.gen_range(-10..10) as f32,
                    rng.gen_range(0..2) as f32,
                )
            } else {
                (
                    rng.gen_range(-300.0..300.0f32),
                    rng.gen_range(-300.0..300.0f32),
                    rng.gen_range(-5.0..5.0f32),
                )
            };
            p.x.push(x);
            p.y.push(y);
            p.z.push(z);
            p.dir_x.push(1.0);
            p.dir_y.push(0.0);
            p.dir_z.push(0.0);
            p.kind.push([2, 15, 16, 15, 14, 6][i % 6]);
            p.id.push((i / 10) as i64);
            p.valid.push(rng.gen_bool(0.9));
        }
        p
    }

    #[test]
    fn index_equals_brute_force_on_random_queries() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (n, grid) in [
            (1, false),
            (5, false),
            (500, false),
            (3000, false),
            (400, true),
        ] {
            let map = random_map(&mut rng, n, grid);
            let index = NearestEdgeIndex::build(&map);
            for _ in 0..3000 {
                let q = if grid {
                    [
                        rng.gen_range(-12..12) as f32 * 0.5,
                        rng.gen_range(-12..12) as f32 * 0.5,
                        rng.gen_range(0..4) as f32 * 0.5,
                    ]
                } else {
                    [
                        rng.gen_range(-400.0..400.0f32),
                        rng.gen_range(-400.0..400.0f32),
                        rng.gen_range(-8.0..8.0f32),
                    ]
                };
                let want = nearest_brute_force(&map, q);
                assert_eq!(index.nearest(q), want, "n={n} q={q:?}");
                let hint = rng.gen_range(0..map.len());
                assert_eq!(
                    index.nearest_with_hint(q, Some(hint)),
                    want,
                    "n={n} q={q:?} hint {hint}"
                );
            }
            // Far-away and degenerate queries.
            for q in [
                [-1.0e4, 5.0e3, -1.0],
                [-1.0, -1.0, -1.0],
                [1e20, 1e20, 0.0],
                [f32::NAN, 0.0, 0.0],
            ] {
                assert_eq!(
                    index.nearest(q),
                    nearest_brute_force(&map, q),
                    "n={n} q={q:?}"
                );
            }
        }
    }

    #[test]
    fn no_candidates_falls_back_to_point_zero() {
        let mut map = random_map(&mut ChaCha8Rng::seed_from_u64(1), 50, false);
        map.kind.iter_mut().for_each(|k| *k = 2);
        let index = NearestEdgeIndex::build(&map);
        assert_eq!(index.num_candidates(), 0);
        assert_eq!(index.nearest([3.0, 4.0, 0.0]), 0);
        assert_eq!(nearest_brute_force(&map, [3.0, 4.0, 0.0]), 0);
    }

    #[test]
    fn z_is_stretched_by_two() {
        let mut p = RoadgraphPoints::default();
        // Point 0: 3 m away in xy; point 1: directly below by 2 m (stretched to 4 m).
        for (x, z) in [(3.0f32, 0.0f32), (0.0, -2.0)] {
            p.x.push(x);
            p.y.push(0.0);
            p.z.push(z);
            p.dir_x.push(1.0);
            p.dir_y.push(0.0);
            p.dir_z.push(0.0);
            p.kind.push(15);
            p.id.push(1);
            p.valid.push(true);
        }
        let index = NearestEdgeIndex::build(&p);
        assert_eq!(index.nearest([0.0, 0.0, 0.0]), 0);
        assert_eq!(nearest_brute_force(&p, [0.0, 0.0, 0.0]), 0);
    }
}
