//! One-way freeway with an on-ramp: the ramp curves in, runs alongside as an acceleration
//! lane, and tapers into the rightmost main lane (which is split at the taper's end, so the
//! acceleration lane can exit into its downstream part, as WOMD connects merges).

use super::corridor::random_origin;
use super::*;
use crate::geom::Prim;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Builds a freeway on-ramp merge.
pub fn build_merge(rng: &mut ChaCha8Rng) -> RoadMap {
    let origin = random_origin(rng);
    let n = rng.gen_range(2..=4usize);
    let w = rng.gen_range(3.5..3.8);
    let mph = [55.0, 60.0, 65.0, 70.0][rng.gen_range(0..4)];
    let limit = mph * MPS_PER_MPH;
    let ramp_limit = 45.0 * MPS_PER_MPH;
    let total = 180.0 + 10.5 * limit + 60.0;
    // Gore (where the ramp's left edge leaves the main road) and acceleration lane.
    let x_accel0 = rng.gen_range(120.0..180.0);
    let accel_len = rng.gen_range(150.0..230.0);
    let taper = rng.gen_range(60.0..90.0);
    let x_accel1 = x_accel0 + accel_len;
    let x_taper_end = x_accel1 + taper;
    let alpha = rng.gen_range(4.0f64..8.0).to_radians();
    let ramp_arc = rng.gen_range(70.0..110.0);
    let ramp_line = 90.0;

    let frame = |x: f64, y: f64, h: f64| {
        let (px, py) = origin.offset(x, y);
        Pose::new(px, py, origin.h + h)
    };
    let main_y = |i: usize| -(i as f64 + 0.5) * w;
    let y_accel = main_y(n);
    let kind = LaneKind::Road {
        lane_type: LANE_FREEWAY,
        speed_limit_mps: limit,
    };
    let mut map = RoadMap::new(Family::Merge, 1 + rng.gen_range(0..50) * 100);

    // Main lanes; the rightmost is split at the taper end.
    let mut main = Vec::new();
    for i in 0..n - 1 {
        main.push(map.add_lane(
            Path::new(frame(0.0, main_y(i), 0.0), vec![Prim::Line { len: total }]),
            kind,
            w,
        ));
    }
    let right_a = map.add_lane(
        Path::new(
            frame(0.0, main_y(n - 1), 0.0),
            vec![Prim::Line { len: x_taper_end }],
        ),
        kind,
        w,
    );
    let right_b = map.add_lane(
        Path::new(
            frame(x_taper_end, main_y(n - 1), 0.0),
            vec![Prim::Line {
                len: total - x_taper_end,
            }],
        ),
        kind,
        w,
    );
    map.connect(right_a, right_b);

    // Acceleration lane with an S-shaped taper (two arcs) shifting one lane left.
    let phi = 2.0 * (w / taper).atan();
    let radius = taper / (2.0 * phi.sin());
    let accel_path = Path::new(
        frame(x_accel0, y_accel, 0.0),
        vec![
            Prim::Line { len: accel_len },
            Prim::Arc {
                len: radius * phi,
                k: 1.0 / radius,
            },
            Prim::Arc {
                len: radius * phi,
                k: -1.0 / radius,
            },
        ],
    );
    let accel = map.add_lane(accel_path.clone(), kind, w);
    map.connect(accel, right_b);

    // Ramp: a straight run at angle alpha, then an arc that ends parallel at the accel lane.
    let shape = Path::new(
        Pose::new(0.0, 0.0, alpha),
        vec![
            Prim::Line { len: ramp_line },
            Prim::Arc {
                len: ramp_arc,
                k: -alpha / ramp_arc,
            },
        ],
    );
    let e = shape.end();
    let ramp_path = Path::new(
        frame(x_accel0 - e.x, y_accel - e.y, alpha),
        shape.prims().to_vec(),
    );
    let ramp = map.add_lane(
        ramp_path.clone(),
        LaneKind::Road {
            lane_type: LANE_FREEWAY,
            speed_limit_mps: ramp_limit,
        },
        w,
    );
    map.connect(ramp, accel);

    // Neighbours: discretionary changes among the main lanes; the accel lane must merge left.
    let mut all_main = main.clone();
    all_main.push(right_a);
    for i in 0..n - 1 {
        let l = main[i];
        map.lanes[l].lane_change = true;
        if i > 0 {
            map.lanes[l].left.push(main[i - 1]);
        }
        if i + 1 < n - 1 {
            map.lanes[l].right.push(main[i + 1]);
        } else {
            map.lanes[l].right.extend([right_a, right_b]);
        }
    }
    for l in [right_a, right_b] {
        map.lanes[l].lane_change = true;
        if n >= 2 {
            map.lanes[l].left.push(main[n - 2]);
        }
    }
    map.lanes[accel].left.push(right_a);
    map.lanes[accel].mandatory_merge_before = Some(accel_len);

    let g = Geometry {
        origin,
        n,
        w,
        total,
        x_taper_end,
    };
    add_lines(&mut map, &g, x_accel0, accel_len, &all_main, right_b, accel);
    add_edges(&mut map, &g, &ramp_path, &accel_path);
    map
}

/// The main road's frame and sizes, as the edges need them.
struct Geometry {
    origin: Pose,
    /// Main lanes.
    n: usize,
    /// Lane width (m).
    w: f64,
    /// Road length (m).
    total: f64,
    /// Where the taper ends (m along the road).
    x_taper_end: f64,
}

impl Geometry {
    /// The pose `x` along and `y` left of the origin, heading `h` relative to it.
    fn frame(&self, x: f64, y: f64, h: f64) -> Pose {
        let (px, py) = self.origin.offset(x, y);
        Pose::new(px, py, self.origin.h + h)
    }
}

/// The road edges: the median on the left (running backwards so the road lies on its
/// left), the outer edge along the ramp, the acceleration lane and the main road beyond
/// the taper, and the gore between the main road and the ramp.
fn add_edges(map: &mut RoadMap, g: &Geometry, ramp_path: &Path, accel_path: &Path) {
    let Geometry {
        origin,
        n,
        w,
        total,
        x_taper_end,
    } = *g;
    let median = Path::new(
        g.frame(total, 0.0, std::f64::consts::PI),
        vec![Prim::Line { len: total }],
    );
    map.add_edge(&[median.sample(SAMPLE_SPACING_M)], EDGE_MEDIAN);
    // Outer edge: ramp right side → accel lane right side → taper → main right edge downstream.
    let main_right_downstream = Path::new(
        g.frame(x_taper_end, -(n as f64) * w, 0.0),
        vec![Prim::Line {
            len: total - x_taper_end,
        }],
    );
    map.add_edge(
        &[
            ramp_path.offset(-w / 2.0).sample(SAMPLE_SPACING_M),
            accel_path.offset(-w / 2.0).sample(SAMPLE_SPACING_M),
            main_right_downstream.sample(SAMPLE_SPACING_M),
        ],
        EDGE_BOUNDARY,
    );
    // Gore: main right edge up to the nose, a short nose, then back along the ramp's left edge.
    let ramp_left = ramp_path.offset(w / 2.0);
    let nose_gap = 0.5;
    let y_main_edge = -(n as f64) * w;
    let local_y = |p: Pose| {
        let (dx, dy) = (p.x - origin.x, p.y - origin.y);
        -origin.h.sin() * dx + origin.h.cos() * dy
    };
    let (mut lo, mut hi) = (0.0, ramp_left.length());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if local_y(ramp_left.eval(mid).0) < y_main_edge - nose_gap {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let nose = ramp_left.eval(lo).0;
    let nose_x = {
        let (dx, dy) = (nose.x - origin.x, nose.y - origin.y);
        origin.h.cos() * dx + origin.h.sin() * dy
    };
    let main_right_upstream = Path::new(
        g.frame(0.0, y_main_edge, 0.0),
        vec![Prim::Line { len: nose_x }],
    );
    map.add_edge(
        &[
            main_right_upstream.sample(SAMPLE_SPACING_M),
            sample_range(&ramp_left, lo, 0.0),
        ],
        EDGE_BOUNDARY,
    );
}

/// The broken lane lines between the main lanes and beside the acceleration lane, set as
/// the lanes' boundaries.
fn add_lines(
    map: &mut RoadMap,
    g: &Geometry,
    x_accel0: f64,
    accel_len: f64,
    all_main: &[usize],
    right_b: usize,
    accel: usize,
) {
    let (n, w, total) = (g.n, g.w, g.total);
    let mut lines = Vec::new();
    for i in 1..n {
        let p = Path::new(
            g.frame(0.0, -(i as f64) * w, 0.0),
            vec![Prim::Line { len: total }],
        );
        lines.push(map.add_line(&p, LINE_BROKEN_SINGLE_WHITE));
    }
    let accel_line = map.add_line(
        &Path::new(
            g.frame(x_accel0, -(n as f64) * w, 0.0),
            vec![Prim::Line { len: accel_len }],
        ),
        LINE_BROKEN_SINGLE_WHITE,
    );
    for (i, &l) in all_main.iter().enumerate() {
        if i > 0 {
            map.lanes[l].left_boundary = Some((lines[i - 1], LINE_BROKEN_SINGLE_WHITE));
        }
        if i + 1 < n {
            map.lanes[l].right_boundary = Some((lines[i], LINE_BROKEN_SINGLE_WHITE));
        }
    }
    map.lanes[right_b].left_boundary = Some((lines[n - 2], LINE_BROKEN_SINGLE_WHITE));
    map.lanes[accel].left_boundary = Some((accel_line, LINE_BROKEN_SINGLE_WHITE));
}
