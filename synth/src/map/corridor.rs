//! Two-way multi-lane roads along a reference line: straight, or line–arc–line and S-curves.

use super::*;
use crate::geom::Prim;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Parameters shared by the straight and curved families.
struct CorridorSpec {
    forward: usize,
    backward: usize,
    lane_width: f64,
    speed_limit_mps: f64,
    urban: bool,
}

fn draw_spec(rng: &mut ChaCha8Rng, urban_p: f64) -> CorridorSpec {
    let urban = rng.gen_bool(urban_p);
    let lanes = |rng: &mut ChaCha8Rng| match rng.gen_range(0..10) {
        0..=2 => 1,
        3..=7 => 2,
        _ => 3,
    };
    let forward = lanes(rng);
    let backward = if rng.gen_bool(0.7) {
        forward
    } else {
        lanes(rng)
    };
    let mph = if urban {
        [25.0, 30.0, 35.0, 40.0, 45.0][rng.gen_range(0..5)]
    } else {
        [45.0, 50.0, 55.0][rng.gen_range(0..3)]
    };
    CorridorSpec {
        forward,
        backward,
        lane_width: rng.gen_range(3.3..3.8),
        speed_limit_mps: mph * MPS_PER_MPH,
        urban,
    }
}

/// Road length that keeps the SDC (starting ≤ 100 m in) on the map for 9 s plus look-ahead.
fn corridor_length(speed_limit_mps: f64) -> f64 {
    170.0 + 10.5 * speed_limit_mps
}

/// A random global origin, so coordinates look like WOMD's (kilometres from a local datum).
pub(crate) fn random_origin(rng: &mut ChaCha8Rng) -> Pose {
    Pose::new(
        rng.gen_range(-2000.0..2000.0),
        rng.gen_range(-2000.0..2000.0),
        rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
    )
}

/// A straight two-way road.
pub fn build_straight(rng: &mut ChaCha8Rng) -> RoadMap {
    let spec = draw_spec(rng, 0.75);
    let origin = random_origin(rng);
    let len = corridor_length(spec.speed_limit_mps);
    let reference = Path::new(origin, vec![Prim::Line { len }]);
    let mut map = RoadMap::new(Family::Straight, 1 + rng.gen_range(0..50) * 100);
    build_corridor(&mut map, reference, &spec);
    map
}

/// A two-way road along a line–arc–line or an S-curve.
pub fn build_curved(rng: &mut ChaCha8Rng) -> RoadMap {
    let spec = draw_spec(rng, 0.6);
    let origin = random_origin(rng);
    let len = corridor_length(spec.speed_limit_mps);
    // Design radius: at least 40 m and a lateral acceleration ≤ 3 m/s² at the limit.
    let r_min = (spec.speed_limit_mps.powi(2) / 3.0).max(40.0);
    let radius = rng.gen_range(r_min..r_min.max(250.0) + 1.0);
    let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let lead_in = rng.gen_range(30.0..90.0);
    let prims = if rng.gen_bool(0.6) {
        let angle = rng
            .gen_range(0.3..1.5f64)
            .min((len - lead_in - 20.0) / radius);
        let arc = angle * radius;
        vec![
            Prim::Line { len: lead_in },
            Prim::Arc {
                len: arc,
                k: sign / radius,
            },
            Prim::Line {
                len: (len - lead_in - arc).max(20.0),
            },
        ]
    } else {
        let angle = rng
            .gen_range(0.25..0.8f64)
            .min((len - lead_in - 20.0) / (2.0 * radius));
        let arc = angle * radius;
        vec![
            Prim::Line { len: lead_in },
            Prim::Arc {
                len: arc,
                k: sign / radius,
            },
            Prim::Arc {
                len: arc,
                k: -sign / radius,
            },
            Prim::Line {
                len: (len - lead_in - 2.0 * arc).max(20.0),
            },
        ]
    };
    let reference = Path::new(origin, prims);
    let mut map = RoadMap::new(Family::Curved, 1 + rng.gen_range(0..50) * 100);
    build_corridor(&mut map, reference, &spec);
    map
}

fn build_corridor(map: &mut RoadMap, reference: Path, spec: &CorridorSpec) {
    let w = spec.lane_width;
    let (nf, nb) = (spec.forward, spec.backward);
    let lane_type = if spec.urban {
        LANE_SURFACE_STREET
    } else {
        LANE_FREEWAY
    };
    let kind = LaneKind::Road {
        lane_type,
        speed_limit_mps: spec.speed_limit_mps,
    };
    let centre_type = if nf + nb > 2 {
        LINE_SOLID_DOUBLE_YELLOW
    } else {
        LINE_BROKEN_SINGLE_YELLOW
    };
    let centre = map.add_line(&reference, centre_type);
    let fwd: Vec<usize> = (0..nf)
        .map(|i| map.add_lane(reference.offset(-(i as f64 + 0.5) * w), kind, w))
        .collect();
    let bwd: Vec<usize> = (0..nb)
        .map(|j| map.add_lane(reference.offset((j as f64 + 0.5) * w).reversed(), kind, w))
        .collect();
    let fwd_lines: Vec<i64> = (1..nf)
        .map(|i| map.add_line(&reference.offset(-(i as f64) * w), LINE_BROKEN_SINGLE_WHITE))
        .collect();
    let bwd_lines: Vec<i64> = (1..nb)
        .map(|j| {
            map.add_line(
                &reference.offset(j as f64 * w).reversed(),
                LINE_BROKEN_SINGLE_WHITE,
            )
        })
        .collect();
    for (lanes, lines) in [(&fwd, &fwd_lines), (&bwd, &bwd_lines)] {
        let n = lanes.len();
        for (i, &l) in lanes.iter().enumerate() {
            let lane = &mut map.lanes[l];
            lane.lane_change = n > 1;
            if i > 0 {
                lane.left.push(lanes[i - 1]);
                lane.left_boundary = Some((lines[i - 1], LINE_BROKEN_SINGLE_WHITE));
            } else {
                lane.left_boundary = Some((centre, centre_type));
            }
            if i + 1 < n {
                lane.right.push(lanes[i + 1]);
                lane.right_boundary = Some((lines[i], LINE_BROKEN_SINGLE_WHITE));
            }
        }
    }
    let right_edge = -(nf as f64) * w;
    let left_edge = nb as f64 * w;
    map.add_edge(
        &[reference.offset(right_edge).sample(SAMPLE_SPACING_M)],
        EDGE_BOUNDARY,
    );
    map.add_edge(
        &[reference
            .offset(left_edge)
            .reversed()
            .sample(SAMPLE_SPACING_M)],
        EDGE_BOUNDARY,
    );
    if spec.urban {
        // Sidewalks 2.8–3.6 m beyond each edge, one walkway per walking direction.
        for (edge, side) in [(right_edge, -1.0), (left_edge, 1.0)] {
            let near = reference.offset(edge + side * 2.8);
            let far = reference.offset(edge + side * 3.6);
            map.add_lane(near, LaneKind::Walk, 0.8);
            map.add_lane(far.reversed(), LaneKind::Walk, 0.8);
        }
    }
    map.corridors.push(Corridor {
        reference,
        right_edge,
        left_edge,
        forward_lanes: fwd,
        backward_lanes: bwd,
        urban: spec.urban,
    });
}
