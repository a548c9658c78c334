//! A small feature store of seeded road scenes for the learner's tests.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use features::store::{build_store, Dataset, StoreConfig, VecSource};
use features::testing::road_scene;

/// `n` road scenes `s0..`, the first `train` of them training scenarios.
pub fn road_store(dir: &Path, n: u64, train: u64) -> Dataset {
    let scenarios = (0..n)
        .map(|k| road_scene(&format!("s{k}"), k, 3 + k as usize, 2, 0))
        .collect();
    let train_ids = (0..train).map(|k| format!("s{k}")).collect();
    let cfg = StoreConfig {
        train_scenarios: Some(train_ids),
        ..Default::default()
    };
    build_store(
        dir,
        &VecSource {
            units: vec![("u".into(), scenarios)],
        },
        &cfg,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    Dataset::open(dir).unwrap()
}
