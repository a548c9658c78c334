//! One CQL update in tch against the independent PyTorch reference
//! (`learn/reference/cql_reference.py`): same initial weights, same batch, same noise.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

use learn::{Batch, Cql, CqlConfig, ObsShape, UpdateNoise};
use tch::{Device, Tensor};

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The project venv's Python with torch and safetensors, or `LEARN_PYTHON`.
fn reference_python() -> Option<PathBuf> {
    let python = std::env::var_os("LEARN_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv/bin/python"));
    let ok = Command::new(&python)
        .args(["-c", "import torch, safetensors"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    ok.then_some(python)
}

fn batch_tensors(batch: &Batch, noise: &UpdateNoise) -> Vec<(String, Tensor)> {
    let mut out = Vec::new();
    for (prefix, obs) in [("obs", &batch.obs), ("next_obs", &batch.next_obs)] {
        for (name, t) in obs.named() {
            out.push((format!("{prefix}.{name}"), t.shallow_clone()));
        }
    }
    out.push(("action".into(), batch.action.shallow_clone()));
    out.push(("reward".into(), batch.reward.shallow_clone()));
    out.push(("done".into(), batch.done.shallow_clone()));
    out.push(("noise.uniform".into(), noise.uniform.shallow_clone()));
    out.push(("noise.gaussian".into(), noise.gaussian.shallow_clone()));
    out
}

/// The cases draw their weights and batches from libtorch's one global generator, so they
/// run one at a time: each case then sees the same numbers on every run.
static GLOBAL_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn run_case(name: &str, config: CqlConfig) {
    let _serial = GLOBAL_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let Some(python) = reference_python() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have the project venv with torch (scripts/setup.sh)"
        );
        eprintln!("SKIPPED {name}: no Python with torch and safetensors (run scripts/setup.sh or set LEARN_PYTHON)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("learn-ref-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shape = ObsShape::default();
    let mut agent = Cql::new(config.clone(), shape, 11, Device::Cpu).unwrap();
    tch::manual_seed(3);
    let batch = Batch::random(64, &shape, Device::Cpu);
    let noise = UpdateNoise::for_step(11, 0, 64, config.num_sampled_actions, Device::Cpu);
    agent.save(&dir.join("state.safetensors")).unwrap();
    Tensor::write_safetensors(
        &batch_tensors(&batch, &noise),
        dir.join("batch.safetensors"),
    )
    .unwrap();
    std::fs::write(
        dir.join("config.json"),
        serde_json::to_string(&config).unwrap(),
    )
    .unwrap();

    let log = agent.update_with_noise(&batch, &noise).unwrap();

    let script = workspace_root().join("learn/reference/cql_reference.py");
    let status = Command::new(&python)
        .arg(&script)
        .args(["update", "--state"])
        .arg(dir.join("state.safetensors"))
        .arg("--batch")
        .arg(dir.join("batch.safetensors"))
        .arg("--config")
        .arg(dir.join("config.json"))
        .arg("--out")
        .arg(dir.join("out.safetensors"))
        .status()
        .unwrap();
    assert!(status.success(), "reference script failed");
    let reference: HashMap<String, Tensor> = Tensor::read_safetensors(dir.join("out.safetensors"))
        .unwrap()
        .into_iter()
        .collect();

    for (key, ours) in [
        ("critic_loss", log.critic_loss),
        ("td_loss", log.td_loss),
        ("cql_loss", log.cql_loss),
        ("actor_loss", log.actor_loss),
        ("q_policy", log.q_policy),
        ("bc_mse", log.bc_mse),
    ] {
        let theirs = reference[&format!("loss.{key}")].double_value(&[0]);
        let tol = 1e-5 * theirs.abs().max(1.0);
        assert!(
            (ours - theirs).abs() <= tol,
            "{name}: loss {key}: tch {ours} vs PyTorch {theirs}"
        );
    }
    let mut compared = 0;
    let mut worst = 0f64;
    for (key, ours) in agent.state_tensors() {
        let Some(theirs) = reference.get(&key) else {
            continue;
        };
        assert_eq!(ours.size(), theirs.size(), "{key}");
        let diff = (&ours - theirs).abs().max().double_value(&[]);
        worst = worst.max(diff);
        // One AdamW step moves a weight by about lr; agreement far below lr means the same step.
        // The attention key bias adds the same logit to every key, so softmax cancels it and its
        // true gradient is zero: AdamW normalises the float round-off left there to about ±lr.
        let tol = if key.ends_with("attention.k.bias") {
            2.0 * config.actor_lr.max(config.critic_lr)
        } else {
            2e-6
        };
        assert!(diff <= tol, "{name}: parameter {key} differs by {diff}");
        compared += 1;
    }
    let expected = agent
        .state_tensors()
        .iter()
        .filter(|(k, _)| {
            ["actor.", "critic.", "target."]
                .iter()
                .any(|p| k.starts_with(p))
        })
        .count();
    assert_eq!(compared, expected, "every weight is compared");
    eprintln!("{name}: {compared} tensors agree, worst |Δ| = {worst:e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_update_matches_pytorch_with_bc() {
    let mut config = CqlConfig::smoke();
    config.actor_lr = 1e-3;
    config.critic_lr = 1e-3;
    run_case("bc", config);
}

#[test]
fn one_update_matches_pytorch_without_bc_and_with_weight_decay() {
    let mut config = CqlConfig::smoke();
    config.bc = false;
    config.weight_decay = 0.01;
    config.grad_clip_norm = 0.05;
    run_case("nobc", config);
}
