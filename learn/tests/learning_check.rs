//! A learning check on the synthetic corpus: CQL+BC trained for a small schedule drives
//! closer to the expert on held-out scenarios than it did untrained, and its Q values stay
//! finite and bounded.

use std::sync::atomic::AtomicBool;

use features::sampler::{Sampler, UniformSampler};
use features::store::{build_store, Dataset, StoreConfig, VecSource};
use learn::train::{train, Outcome, TrainInputs, TrainSpec};
use learn::{CqlConfig, LearnError, Result};
use tch::Device;

#[test]
fn cql_bc_moves_towards_the_expert_on_held_out_synthetic_scenarios() {
    let tmp = tempfile::tempdir().unwrap();
    let synth_cfg = synth::SynthConfig {
        scenarios: 48,
        seed: 3,
        ..Default::default()
    };
    let scenarios: Vec<_> = (0..synth_cfg.scenarios)
        .map(|i| synth::generate_scenario(&synth_cfg, i).unwrap().scenario)
        .collect();
    let ids: Vec<String> = scenarios.iter().map(|s| s.id.clone()).collect();
    let train_ids = ids[..40].iter().cloned().collect();
    let cfg = StoreConfig {
        train_scenarios: Some(train_ids),
        ..Default::default()
    };
    let store = tmp.path().join("store");
    build_store(
        &store,
        &VecSource {
            units: vec![("u".into(), scenarios)],
        },
        &cfg,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let ds = Dataset::open(&store).unwrap();
    let train_scn = ds.train_scenarios();
    let held_out: Vec<usize> = (0..ds.num_scenarios())
        .filter(|s| !train_scn.contains(s))
        .collect();
    assert_eq!(held_out.len(), 8);

    let mut cql = CqlConfig::smoke();
    cql.steps = 300;
    cql.batch_size = 128;
    cql.actor_lr = 1e-3;
    // The paper's λ ramp spans 200k updates; over 300 updates λ stays near its start, so the
    // actor is mostly behaviour-cloned while the critic is still untrained.
    cql.bc_ramp_steps = 3000;
    let spec = TrainSpec {
        cql,
        seed: 1,
        log_every: 10,
        validate_every: 50,
        checkpoint_every: 1000,
        validation_transitions: 720,
    };
    let make = || -> Result<Box<dyn Sampler>> {
        Ok(Box::new(
            UniformSampler::new(&ds, &train_scn, 4)
                .map_err(|e| LearnError::Config(e.to_string()))?,
        ))
    };
    let stop = AtomicBool::new(false);
    let inputs = TrainInputs {
        dataset: &ds,
        validation_scenarios: &held_out,
        make_sampler: &make,
        device: Device::Cpu,
        progress: &|_| {},
        stop: &stop,
        closed_loop: None,
    };
    assert_eq!(
        train(&tmp.path().join("run"), &spec, &inputs).unwrap(),
        Outcome::Finished
    );

    let curves = std::fs::read_to_string(tmp.path().join("run/curves.csv")).unwrap();
    let header: Vec<&str> = curves.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = curves
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let val: Vec<f64> = rows
        .iter()
        .filter_map(|r| r[col("val_mse")].parse().ok())
        .collect();
    let (first, last) = (val[0], *val.last().unwrap());
    assert!(
        last < 0.7 * first,
        "held-out MSE against the expert: after 1 update {first}, after 300 {last}"
    );
    for r in &rows {
        for c in ["q_data", "q_policy", "critic_loss"] {
            let v: f64 = r[col(c)].parse().unwrap();
            assert!(
                v.is_finite() && v.abs() < 100.0,
                "{c} = {v} at step {}",
                r[0]
            );
        }
    }
}
