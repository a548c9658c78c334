//! CQL updates per second in tch against the PyTorch reference of the same network and update
//! (`learn/reference/cql_reference.py bench`), same preset, batch size and thread count, in one run.
//!
//!     cargo bench -p learn --bench update [-- PRESET BATCH UPDATES ROUNDS]
//!
//! Defaults: preset `paper`, batch 512, 3 rounds of 10 timed updates after 2 warm-up updates;
//! the rounds alternate between tch and PyTorch and the best round of each is compared.
//! PyTorch runs twice a round: with its attention as written, and with the attention factored
//! as the tch encoder computes it (the same function; the ratio against that form is the
//! implementation's own share of the speed-up).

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
    let rounds: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    // As in training runs (the reference subprocess inherits it).
    learn::device::reproducible_math();
    let device = learn::device::select(learn::device::DeviceChoice::Auto).expect("device");
    let mut config = CqlConfig::preset(&preset).expect("preset");
    config.batch_size = batch as usize;
    let shape = ObsShape::default();
    println!(
        "preset {preset}, batch {batch}, {rounds} rounds of {updates} timed updates, device {}",
        learn::device::describe(device)
    );

    tch::manual_seed(0);
    let data = Batch::random(batch, &shape, device);
    let mut agent = Cql::new(config.clone(), shape, 0, device).expect("agent");
    for _ in 0..2 {
        agent.update(&data).expect("update");
    }
    let reference = (device == Device::Cpu).then(|| Reference::new(&config));
    if reference.is_none() {
        println!("PyTorch reference: CPU only; compare on a CPU run");
    }
    // Rounds alternate between tch and the two reference forms so that all see the same
    // machine load; the best round of each is the figure least disturbed by other processes.
    // Per CPU-second (process CPU time, all threads) is the figure to read on a shared machine.
    let mut best_tch = Rates::default();
    let mut best_py = [Rates::default(); ATTENTION_FORMS.len()];
    for round in 0..rounds {
        sync(device);
        let (start, cpu_start) = (Instant::now(), process_cpu_seconds());
        for _ in 0..updates {
            agent.update(&data).expect("update");
        }
        sync(device);
        let tch = Rates {
            wall: updates as f64 / start.elapsed().as_secs_f64(),
            cpu: updates as f64 / (process_cpu_seconds() - cpu_start),
        };
        best_tch = best_tch.best(tch);
        println!("round {round}: tch {}", tch.show());
        let Some(reference) = &reference else {
            continue;
        };
        for (form, best) in ATTENTION_FORMS.iter().zip(&mut best_py) {
            match reference.run(batch, updates, form) {
                Ok(py) => {
                    *best = best.best(py);
                    println!(
                        "round {round}: PyTorch ({form} attention) {}, tch ÷ it {:.2} wall, {:.2} CPU",
                        py.show(),
                        tch.wall / py.wall,
                        tch.cpu / py.cpu
                    );
                }
                Err(e) => println!("round {round}: PyTorch ({form} attention) failed: {e}"),
            }
        }
    }
    println!("tch (best round):     {}", best_tch.show());
    let threads = reference.as_ref().map(|r| r.describe()).unwrap_or_default();
    for (form, best) in ATTENTION_FORMS.iter().zip(&best_py) {
        if best.wall > 0.0 {
            println!(
                "PyTorch, {form} attention (best round): {} ({threads})",
                best.show()
            );
            println!(
                "ratio tch / PyTorch ({form}): {:.2} (wall), {:.2} (per CPU-second)",
                best_tch.wall / best.wall,
                best_tch.cpu / best.cpu
            );
        }
    }
}

/// The reference's attention forms: as written (every token projected), and factored onto
/// the query as the tch encoder computes it — the like-for-like comparison.
const ATTENTION_FORMS: [&str; 2] = ["textbook", "factored"];

/// Updates per wall second and per CPU-second of the process.
#[derive(Debug, Clone, Copy, Default)]
struct Rates {
    wall: f64,
    cpu: f64,
}

impl Rates {
    fn best(self, other: Rates) -> Rates {
        Rates {
            wall: self.wall.max(other.wall),
            cpu: self.cpu.max(other.cpu),
        }
    }
    fn show(&self) -> String {
        format!("{:7.2} updates/s ({:7.2} per CPU-s)", self.wall, self.cpu)
    }
}

fn process_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The PyTorch reference's own bench loop, run in a subprocess with the same config and threads.
struct Reference {
    python: PathBuf,
    script: PathBuf,
    config_path: PathBuf,
    described: std::cell::RefCell<String>,
}

impl Reference {
    fn new(config: &CqlConfig) -> Self {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .canonicalize()
            .unwrap()
            .parent()
            .unwrap()
            .to_path_buf();
        let python = std::env::var_os("LEARN_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join(".venv/bin/python"));
        let config_path =
            std::env::temp_dir().join(format!("learn-bench-{}.json", std::process::id()));
        std::fs::write(&config_path, serde_json::to_string(config).unwrap()).unwrap();
        Self {
            python,
            script: root.join("learn/reference/cql_reference.py"),
            config_path,
            described: Default::default(),
        }
    }

    fn run(&self, batch: i64, updates: usize, attention: &str) -> Result<Rates, String> {
        let out = Command::new(&self.python)
            .arg(&self.script)
            .args(["bench", "--config"])
            .arg(&self.config_path)
            .args([
                "--batch-size",
                &batch.to_string(),
                "--updates",
                &updates.to_string(),
                "--attention",
                attention,
            ])
            .env("OMP_NUM_THREADS", tch::get_num_threads().to_string())
            .output()
            .map_err(|e| format!("{} not run: {e}", self.python.display()))?;
        if !out.status.success() {
            return Err(String::from_utf8_lossy(&out.stderr).into_owned());
        }
        let v: serde_json::Value =
            serde_json::from_slice(&out.stdout).map_err(|e| format!("reference output: {e}"))?;
        let wall = v["updates_per_s"].as_f64().ok_or("no updates_per_s")?;
        let cpu = v["updates_per_cpu_s"]
            .as_f64()
            .ok_or("no updates_per_cpu_s")?;
        *self.described.borrow_mut() = format!("torch {}, {} threads", v["torch"], v["threads"]);
        Ok(Rates { wall, cpu })
    }

    fn describe(&self) -> String {
        self.described.borrow().clone()
    }
}

impl Drop for Reference {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.config_path);
    }
}

fn sync(device: Device) {
    if let Device::Cuda(i) = device {
        tch::Cuda::synchronize(i as i64);
    }
}
