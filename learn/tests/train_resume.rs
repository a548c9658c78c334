//! A training run killed in the middle and started again ends with the same weights, curves
//! and best-validation selection as an uninterrupted run; runs trained side by side end with
//! the weights each gets alone.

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

/// `parallel_runs` changes libtorch's process-wide thread count while it runs, so this file's
/// tests, which compare weights bit for bit, run one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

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
    /// Selects the validation whose actor weights sum lowest (any function of the weights).
    fn selection_score(&self, values: &[f64]) -> Option<f64> {
        Some(values[0])
    }
}

/// Every tensor of a safetensors file, as bytes.
fn tensors(path: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    tch::Tensor::read_safetensors(path)
        .unwrap()
        .into_iter()
        .map(|(k, t)| {
            let mut bytes = vec![0u8; t.numel() * t.kind().elt_size_in_bytes()];
            t.copy_data_u8(&mut bytes, t.numel());
            (k, bytes)
        })
        .collect()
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
    let _one_at_a_time = serial();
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
    let read = |run: &str| tensors(&tmp.path().join(run).join("final.safetensors"));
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
    // The selection: the first validation with the lowest score, the same after the resume.
    let best =
        |run: &str| std::fs::read_to_string(tmp.path().join(run).join("best_validation.json"));
    let lowest = sums
        .iter()
        .zip(&updates)
        .min_by(|x, y| x.0 .1.total_cmp(&y.0 .1))
        .map(|(_, u)| u.1)
        .unwrap();
    let chosen: learn::train::BestValidation = serde_json::from_str(&best("a").unwrap()).unwrap();
    assert_eq!(chosen.updates as f64, lowest, "{sums:?}");
    assert_eq!(best("a").unwrap(), best("b").unwrap());
    let weights = |run: &str| tensors(&tmp.path().join(run).join("best_validation.safetensors"));
    assert!(
        weights("a") == weights("b"),
        "the resumed run selected other weights"
    );
    assert!(
        best("c").is_err(),
        "no selection without closed-loop validation"
    );
    let cc = std::fs::read_to_string(tmp.path().join("c/curves.csv")).unwrap();
    assert!(!cc.lines().next().unwrap().contains("val_cl_"), "{cc}");
    for png in ["curves_loss.png", "curves_q.png", "curves_bc.png"] {
        assert!(tmp.path().join("a").join(png).exists(), "{png}");
    }
}

#[test]
fn runs_side_by_side_end_as_each_does_alone() {
    let _one_at_a_time = serial();
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(&tmp.path().join("store"));
    let specs: Vec<TrainSpec> = [5, 6]
        .into_iter()
        .map(|seed| TrainSpec { seed, ..spec(9) })
        .collect();
    let mut alone = [tmp.path().join("alone")];
    learn::parallel_runs(&mut alone, |_, dir| run(&ds, dir, &specs[0], None));
    let mut side = [tmp.path().join("side-5"), tmp.path().join("side-6")];
    let outcomes = learn::parallel_runs(&mut side, |i, dir| run(&ds, dir, &specs[i], None));
    assert_eq!(outcomes, vec![Outcome::Finished; 2]);
    let fin = |dir: &Path| tensors(&dir.join("final.safetensors"));
    assert!(
        fin(&alone[0]) == fin(&side[0]),
        "a run beside another trained other weights"
    );
    assert!(
        fin(&side[0]) != fin(&side[1]),
        "the two seeds trained the same weights"
    );
    let curves = |dir: &Path| std::fs::read_to_string(dir.join("curves.csv")).unwrap();
    assert_eq!(curves(&alone[0]), curves(&side[0]));
    assert_eq!(
        tch::get_num_threads(),
        std::thread::available_parallelism().unwrap().get() as i32
    );
}

#[test]
fn a_run_with_another_spec_is_refused() {
    let _one_at_a_time = serial();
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
