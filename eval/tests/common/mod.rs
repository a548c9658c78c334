//! Shared test helpers: hand-built scenes with a straight road and locating `../shared`.
#![allow(dead_code)]

#[allow(unused_imports)]
pub use features::testing::{read_all, shared_file};
use features::testing::{Pose, SceneBuilder};
use womd::{FeatureKind, MapFeature, ObjectType, Scenario};

pub const T: usize = 91;
pub const X0: f64 = 1000.0;
pub const Y0: f64 = 2000.0;

/// SDC poses from a function of the step.
pub fn poses(f: impl Fn(usize) -> Pose) -> Vec<Option<Pose>> {
    (0..T).map(|t| Some(f(t))).collect()
}

/// Straight along +x at `v` m/s: x = X0 + v·0.1·t, y = Y0.
pub fn straight(v: f64) -> Vec<Option<Pose>> {
    poses(|t| (X0 + v * 0.1 * t as f64, Y0, 0.0, v as f32, 0.0))
}

/// Speed profile `speed(t)` integrated along +x from X0 (trapezoidal positions).
pub fn along_x(speed: impl Fn(usize) -> f64) -> Vec<Option<Pose>> {
    let mut x = X0;
    (0..T)
        .map(|t| {
            if t > 0 {
                x += 0.05 * (speed(t - 1) + speed(t));
            }
            Some((x, Y0, 0.0, speed(t) as f32, 0.0))
        })
        .collect()
}

/// Points from `a` to `b` every `step` metres.
pub fn line(a: [f64; 2], b: [f64; 2], step: f64) -> Vec<[f64; 2]> {
    let n = (((b[0] - a[0]).hypot(b[1] - a[1])) / step).round().max(1.0) as usize;
    (0..=n)
        .map(|k| {
            let u = k as f64 / n as f64;
            [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
        })
        .collect()
}

/// A scene with the SDC on `sdc` poses, lane 1 along y = Y0 from X0 − 50 to X0 + 150,
/// and road edges 5 m either side (drivable area on each edge's left).
pub fn road_scene(id: &str, sdc: Vec<Option<Pose>>) -> SceneBuilder {
    let mut b = SceneBuilder::new(id, T);
    let row = b.object(ObjectType::Vehicle, 4.8, 2.0, sdc);
    b.sdc(row);
    b
}

/// Adds the default lane (id 1).
pub fn add_lane(b: &mut SceneBuilder) {
    b.lane(1, line([X0 - 50.0, Y0], [X0 + 150.0, Y0], 0.5), vec![]);
}

/// Adds a map feature to a built scenario.
pub fn push_feature(s: &mut Scenario, id: i64, kind: FeatureKind, pts: Vec<[f64; 2]>) {
    s.map_features.push(MapFeature {
        id,
        kind,
        points: pts.iter().map(|p| [p[0], p[1], 0.0]).collect(),
    });
}

/// Adds road edges (boundary) at Y0 − 5 (running +x) and Y0 + 5 (running −x).
pub fn add_edges(s: &mut Scenario) {
    push_feature(
        s,
        900,
        FeatureKind::RoadEdge { edge_type: 1 },
        line([X0 - 50.0, Y0 - 5.0], [X0 + 150.0, Y0 - 5.0], 1.0),
    );
    push_feature(
        s,
        901,
        FeatureKind::RoadEdge { edge_type: 1 },
        line([X0 + 150.0, Y0 + 5.0], [X0 - 50.0, Y0 + 5.0], 1.0),
    );
}

/// The default straight road scene built, with lane and edges.
pub fn build_road(id: &str, sdc: Vec<Option<Pose>>) -> Scenario {
    let mut b = road_scene(id, sdc);
    add_lane(&mut b);
    let mut s = b.build();
    add_edges(&mut s);
    s
}
