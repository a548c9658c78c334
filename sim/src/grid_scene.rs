//! Scenes of a chosen size, N objects and P roadgraph points, for the growth benchmarks
//! (`cargo bench -p sim --bench growth`, py_eval's Waymax timing) and size-dependent tests.
//!
//! The map is a stack of straight three-lane roads 250 m long, sampled every 0.5 m as WOMD
//! maps are: each road is its right edge, three lane centres and its left edge (five
//! polylines of 500 points), roads 20 m apart; polylines are laid down until P points are
//! placed, so the map grows with P at a fixed density. The N vehicles drive their lanes at
//! 10 m/s for the whole log, spread evenly over the lanes of the whole roads, so at large N
//! on a small map they stand closer than a car length and overlap (the overlap metric then
//! tests every close pair exactly, its worst case).

use crate::agents::ScriptedPolicy;
use crate::dynamics::Action;
use crate::env::{EPISODE_STEPS, INIT_STEPS};
use crate::error::{Result, SimError};
use crate::state::{
    ObjectMetadata, RoadgraphPoints, Scene, TrafficLights, Trajectory, ROAD_EDGE_BOUNDARY,
};

/// Spacing of map samples along a polyline (m).
const SAMPLE_SPACING_M: f32 = 0.5;
/// Samples per polyline (a 250 m road).
const POINTS_PER_POLYLINE: usize = 500;
const LANES_PER_ROAD: usize = 3;
const LANE_WIDTH_M: f32 = 3.7;
/// Distance between the centres of neighbouring roads (m).
const ROAD_PITCH_M: f32 = 20.0;
/// Waymax `MapElementIds.LANE_SURFACE_STREET`.
const LANE_SURFACE_STREET: i32 = 2;
const SPEED_MPS: f32 = 10.0;
/// Where on its lane the first and last vehicle start (m from the road's start): the last
/// one must stay on the road for the whole log (9.1 s at 10 m/s).
const START_SPAN_M: (f32, f32) = (10.0, 140.0);
const TRAFFIC_LIGHT_SLOTS: usize = 16;

/// The object counts N the growth benches sweep (native and real Waymax alike).
pub const GROWTH_OBJECTS: [usize; 3] = [32, 128, 512];
/// The roadgraph point counts P the growth benches sweep.
pub const GROWTH_POINTS: [usize; 3] = [5_000, 20_000, 80_000];

/// A scene of `objects` vehicles (object 0 is the SDC) and exactly `roadgraph_points` map
/// samples, with a 91-step log; the same arguments give the same scene.
pub fn grid_scene(objects: usize, roadgraph_points: usize) -> Result<Scene> {
    if objects == 0 || roadgraph_points < POINTS_PER_POLYLINE * (LANES_PER_ROAD + 2) {
        return Err(SimError::Shape {
            what: "grid scene: at least 1 object and one whole road of points".into(),
            expected: POINTS_PER_POLYLINE * (LANES_PER_ROAD + 2),
            got: roadgraph_points,
        });
    }
    let roads = roadgraph_points / (POINTS_PER_POLYLINE * (LANES_PER_ROAD + 2));
    let scenario_id = format!("grid-{objects}x{roadgraph_points}");
    Scene::new(
        scenario_id,
        log(objects, roads),
        metadata(objects),
        roadgraph(roadgraph_points),
        TrafficLights::empty(TRAFFIC_LIGHT_SLOTS, INIT_STEPS + EPISODE_STEPS),
    )
}

/// Zero acceleration and curvature from the reset on: on a grid scene, where every
/// vehicle drives straight at constant speed, the SDC then follows its log.
pub fn steady_policy() -> ScriptedPolicy {
    ScriptedPolicy {
        actions: vec![
            Action {
                accel: 0.0,
                curvature: 0.0
            };
            EPISODE_STEPS
        ],
        start_timestep: INIT_STEPS - 1,
    }
}

/// y of lane `lane` (0 = rightmost) of road `road`.
fn lane_y(road: usize, lane: usize) -> f32 {
    road as f32 * ROAD_PITCH_M + (lane as f32 - 1.0) * LANE_WIDTH_M
}

/// Vehicle `k` on lane `k mod lanes` of the whole roads, at its slot along that lane.
fn log(objects: usize, roads: usize) -> Trajectory {
    let steps = INIT_STEPS + EPISODE_STEPS;
    let lanes = roads * LANES_PER_ROAD;
    let per_lane = objects.div_ceil(lanes);
    let gap = (START_SPAN_M.1 - START_SPAN_M.0) / per_lane.max(2).saturating_sub(1) as f32;
    let mut t = Trajectory::filled_invalid(objects, steps);
    for k in 0..objects {
        let lane = k % lanes;
        let x0 = START_SPAN_M.0 + (k / lanes) as f32 * gap;
        let y = lane_y(lane / LANES_PER_ROAD, lane % LANES_PER_ROAD);
        for s in 0..steps {
            let i = t.idx(k, s);
            t.x[i] = x0 + SPEED_MPS * crate::DT * s as f32;
            t.y[i] = y;
            t.z[i] = 0.0;
            t.yaw[i] = 0.0;
            t.vel_x[i] = SPEED_MPS;
            t.vel_y[i] = 0.0;
            t.length[i] = 4.5;
            t.width[i] = 2.0;
            t.height[i] = 1.6;
            t.valid[i] = true;
        }
    }
    t
}

fn metadata(objects: usize) -> ObjectMetadata {
    ObjectMetadata {
        id: (0..objects as i64).collect(),
        object_type: vec![1; objects],
        is_sdc: (0..objects).map(|k| k == 0).collect(),
        is_valid: vec![true; objects],
        is_modeled: (0..objects).map(|k| k == 0).collect(),
        objects_of_interest: vec![false; objects],
        sdc_index: 0,
    }
}

/// Polylines road by road (right edge heading +x, lanes heading +x, left edge heading −x,
/// so the road lies to each edge's left), the last one cut to make `points` in all.
fn roadgraph(points: usize) -> RoadgraphPoints {
    let mut rg = RoadgraphPoints::default();
    let mut polyline = 0usize;
    while rg.len() < points {
        let road = polyline / (LANES_PER_ROAD + 2);
        let slot = polyline % (LANES_PER_ROAD + 2);
        let centre = road as f32 * ROAD_PITCH_M;
        let half_width = 0.5 * LANES_PER_ROAD as f32 * LANE_WIDTH_M;
        let (y, heading, kind) = match slot {
            0 => (centre - half_width, 1.0, ROAD_EDGE_BOUNDARY),
            s if s <= LANES_PER_ROAD => (lane_y(road, s - 1), 1.0, LANE_SURFACE_STREET),
            _ => (centre + half_width, -1.0, ROAD_EDGE_BOUNDARY),
        };
        let n = POINTS_PER_POLYLINE.min(points - rg.len());
        for j in 0..n {
            let along = j as f32 * SAMPLE_SPACING_M;
            let x = if heading > 0.0 {
                along
            } else {
                (POINTS_PER_POLYLINE - 1) as f32 * SAMPLE_SPACING_M - along
            };
            // The unit direction to the next sample; the last sample's is 0 (as converted).
            let dir = if j + 1 < n { heading } else { 0.0 };
            rg.x.push(x);
            rg.y.push(y);
            rg.z.push(0.0);
            rg.dir_x.push(dir);
            rg.dir_y.push(0.0);
            rg.dir_z.push(0.0);
            rg.kind.push(kind);
            rg.id.push(polyline as i64);
            rg.valid.push(true);
        }
        polyline += 1;
    }
    rg
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::metrics::{compute_metrics, MetricSet, SimMetric, StepMetrics};
    use crate::rollout::{rollout_sequential, RolloutConfig};
    use crate::SimState;

    fn flagged(m: &StepMetrics, metric: SimMetric) -> usize {
        let r = m[metric].as_ref().expect("computed");
        r.value.iter().filter(|&&v| v > 0.0).count()
    }

    #[test]
    fn sizes_are_exact_and_the_replayed_log_stays_on_the_road_without_contact() {
        let scene = grid_scene(32, 5_000).unwrap();
        assert_eq!(scene.num_objects(), 32);
        assert_eq!(scene.roadgraph.len(), 5_000);
        let mut keep_speed = steady_policy();
        let episode =
            rollout_sequential(Arc::new(scene), &mut keep_speed, &RolloutConfig::default())
                .unwrap();
        assert_eq!(episode.steps.len(), EPISODE_STEPS);
        for m in std::iter::once(&episode.initial).chain(&episode.steps) {
            assert_eq!(
                flagged(m, SimMetric::Overlap),
                0,
                "32 vehicles on 6 lanes stand apart"
            );
            assert_eq!(
                flagged(m, SimMetric::Offroad),
                0,
                "every vehicle stays on its road"
            );
        }
    }

    #[test]
    fn a_crowded_small_map_overlaps_and_a_vehicle_past_the_right_edge_is_offroad() {
        let crowded = Arc::new(grid_scene(512, 5_000).unwrap());
        let m = compute_metrics(&SimState::on_log(crowded, INIT_STEPS - 1), MetricSet::ALL);
        assert!(
            flagged(&m, SimMetric::Overlap) > 256,
            "512 vehicles on 6 lanes of 150 m touch"
        );

        let one = grid_scene(1, 2_500).unwrap();
        let mut log = one.log.clone();
        for s in 0..log.num_steps {
            let i = log.idx(0, s);
            log.y[i] = -10.0;
        }
        let off = Scene::new(
            "off".into(),
            log,
            one.metadata.clone(),
            one.roadgraph.clone(),
            one.traffic_lights.clone(),
        )
        .unwrap();
        let m = compute_metrics(
            &SimState::on_log(Arc::new(off), INIT_STEPS - 1),
            MetricSet::ALL,
        );
        assert_eq!(flagged(&m, SimMetric::Offroad), 1);
    }

    #[test]
    fn sizes_below_one_road_or_without_objects_are_refused() {
        assert!(grid_scene(0, 2_500).is_err());
        assert!(grid_scene(1, 2_499).is_err());
    }
}
