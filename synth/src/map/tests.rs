//! The procedural maps' geometry: every lane point is on the road for a lane-aligned car,
//! and the lane graph is continuous in position and heading.

use rand::SeedableRng;
use sim::geometry::Box2;
use womd::{FeatureKind, Scenario};

use super::LaneKind;
use crate::checks::EdgeIndex;
use crate::config::Family;
use crate::scene::build_map;

#[test]
fn lane_aligned_boxes_on_every_lane_point_are_on_road() {
    for family in Family::ALL {
        for seed in 0..6u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed * 31 + family as u64);
            let map = build_map(family, &mut rng);
            let features = map.to_features();
            let scenario = Scenario {
                id: "map".into(),
                payload: womd::Payload::Scenario,
                timestamps_seconds: vec![0.0],
                current_time_index: 0,
                sdc_index: 0,
                objects: Default::default(),
                tracks_to_predict: vec![],
                objects_of_interest: vec![],
                map_features: features.clone(),
                roadgraph_samples: None,
                signals: Default::default(),
            };
            let edges = EdgeIndex::new(&scenario);
            let mut tested = 0;
            for f in &features {
                if !matches!(f.kind, FeatureKind::Lane(_)) {
                    continue;
                }
                for k in 0..f.points.len() {
                    let (a, b) = if k + 1 < f.points.len() {
                        (k, k + 1)
                    } else {
                        (k - 1, k)
                    };
                    let yaw =
                        (f.points[b][1] - f.points[a][1]).atan2(f.points[b][0] - f.points[a][0]);
                    let bx = Box2 {
                        x: f.points[k][0] as f32,
                        y: f.points[k][1] as f32,
                        yaw: yaw as f32,
                        length: 4.5,
                        width: 2.0,
                    };
                    assert!(
                        !edges.offroad(&bx, 0.8),
                        "{} map seed {seed}: lane {} point {k} is off-road",
                        family.name(),
                        f.id
                    );
                    tested += 1;
                }
            }
            assert!(tested > 500);
        }
    }
}

#[test]
fn lane_graph_is_continuous() {
    for family in Family::ALL {
        for seed in 0..4u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed + 100);
            let map = build_map(family, &mut rng);
            for lane in &map.lanes {
                for &n in &lane.successors {
                    let (e, s) = (lane.path.end(), map.lanes[n].path.start());
                    assert!(
                        (e.x - s.x).hypot(e.y - s.y) < 1e-6,
                        "{}: successor starts where the lane ends",
                        family.name()
                    );
                    let dh = (e.h - s.h + std::f64::consts::PI)
                        .rem_euclid(2.0 * std::f64::consts::PI)
                        - std::f64::consts::PI;
                    assert!(dh.abs() < 1e-6 || lane.kind == LaneKind::Walk);
                }
            }
        }
    }
}
