//! The real WOMD records (Scenario and tf.Example payloads) featurize end to end with sane values.

use std::sync::atomic::AtomicBool;

use features::layout::{AGENTS, EGO, GOAL, MAP, NUM_AGENTS, NUM_LANES, TRAFFIC_LIGHTS};
use features::reward::RewardConfig;
use features::store::{build_store, Dataset, FileSource, StoreConfig};
use features::transitions::featurize_scenario;
use features::{extract, LogView, SceneContext};
use womd::{FeatureKind, ReadOptions, Scenario};

mod common;

/// `sizes_positive`: every agent row has a positive box (the two records; some objects of
/// the 70 converted scenes carry a zero length or width, kept as the data has them).
fn check_sane(s: &Scenario, sizes_positive: bool) {
    let o = &s.objects;
    let sdc = s.sdc_index;
    let steps = featurize_scenario(s, &RewardConfig::default()).unwrap();
    let ctx = SceneContext::new(s).unwrap();
    let view = LogView::new(s);
    let lanes = s
        .map_features
        .iter()
        .filter(|f| matches!(f.kind, FeatureKind::Lane(_)))
        .count();
    let valid = |t: usize| t < o.num_steps && o.valid[o.idx(sdc, t)];
    let want_transitions = (0..o.num_steps.saturating_sub(1))
        .filter(|&t| valid(t) && valid(t + 1))
        .count();
    assert_eq!(steps.num_transitions(), want_transitions, "{}", s.id);
    assert!(want_transitions > 0);
    for rec in &steps.steps {
        let t = rec.t;
        let obs = &rec.obs;
        assert!(obs.features.iter().all(|v| v.is_finite()), "{} t={t}", s.id);
        // Ego speed is the logged SDC speed.
        let i = o.idx(sdc, t);
        let v = (o.vel_x[i] as f64).hypot(o.vel_y[i] as f64) as f32;
        assert!(
            (obs.key(EGO)[0] - v).abs() < 1e-5,
            "t={t}: {} vs {v}",
            obs.key(EGO)[0]
        );
        // Agents: as many as there are valid others, up to 16, all within sensor range.
        let others = (0..o.num_objects)
            .filter(|&j| j != sdc && o.valid[o.idx(j, t)])
            .count();
        let n_agents = obs.key_mask(AGENTS).iter().filter(|&&m| m > 0.5).count();
        assert_eq!(n_agents, others.min(NUM_AGENTS), "t={t}");
        let mut prev = 0.0;
        for r in 0..n_agents {
            let a = obs.row(AGENTS, r);
            let d = a[0].hypot(a[1]);
            assert!(d >= prev - 1e-3 && d < 500.0, "t={t} row {r}: {a:?}");
            assert!((a[4] * a[4] + a[5] * a[5] - 1.0).abs() < 1e-4);
            let sized = if sizes_positive {
                a[6] > 0.0 && a[7] > 0.0
            } else {
                a[6] >= 0.0 && a[7] >= 0.0
            };
            assert!(sized, "t={t} row {r}: box {a:?}");
            prev = d;
        }
        assert_eq!(
            obs.key_mask(MAP).iter().filter(|&&m| m > 0.5).count(),
            lanes.min(NUM_LANES)
        );
        // The nearest lane passes within a few metres of the SDC (it drives on the road).
        let l0 = obs.row(MAP, 0);
        let near = (0..10)
            .map(|k| l0[2 * k].hypot(l0[2 * k + 1]))
            .fold(f32::INFINITY, f32::min);
        assert!(
            near < 60.0,
            "t={t}: nearest lane's nearest resampled point {near} m"
        );
        // Goal: masked exactly where the log is invalid or past the end.
        for (k, dt) in [10, 20, 30, 40, 50].into_iter().enumerate() {
            assert_eq!(obs.is_valid(GOAL, k), valid(t + dt), "t={t} goal {k}");
        }
        if t >= 81 {
            assert_eq!(obs.key_mask(GOAL), &[0.0; 5], "t={t}");
        }
        let tl = obs.key(TRAFFIC_LIGHTS);
        assert!(
            tl == [0.0, 0.0] || (tl[0] == 1.0 && tl[1] > -1.0 && tl[1] <= 50.0),
            "t={t}: {tl:?}"
        );
        if let Some(tr) = &rec.transition {
            assert!(tr.action.accel.abs() <= 6.0 && tr.action.curvature.abs() <= 0.3);
            assert!(tr.reward.is_finite() && tr.components.iter().all(|c| c.is_finite()));
            // Progress is the only positive term.
            assert!(tr.components[1..].iter().all(|&c| c <= 0.0));
        }
        assert_eq!(&extract(&ctx, &view, t).unwrap(), obs);
    }
    let done: Vec<usize> = steps
        .steps
        .iter()
        .filter(|r| r.transition.as_ref().is_some_and(|x| x.done))
        .map(|r| r.t)
        .collect();
    assert_eq!(done.len(), 1);
}

#[test]
fn real_scenario_record_featurizes() {
    let Some(path) = common::shared_file("data/womd/motion_data_one_scenario.tfrecord") else {
        return;
    };
    let s = common::read_one(&path);
    assert_eq!(s.id, "637f20cafde22ff8");
    check_sane(&s, true);
    // The current step: the SDC moves, at least one agent and the full 64 lanes are present.
    let obs = extract(&SceneContext::new(&s).unwrap(), &LogView::new(&s), 10).unwrap();
    println!(
        "637f20cafde22ff8 t=10: ego speed {:.3} m/s, tl {:?}, goal {:?}",
        obs.key(EGO)[0],
        obs.key(TRAFFIC_LIGHTS),
        obs.key(GOAL)
    );
    assert_eq!(obs.key_mask(MAP), &[1.0; 64]);
}

#[test]
fn real_tf_example_record_featurizes() {
    let Some(path) = common::shared_file("data/womd/motion_data_one_example.tfrecord") else {
        return;
    };
    let s = common::read_one(&path);
    assert!(!s.has_lane_connectivity());
    check_sane(&s, true);
}

#[test]
fn real_records_build_a_store() {
    let (Some(a), Some(b)) = (
        common::shared_file("data/womd/motion_data_one_scenario.tfrecord"),
        common::shared_file("data/womd/motion_data_one_example.tfrecord"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let src = FileSource::new(vec![a, b], ReadOptions::default());
    let report = build_store(
        dir.path(),
        &src,
        &StoreConfig::default(),
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(report.complete);
    assert_eq!(
        src.take_reports().iter().map(|r| r.records_ok).sum::<u64>(),
        2
    );
    let ds = Dataset::open(dir.path()).unwrap();
    assert_eq!(ds.num_scenarios(), 2);
    let norm = ds.normalization();
    assert!(norm.mean.iter().chain(&norm.std).all(|v| v.is_finite()));
}

#[test]
fn the_seventy_real_scenes_featurize_as_the_two_records_do() {
    // Real maps, not synthetic ones: lane tokens near the SDC, signals mapped (3 scenes
    // carry them), goals masked where the log ends; the same checks as the two records.
    let Some(dir) = common::shared_file("data/womd-real") else {
        return;
    };
    let files = womd::expand_paths(&[dir.display().to_string()]).unwrap();
    let (mut n, mut unsized_tracks, mut tracks) = (0, 0, 0);
    for item in womd::read_scenarios(&files, ReadOptions::default()) {
        let (_, s) = item.unwrap();
        check_sane(&s, false);
        let o = &s.objects;
        tracks += o.num_objects;
        unsized_tracks += (0..o.num_objects)
            .filter(|&j| {
                (0..o.num_steps).any(|t| {
                    o.valid[o.idx(j, t)]
                        && (o.length[o.idx(j, t)] <= 0.0 || o.width[o.idx(j, t)] <= 0.0)
                })
            })
            .count();
        n += 1;
    }
    assert_eq!(n, 70);
    println!(
        "{unsized_tracks} of {tracks} tracks of the 70 real scenes have a zero length or width"
    );
}
