//! A signalised four-way intersection: four arms with n lanes each way, filleted corners,
//! connector lanes (straight, right turn from the right lane, left turn from the left lane)
//! starting at the stop lines, crosswalks, sidewalks and pedestrian crossings.

use super::corridor::random_origin;
use super::*;
use crate::geom::Prim;
use crate::signals::{Phase, SignalPlan};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

/// Arm length from the centre (m).
const ARM_M: f64 = 165.0;
/// Crosswalk width along the arm (m).
const CROSSWALK_M: f64 = 4.0;

/// Builds the intersection and its signal plan.
pub fn build_intersection(rng: &mut ChaCha8Rng) -> RoadMap {
    let origin = random_origin(rng);
    let n = if rng.gen_bool(0.5) { 1 } else { 2 };
    let w = rng.gen_range(3.3..3.7);
    let fillet = rng.gen_range(8.0..12.0);
    let mph = [25.0, 30.0, 35.0, 40.0][rng.gen_range(0..4)];
    let limit = mph * MPS_PER_MPH;
    let half = n as f64 * w;
    let h = half + fillet;
    let cw0 = h + 0.5;
    let stop = cw0 + CROSSWALK_M + 1.0;
    let kind = LaneKind::Road {
        lane_type: LANE_SURFACE_STREET,
        speed_limit_mps: limit,
    };
    let mut map = RoadMap::new(Family::Intersection, 1 + rng.gen_range(0..50) * 100);

    // Arm frames: arm k points outward at heading origin.h + k·90°.
    let at = |k: usize, u: f64, v: f64, dh: f64| {
        let hk = origin.h + k as f64 * FRAC_PI_2;
        let p = Pose::new(origin.x, origin.y, hk);
        let (x, y) = p.offset(u, v);
        Pose::new(x, y, hk + dh)
    };
    let o = |i: usize| (i as f64 + 0.5) * w;
    let arm_len = ARM_M - stop;

    let mut inbound = vec![vec![0usize; n]; 4];
    let mut outbound = vec![vec![0usize; n]; 4];
    for k in 0..4 {
        for i in 0..n {
            inbound[k][i] = map.add_lane(
                Path::new(
                    at(k, ARM_M, o(i), std::f64::consts::PI),
                    vec![Prim::Line { len: arm_len }],
                ),
                kind,
                w,
            );
            outbound[k][i] = map.add_lane(
                Path::new(at(k, stop, -o(i), 0.0), vec![Prim::Line { len: arm_len }]),
                kind,
                w,
            );
        }
    }
    // Connectors, each controlled by its approach's signal.
    for k in 0..4 {
        for i in 0..n {
            let start = map.lanes[inbound[k][i]].path.end();
            let add = |map: &mut RoadMap, prims: Vec<Prim>, to: usize, left: bool| {
                let c = map.add_lane(Path::new(start, prims), kind, w);
                map.lanes[c].interpolating = true;
                map.lanes[c].signal = Some(SignalHead {
                    approach: k,
                    left_turn: left,
                });
                map.connect(inbound[k][i], c);
                map.connect(c, to);
            };
            add(
                &mut map,
                vec![Prim::Line { len: 2.0 * stop }],
                outbound[(k + 2) % 4][i],
                false,
            );
            let lead = stop - h;
            if i == n - 1 {
                let r = h - o(i);
                add(
                    &mut map,
                    vec![
                        Prim::Line { len: lead },
                        Prim::Arc {
                            len: r * FRAC_PI_2,
                            k: -1.0 / r,
                        },
                        Prim::Line { len: lead },
                    ],
                    outbound[(k + 1) % 4][i],
                    false,
                );
            }
            if i == 0 {
                let r = h + o(i);
                add(
                    &mut map,
                    vec![
                        Prim::Line { len: lead },
                        Prim::Arc {
                            len: r * FRAC_PI_2,
                            k: 1.0 / r,
                        },
                        Prim::Line { len: lead },
                    ],
                    outbound[(k + 3) % 4][i],
                    true,
                );
            }
        }
    }
    // Road lines on each arm: centre double yellow, lane lines between same-direction lanes.
    for k in 0..4 {
        let centre = map.add_line(
            &Path::new(at(k, stop, 0.0, 0.0), vec![Prim::Line { len: arm_len }]),
            LINE_SOLID_DOUBLE_YELLOW,
        );
        for i in 0..n {
            map.lanes[inbound[k][i]].left_boundary = Some((centre, LINE_SOLID_DOUBLE_YELLOW));
            map.lanes[outbound[k][i]].left_boundary = Some((centre, LINE_SOLID_DOUBLE_YELLOW));
        }
        for i in 1..n {
            let v = i as f64 * w;
            let inn = map.add_line(
                &Path::new(
                    at(k, ARM_M, v, std::f64::consts::PI),
                    vec![Prim::Line { len: arm_len }],
                ),
                LINE_SOLID_SINGLE_WHITE,
            );
            let out = map.add_line(
                &Path::new(at(k, stop, -v, 0.0), vec![Prim::Line { len: arm_len }]),
                LINE_BROKEN_SINGLE_WHITE,
            );
            map.lanes[inbound[k][i - 1]].right_boundary = Some((inn, LINE_SOLID_SINGLE_WHITE));
            map.lanes[inbound[k][i]].left_boundary = Some((inn, LINE_SOLID_SINGLE_WHITE));
            map.lanes[outbound[k][i - 1]].right_boundary = Some((out, LINE_BROKEN_SINGLE_WHITE));
            map.lanes[outbound[k][i]].left_boundary = Some((out, LINE_BROKEN_SINGLE_WHITE));
        }
    }
    // Corner curbs between arm k and arm k+1: in along arm k, fillet (right turn), out along k+1.
    for k in 0..4 {
        let path = Path::new(
            at(k, ARM_M, half, std::f64::consts::PI),
            vec![
                Prim::Line { len: ARM_M - h },
                Prim::Arc {
                    len: fillet * FRAC_PI_2,
                    k: -1.0 / fillet,
                },
                Prim::Line { len: ARM_M - h },
            ],
        );
        map.add_edge(&[path.sample(SAMPLE_SPACING_M)], EDGE_BOUNDARY);
    }
    add_walkways(&mut map, &at, half, cw0, stop, &inbound, &outbound);
    map.signals = Some(signal_plan(rng));
    map
}

/// Crosswalks across every arm, sidewalks along both sides and the pedestrian crossings
/// that join them, and each arm's corridor.
fn add_walkways(
    map: &mut RoadMap,
    at: &dyn Fn(usize, f64, f64, f64) -> Pose,
    half: f64,
    cw0: f64,
    stop: f64,
    inbound: &[Vec<usize>],
    outbound: &[Vec<usize>],
) {
    let cw_mid = cw0 + CROSSWALK_M / 2.0;
    let arm_len = ARM_M - stop;
    let near = half + 2.0;
    let far = half + 3.0;
    let mut inward = [[0usize; 2]; 4];
    let mut outward = [[0usize; 2]; 4];
    for k in 0..4 {
        let corners = [
            at(k, cw0, -half, 0.0),
            at(k, cw0 + CROSSWALK_M, -half, 0.0),
            at(k, cw0 + CROSSWALK_M, half, 0.0),
            at(k, cw0, half, 0.0),
        ];
        map.add_crosswalk(corners.iter().map(|p| [p.x, p.y, 0.0]).collect());
        for (si, side) in [1.0f64, -1.0].into_iter().enumerate() {
            let end_u = cw_mid + 0.7 * side;
            let start_u = cw_mid - 0.7 * side;
            let a = at(k, ARM_M, side * near, 0.0);
            let b = at(k, end_u, side * near, 0.0);
            inward[k][si] =
                map.add_lane(Path::segment((a.x, a.y), (b.x, b.y)), LaneKind::Walk, 0.8);
            let c = at(k, start_u, side * far, 0.0);
            let d = at(k, ARM_M, side * far, 0.0);
            outward[k][si] =
                map.add_lane(Path::segment((c.x, c.y), (d.x, d.y)), LaneKind::Walk, 0.8);
        }
        for (si, side) in [1.0f64, -1.0].into_iter().enumerate() {
            let u = cw_mid + 0.7 * side;
            let a = at(k, u, side * near, 0.0);
            let b = at(k, u, -side * far, 0.0);
            let c = map.add_lane(Path::segment((a.x, a.y), (b.x, b.y)), LaneKind::Walk, 0.8);
            map.lanes[c].crossing = true;
            map.connect(inward[k][si], c);
            map.connect(c, outward[k][1 - si]);
        }
        map.corridors.push(Corridor {
            reference: Path::new(at(k, stop, 0.0, 0.0), vec![Prim::Line { len: arm_len }]),
            right_edge: -half,
            left_edge: half,
            forward_lanes: outbound[k].clone(),
            backward_lanes: inbound[k].clone(),
            urban: true,
        });
    }
}

/// Split phasing over the four approaches, then a pedestrian scramble, at a random offset.
fn signal_plan(rng: &mut ChaCha8Rng) -> SignalPlan {
    let first = rng.gen_range(0..4);
    let mut phases: Vec<Phase> = (0..4)
        .map(|j| Phase {
            approach: Some((first + j) % 4),
            green_s: rng.gen_range(8.0..14.0),
            yellow_s: 3.0,
            all_red_s: 1.5,
        })
        .collect();
    phases.push(Phase {
        approach: None,
        green_s: 16.0,
        yellow_s: 0.0,
        all_red_s: 2.0,
    });
    let mut plan = SignalPlan {
        phases,
        offset_s: 0.0,
    };
    plan.offset_s = rng.gen_range(0.0..plan.cycle_s());
    plan
}
