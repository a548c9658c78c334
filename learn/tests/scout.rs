//! Scouts learn the expert's actions, and identical scouts agree exactly.

mod common;

use features::store::Dataset;
use learn::scout::{predict_transitions, train_scout, Scout};
use learn::ObsNormalizer;
use learn::ScoutConfig;
use tch::Device;

fn dataset(dir: &std::path::Path) -> Dataset {
    common::road_store(dir, 8, 6)
}

fn scout_normalizer(ds: &Dataset) -> ObsNormalizer {
    ObsNormalizer::from_stats(&ds.normalization(), Device::Cpu).unwrap()
}

#[test]
fn a_scout_fits_the_expert_and_keeps_its_best_epoch() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(tmp.path());
    let cfg = ScoutConfig {
        epochs: 6,
        samples_per_scenario: 40,
        batch_size: 64,
        ..ScoutConfig::smoke()
    };
    let (scout, log) = train_scout(
        &ds,
        &[0, 1, 2, 3, 4, 5],
        &[6, 7],
        &cfg,
        1,
        Device::Cpu,
        &|_| {},
    )
    .unwrap();
    assert_eq!(log.len(), 6);
    let held_out: Vec<usize> = [6usize, 7]
        .iter()
        .flat_map(|&s| ds.scenarios()[s].transitions.clone())
        .collect();
    let expert: Vec<[f32; 2]> = held_out
        .iter()
        .map(|&i| {
            let a = ds
                .read_transition(i, &mut Vec::new())
                .unwrap()
                .current
                .action();
            [a.accel, a.curvature]
        })
        .collect();
    let mse = |pred: &[[f32; 2]]| -> f64 {
        let per: f64 = pred
            .iter()
            .zip(&expert)
            .map(|(p, e)| {
                (((p[0] - e[0]) / 12.0).powi(2) + ((p[1] - e[1]) / 0.6).powi(2)) as f64 / 2.0
            })
            .sum();
        per / pred.len() as f64
    };
    let untrained = Scout::new(&cfg, 1, scout_normalizer(&ds), Device::Cpu);
    let before = mse(&predict_transitions(&untrained, &ds, &held_out, Device::Cpu).unwrap());
    let after = mse(&predict_transitions(&scout, &ds, &held_out, Device::Cpu).unwrap());
    assert!(
        after < 0.8 * before,
        "held-out MSE: untrained {before}, trained {after}"
    );
    let best = log.iter().map(|e| e.val_mse).fold(f64::INFINITY, f64::min);
    assert!(
        (after - best).abs() < 1e-4,
        "the kept weights are the best epoch's: {after} vs {best}"
    );
    assert!(log
        .iter()
        .all(|e| e.train_mse.is_finite() && e.val_mse.is_finite()));
}

#[test]
fn identically_seeded_scouts_predict_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(tmp.path());
    let cfg = ScoutConfig {
        epochs: 2,
        ..ScoutConfig::smoke()
    };
    let all: Vec<usize> = (0..ds.num_transitions()).collect();
    let (a, _) = train_scout(&ds, &[0, 1, 2], &[6], &cfg, 9, Device::Cpu, &|_| {}).unwrap();
    let (b, _) = train_scout(&ds, &[0, 1, 2], &[6], &cfg, 9, Device::Cpu, &|_| {}).unwrap();
    let pa = predict_transitions(&a, &ds, &all, Device::Cpu).unwrap();
    let pb = predict_transitions(&b, &ds, &all, Device::Cpu).unwrap();
    assert_eq!(pa.len(), ds.num_transitions());
    assert_eq!(pa, pb);
    assert!(
        pa.iter().all(|p| p[0].abs() <= 6.0 && p[1].abs() <= 0.3),
        "predictions lie in the action box"
    );
}
