//! The extractor on a simulator state that replays the log equals the extractor on the log.

use std::sync::Arc;

use features::testing::road_scene;
use features::{extract, extract_sim, LogView, SceneContext};
use sim::agents::SimAgents;
use sim::convert::{scene_from_scenario, ConvertOptions};
use sim::env::{reset, step};
use womd::Scenario;

fn uncapped() -> ConvertOptions {
    ConvertOptions {
        max_objects: None,
        max_roadgraph_points: None,
        max_traffic_lights: None,
    }
}

/// Replays the log in the simulator from reset to the end and compares features at every step.
fn assert_replay_parity(s: &Scenario) -> usize {
    let ctx = SceneContext::new(s).unwrap();
    let log = LogView::new(s);
    let scene = Arc::new(scene_from_scenario(s, &uncapped()).unwrap());
    let mut state = reset(scene);
    let mut compared = 0;
    loop {
        let t = state.timestep;
        match (extract_sim(&ctx, &state), extract(&ctx, &log, t)) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a, b, "scenario {} step {t}", s.id);
                compared += 1;
            }
            (Err(_), Err(_)) => {}
            (a, b) => panic!(
                "scenario {} step {t}: sim {:?} vs log {:?}",
                s.id,
                a.err(),
                b.err()
            ),
        }
        if t + 1 >= state.sim.num_steps {
            break;
        }
        step(&mut state, None, &SimAgents::LogReplay).unwrap();
    }
    compared
}

#[test]
fn log_replay_features_equal_log_features() {
    for (k, gap) in [(1u64, 0usize), (2, 6), (3, 0)] {
        let s = road_scene(&format!("p{k}"), k, 25, 3, gap);
        let n = assert_replay_parity(&s);
        assert!(n >= 81 - gap, "{n} steps compared");
    }
}

#[test]
fn real_womd_log_replay_parity() {
    let Some(path) = common::shared_file("data/womd/motion_data_one_scenario.tfrecord") else {
        return;
    };
    let s = common::read_one(&path);
    assert_eq!(assert_replay_parity(&s), 81);
}

#[test]
fn mismatched_scenario_is_an_error() {
    let a = road_scene("a", 1, 3, 1, 0);
    let b = road_scene("b", 2, 3, 1, 0);
    let ctx = SceneContext::new(&a).unwrap();
    let state = reset(Arc::new(scene_from_scenario(&b, &uncapped()).unwrap()));
    let err = extract_sim(&ctx, &state).unwrap_err();
    assert!(err.to_string().contains("state is of scenario b"), "{err}");
}

mod common;
