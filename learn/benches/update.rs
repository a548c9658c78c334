//! CQL updates per second in tch against the PyTorch reference of the same network and update
//! (`learn/reference/cql_reference.py bench`), same preset, batch size and thread count, in one run.
//!
//!     cargo bench -p learn --bench update [-- PRESET BATCH UPDATES]
//!
//! Defaults: preset `paper`, batch 512, 10 timed updates after 2 warm-up updates.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use learn::{Batch, Cql, CqlConfig, ObsShape};
use tch::Device;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let preset = args.first().cloned().unwrap_or_else(|| "paper".into());
    let batch: i64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(512);
    let updates: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let device = learn::device::select("auto").expect("device");
    let mut config = CqlConfig::preset(&preset).expect("preset");
    config.batch_size = batch as usize;
    let shape = ObsShape::default();
    println!(
        "preset {preset}, batch {batch}, {updates} timed updates, device {}",
        learn::device::describe(device)
    );

    tch::manual_seed(0);
    let data = Batch::random(batch, &shape, device);
    let mut agent = Cql::new(config.clone(), shape, 0, device).expect("agent");
    for _ in 0..2 {
        agent.update(&data).expect("update");
    }
    sync(device);
    let start = Instant::now();
    for _ in 0..updates {
        agent.update(&data).expect("update");
    }
    sync(device);
    let tch_rate = updates as f64 / start.elapsed().as_secs_f64();
    println!("tch:     {tch_rate:8.2} updates/s");

    if device != Device::Cpu {
        println!("PyTorch reference: CPU only; compare on a CPU run");
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .canonicalize()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let python = std::env::var_os("LEARN_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let cfg_path = std::env::temp_dir().join(format!("learn-bench-{}.json", std::process::id()));
    std::fs::write(&cfg_path, serde_json::to_string(&config).unwrap()).unwrap();
    let out = Command::new(&python)
        .arg(root.join("learn/reference/cql_reference.py"))
        .args(["bench", "--config"])
        .arg(&cfg_path)
        .args([
            "--batch-size",
            &batch.to_string(),
            "--updates",
            &updates.to_string(),
        ])
        .env("OMP_NUM_THREADS", tch::get_num_threads().to_string())
        .output();
    let _ = std::fs::remove_file(&cfg_path);
    match out {
        Ok(o) if o.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("reference output");
            let py_rate = v["updates_per_s"].as_f64().unwrap();
            println!(
                "PyTorch: {py_rate:8.2} updates/s (torch {}, {} threads)",
                v["torch"], v["threads"]
            );
            println!("ratio tch / PyTorch: {:.2}", tch_rate / py_rate);
        }
        Ok(o) => println!(
            "PyTorch reference failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => println!("PyTorch reference not run ({}): {e}", python.display()),
    }
}

fn sync(device: Device) {
    if let Device::Cuda(i) = device {
        tch::Cuda::synchronize(i as i64);
    }
}
