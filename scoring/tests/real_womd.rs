//! Heuristic scoring on the shared real WOMD records (both payloads): the grid's nearest
//! distances equal brute force on a real map, and the components are sane.

mod common;

use common::{read_one, shared_file};
use scoring::grid::{nearest_brute_force, segments_of, SegmentGrid};
use scoring::heuristic::{score_heuristic, score_scenario, HeuristicConfig};
use scoring::TransitionKeys;
use womd::FeatureKind;

#[test]
fn grid_is_exact_on_real_maps() {
    for rel in [
        "data/womd/motion_data_one_scenario.tfrecord",
        "data/womd/motion_data_one_example.tfrecord",
    ] {
        let Some(path) = shared_file(rel) else { return };
        let s = read_one(&path);
        for lanes in [true, false] {
            let segs = segments_of(&s.map_features, |f| {
                if lanes {
                    matches!(f.kind, FeatureKind::Lane(_))
                } else {
                    matches!(f.kind, FeatureKind::RoadEdge { .. })
                }
            });
            assert!(segs.len() > 100, "{rel}: {} segments", segs.len());
            let grid = SegmentGrid::build(segs.clone(), 5.0);
            // Query at every valid object position of every 5th step.
            let o = &s.objects;
            let mut n = 0;
            for a in 0..o.num_objects {
                for t in (0..o.num_steps).step_by(5) {
                    let i = o.idx(a, t);
                    if !o.valid[i] {
                        continue;
                    }
                    let p = [o.x[i], o.y[i]];
                    assert_eq!(
                        grid.nearest(p),
                        nearest_brute_force(&segs, p),
                        "{rel} {p:?}"
                    );
                    assert_eq!(
                        grid.nearest_within(p, 2.0),
                        nearest_brute_force(&segs, p).filter(|d| *d <= 2.0)
                    );
                    n += 1;
                }
            }
            assert!(n > 500);
        }
    }
}

#[test]
fn real_scenario_heuristic() {
    let Some(sp) = shared_file("data/womd/motion_data_one_scenario.tfrecord") else {
        return;
    };
    let Some(ep) = shared_file("data/womd/motion_data_one_example.tfrecord") else {
        return;
    };
    let cfg = HeuristicConfig::default();
    for path in [sp, ep] {
        let s = read_one(&path);
        let h = score_scenario(&s, &cfg).unwrap();
        let valid: Vec<_> = h.steps.iter().flatten().collect();
        assert!(
            valid.len() >= 80,
            "{}: {} valid SDC steps",
            path.display(),
            valid.len()
        );
        for c in &valid {
            assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?}");
        }
        if s.payload == womd::Payload::Scenario {
            // This record's SDC is parked for all 91 steps (logged speed ≈ 0): it keeps one
            // lane offset (std ≈ 0) and has almost no volatility, but its many moving
            // neighbours saturate the interaction term.
            assert!(h.aggregates[3] < 1e-3, "std(lane) {}", h.aggregates[3]);
            assert!(h.aggregates[0] < 0.1, "P99 volatility {}", h.aggregates[0]);
            assert_eq!(h.aggregates[1], 1.0);
        }
        // Real WOMD scenes hold dozens of agents.
        assert!(valid.iter().all(|c| c[4] > 0.0));
        println!(
            "{}: HS = {:.4}, aggregates {:?}, mean H = {:.4}",
            path.display(),
            h.scenario_score,
            h.aggregates,
            h.step_scores.iter().sum::<f64>() / h.step_scores.len() as f64
        );
        let keys = TransitionKeys::from_scenarios([&s], |_| true).unwrap();
        let set = score_heuristic([Ok(s.clone())], &keys, &cfg).unwrap();
        assert_eq!(set.timestep.len(), keys.num_transitions());
        assert_eq!(set.scenario[0].score as f64, h.scenario_score as f32 as f64);
    }
}
