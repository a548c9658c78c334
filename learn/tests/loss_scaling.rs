//! The loss scaler that mixed precision uses on CUDA, exercised on the CPU in float32
//! (autocast itself needs a GPU): scaling by a power of two must leave an update unchanged,
//! and an overflowing gradient must skip the optimizer steps (the halving is a unit test in
//! `learn::amp`).

use learn::amp::LossScaler;
use learn::{Batch, Cql, CqlConfig, ObsShape};
use tch::{Device, Tensor};

fn agent(seed: u64) -> Cql {
    let mut cfg = CqlConfig::smoke();
    cfg.batch_size = 32;
    Cql::new(cfg, ObsShape::default(), seed, Device::Cpu).unwrap()
}

/// A second agent with the first one's exact state (tests run in parallel and share
/// libtorch's global generator, so building two agents from one seed is not enough).
fn twin(of: &Cql) -> Cql {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent.safetensors");
    of.save(&path).unwrap();
    let mut twin = agent(of.seed);
    twin.load(&path).unwrap();
    twin
}

fn weights(agent: &Cql) -> Vec<(String, Tensor)> {
    agent
        .state_tensors()
        .into_iter()
        .filter(|(n, _)| n.starts_with("actor.") || n.starts_with("critic."))
        .map(|(n, t)| (n, t.copy()))
        .collect()
}

fn max_difference(a: &[(String, Tensor)], b: &[(String, Tensor)]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|((na, ta), (nb, tb))| {
            assert_eq!(na, nb);
            (ta - tb).abs().max().double_value(&[])
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_power_of_two_loss_scale_leaves_the_update_unchanged() {
    tch::manual_seed(11);
    let batch = Batch::random(32, &ObsShape::default(), Device::Cpu);
    let mut plain = agent(4);
    let mut scaled = twin(&plain);
    scaled.scaler = LossScaler::new(true);
    for _ in 0..3 {
        let a = plain.update(&batch).unwrap();
        let b = scaled.update(&batch).unwrap();
        assert_eq!(a.critic_loss, b.critic_loss);
        assert_eq!(a.actor_loss, b.actor_loss);
    }
    let diff = max_difference(&weights(&plain), &weights(&scaled));
    assert!(diff <= 1e-7, "weights differ by {diff}");
    assert_eq!(scaled.scaler.good_steps, 3);
}

#[test]
fn an_overflowing_gradient_skips_both_optimizer_steps() {
    tch::manual_seed(12);
    let batch = Batch::random(32, &ObsShape::default(), Device::Cpu);
    let mut a = agent(5);
    a.scaler = LossScaler::new(true);
    // An infinite scale makes every scaled gradient non-finite, in both steps.
    a.scaler.scale = f64::INFINITY;
    a.scaler.good_steps = 7;
    let before = weights(&a);
    a.update(&batch).unwrap();
    assert_eq!(max_difference(&before, &weights(&a)), 0.0);
    assert_eq!(
        a.scaler.good_steps, 0,
        "an overflow restarts the growth count"
    );
    // With a sane scale the next update moves the weights again.
    a.scaler.scale = 1024.0;
    a.update(&batch).unwrap();
    assert!(max_difference(&before, &weights(&a)) > 0.0);
}
