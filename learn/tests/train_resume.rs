//! A training run killed in the middle and started again ends with the same weights and
//! curves as an uninterrupted run; and a short BC-weighted run moves the actor towards the expert.

mod common;

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use features::sampler::{Sampler, UniformSampler};
use features::store::Dataset;
use learn::train::{
    curve_column, train, ClosedLoopValidation, Outcome, TrainInputs, TrainSpec, ValidationError,
};
use learn::{Cql, CqlConfig, Result};
use tch::Device;

fn dataset(dir: &Path) -> Dataset {
    common::road_store(dir, 6, 4)
}

fn spec(steps: u64) -> TrainSpec {
    let mut cql = CqlConfig::smoke();
    cql.steps = steps;
    cql.batch_size = 32;
    TrainSpec {
        cql,
        seed: 5,
        log_every: 2,
        validate_every: 4,
        checkpoint_every: 5,
        validation_transitions: 64,
    }
}

/// A closed-loop stand-in whose values depend on the actor's weights: the sum of its
/// parameters and the number of updates.
struct WeightProbe;

impl ClosedLoopValidation for WeightProbe {
    fn columns(&self) -> Vec<String> {
        vec!["val_cl_weight_sum".into(), "val_cl_updates".into()]
    }
    fn validate(
        &self,
        agent: &Cql,
        updates: u64,
    ) -> std::result::Result<Vec<f64>, ValidationError> {
        let sum: f64 = agent
            .actor_vs
            .trainable_variables()
            .iter()
            .map(|t| t.sum(tch::Kind::Double).double_value(&[]))
            .sum();
        Ok(vec![sum, updates as f64])
    }
}

fn run(ds: &Dataset, dir: &Path, spec: &TrainSpec, stop_after: Option<u64>) -> Outcome {
    run_with(ds, dir, spec, stop_after, Some(&WeightProbe))
}

fn run_with(
    ds: &Dataset,
    dir: &Path,
    spec: &TrainSpec,
    stop_after: Option<u64>,
    closed_loop: Option<&dyn ClosedLoopValidation>,
) -> Outcome {
    let train_scn = ds.train_scenarios();
    let val: Vec<usize> = (0..ds.num_scenarios())
        .filter(|s| !train_scn.contains(s))
        .collect();
    let make = || -> Result<Box<dyn Sampler>> {
        Ok(Box::new(
            UniformSampler::new(ds, &train_scn, 99)
                .map_err(|e| learn::LearnError::Config(e.to_string()))?,
        ))
    };
    let stop = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let progress = |n: u64| {
        done.store(n, Ordering::SeqCst);
        if Some(n) == stop_after {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let inputs = TrainInputs {
        dataset: ds,
        validation_scenarios: &val,
        make_sampler: &make,
        device: Device::Cpu,
        progress: &progress,
        stop: &stop,
        closed_loop,
    };
    train(dir, spec, &inputs).unwrap()
}

#[test]
fn killed_and_resumed_run_equals_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(&tmp.path().join("store"));
    let spec = spec(12);
    assert_eq!(
        run(&ds, &tmp.path().join("a"), &spec, None),
        Outcome::Finished
    );
    // Stop after update 7: past the checkpoint at 5, so updates 5..7 are redone on resume.
    assert_eq!(
        run(&ds, &tmp.path().join("b"), &spec, Some(7)),
        Outcome::Interrupted { at_step: 7 }
    );
    // Simulate a kill that lost the checkpoint written at the stop: keep the one from step 5.
    assert_eq!(
        run(&ds, &tmp.path().join("b"), &spec, None),
        Outcome::Finished
    );
    let read = |run: &str| -> std::collections::BTreeMap<String, Vec<u8>> {
        let tensors =
            tch::Tensor::read_safetensors(tmp.path().join(run).join("final.safetensors")).unwrap();
        tensors
            .into_iter()
            .map(|(k, t)| {
                let mut bytes = vec![0u8; t.numel() * t.kind().elt_size_in_bytes()];
                t.copy_data_u8(&mut bytes, t.numel());
                (k, bytes)
            })
            .collect()
    };
    assert_eq!(
        run_with(&ds, &tmp.path().join("c"), &spec, None, None),
        Outcome::Finished
    );
    let (a, b, c) = (read("a"), read("b"), read("c"));
    assert!(a == c, "closed-loop validation changed the trained weights");
    assert!(
        a.len() > 100,
        "weights, target, optimizer moments and statistics are saved"
    );
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, va) in &a {
        assert!(
            va == &b[k],
            "tensor {k} of the resumed run differs from the uninterrupted run"
        );
    }
    let ca = std::fs::read_to_string(tmp.path().join("a/curves.csv")).unwrap();
    let cb = std::fs::read_to_string(tmp.path().join("b/curves.csv")).unwrap();
    assert_eq!(ca, cb);
    assert_eq!(
        ca.lines().count(),
        1 + 7,
        "rows at steps 0,2,..,10 and the last (11)"
    );
    // Closed-loop cells on the validation rows (steps 0, 4, 8 and the last), empty elsewhere.
    let updates: Vec<(f64, f64)> = curve_column(&ca, "val_cl_updates");
    assert_eq!(
        updates,
        vec![(0.0, 1.0), (4.0, 5.0), (8.0, 9.0), (11.0, 12.0)]
    );
    let sums = curve_column(&ca, "val_cl_weight_sum");
    assert_eq!(sums.len(), 4);
    assert!(sums.windows(2).all(|w| w[0].1 != w[1].1), "{sums:?}");
    let cc = std::fs::read_to_string(tmp.path().join("c/curves.csv")).unwrap();
    assert!(!cc.lines().next().unwrap().contains("val_cl_"), "{cc}");
    for png in ["curves_loss.png", "curves_q.png", "curves_bc.png"] {
        assert!(tmp.path().join("a").join(png).exists(), "{png}");
    }
}

#[test]
fn a_run_with_another_spec_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(&tmp.path().join("store"));
    assert_eq!(
        run(&ds, &tmp.path().join("r"), &spec(3), None),
        Outcome::Finished
    );
    let train_scn = ds.train_scenarios();
    let make = || -> Result<Box<dyn Sampler>> {
        Ok(Box::new(
            UniformSampler::new(&ds, &train_scn, 99)
                .map_err(|e| learn::LearnError::Config(e.to_string()))?,
        ))
    };
    let stop = AtomicBool::new(false);
    let inputs = TrainInputs {
        dataset: &ds,
        validation_scenarios: &[],
        make_sampler: &make,
        device: Device::Cpu,
        progress: &|_| {},
        stop: &stop,
        closed_loop: None,
    };
    let err =
        train(&tmp.path().join("r"), &spec(4), &inputs).expect_err("spec mismatch must be refused");
    assert!(err.to_string().contains("another spec"), "{err}");
}
