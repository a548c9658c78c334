//! Shared test helpers: the shared data directory and hand-built scenes with road edges.

#![allow(dead_code)]

#[allow(unused_imports)]
pub use features::testing::{read_one, shared_file};
use features::testing::{Pose, SceneBuilder};
use womd::{FeatureKind, MapFeature, ObjectType, Scenario};

/// Adds a road-edge polyline (boundary type) to a scenario.
pub fn add_road_edge(s: &mut Scenario, id: i64, pts: &[[f64; 2]]) {
    s.map_features.push(MapFeature {
        id,
        kind: FeatureKind::RoadEdge { edge_type: 1 },
        points: pts.iter().map(|p| [p[0], p[1], 0.0]).collect(),
    });
}

/// A scene of `n` steps whose SDC (4 m × 2 m) follows `poses`.
pub fn sdc_scene(id: &str, poses: Vec<Option<Pose>>) -> (SceneBuilder, usize) {
    let mut b = SceneBuilder::new(id, poses.len());
    let sdc = b.object(ObjectType::Vehicle, 4.0, 2.0, poses);
    b.sdc(sdc);
    (b, sdc)
}

/// SDC driving along +x at speeds `v[t]` (positions integrated), heading `yaw[t]`.
pub fn driving(v: &[f32], yaw: &[f32]) -> Vec<Option<Pose>> {
    let mut x = 0.0f64;
    v.iter()
        .zip(yaw)
        .map(|(&v, &h)| {
            let p = Some((x, 0.0, h, v * h.cos(), v * h.sin()));
            x += v as f64 * 0.1;
            p
        })
        .collect()
}
