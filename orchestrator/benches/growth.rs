//! How each pipeline stage's wall time, CPU time and peak memory grow with the corpus:
//! the shipped `orchestrator` binary, one process per stage, on synthetic corpora of 500,
//! 2,000 and 8,000 scenarios (GROWTH_SIZES overrides, comma-separated). Stages, in order,
//! all in one cache folder per size as `run-suite` uses it:
//!
//! - `synth`: `orchestrator synth` of the corpus;
//! - `featurize`: `orchestrator featurize` (the split, then the transition store);
//! - `split`: the same command again, the store cached: the split and the cache lookup;
//! - `score`: `orchestrator score --all` (scouts, every score family, the report);
//! - `train`: `orchestrator train` of CQL-H for 100 and for 400 updates; the row is the
//!   400-update run, and `per update` is the difference of the two over 300 updates;
//! - `evaluate`: `orchestrator eval` of that agent and the two reference drivers on a
//!   tenth of the corpus.
//!
//! Each process is reaped with `wait4`, which gives its own peak RSS and CPU time. Prints
//! a table, each figure against the smallest corpus, and the fitted exponent of each
//! stage (least squares of ln figure on ln scenarios); checks the streaming claim (peak
//! RSS of featurize and score at the largest size under 1.5× the next size) and prints
//! whether it holds. Writes growth-stages.csv, growth-data.csv (transitions, corpus and
//! store sizes) and the log-log figures growth-stages-{time,rss,anon}.png into GROWTH_OUT
//! (default: the work folder).
//!
//! Run: `cargo bench -p orchestrator --bench growth` (about 20 minutes on 2 cores; the
//! corpora take ≈ 0.75 MB per scenario under GROWTH_DIR, default target/growth).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

const BIN: &str = env!("CARGO_BIN_EXE_orchestrator");
const AGENT: &str = "CQL-H";
const SHORT_STEPS: u64 = 100;
const LONG_STEPS: u64 = 400;

/// quick's data, scouts and networks, one seed, no closed-loop validation during training;
/// `{name}`, `{scenarios}` (the synth section, unused beside `--data`) and `{steps}` are
/// filled in.
const CONFIG: &str = "name: {name}
seed: 0
seeds: 1
synth: { scenarios: {scenarios}, seed: 0, shard_size: 250 }
split: { eval_fraction: 0.1, max_eval: 100000, validation_fraction: 0.05 }
featurize: {}
scoring: {}
scouts:
  net: { embed_dim: 32, heads: 4, hidden: [128, 64], share_encoder: false }
  lr: 0.0003
  weight_decay: 0.00001
  batch_size: 256
  epochs: 6
  samples_per_scenario: 4
train:
  cql:
    net: { embed_dim: 32, heads: 4, hidden: [128, 128], share_encoder: false }
    steps: {steps}
    batch_size: 256
    actor_lr: 0.0001
    critic_lr: 0.0003
    weight_decay: 0.0
    gamma: 0.9
    tau: 0.005
    alpha: 2.0
    num_sampled_actions: 10
    policy_noise: 0.1
    grad_clip_norm: 1.0
    bc: true
    bc_lambda_start: 0.01
    bc_ramp_steps: 40
  log_every: 20
  validate_every: 100
  checkpoint_every: 100
  validation_transitions: 2048
  device: cpu
  validation_rollouts: 0
eval:
  sim_agents: log_replay
  batch_size: 64
  bootstrap_resamples: 200
  log_episodes: 0
";

/// One process's cost: wall time, and from `wait4` its CPU time and peak RSS; the peak of
/// its anonymous memory (heap, stacks) sampled from /proc every 10 ms. RSS also counts the
/// pages of mapped files (the store), which the kernel can drop and re-read under pressure;
/// anonymous memory is what has to fit.
#[derive(Debug, Clone, Copy)]
struct Cost {
    wall_s: f64,
    cpu_s: f64,
    peak_rss_mb: f64,
    peak_anon_mb: f64,
}

/// Samples `RssAnon` of process `pid` until `stop`; returns its peak in MB.
fn sample_anon(pid: u32, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<f64> {
    std::thread::spawn(move || {
        let path = format!("/proc/{pid}/status");
        let mut peak_kb = 0u64;
        while !stop.load(Ordering::Relaxed) {
            if let Ok(text) = std::fs::read_to_string(&path) {
                let anon = text.lines().find_map(|l| l.strip_prefix("RssAnon:"));
                if let Some(kb) =
                    anon.and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
                {
                    peak_kb = peak_kb.max(kb);
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        peak_kb as f64 / 1024.0
    })
}

/// Runs `orchestrator args…` with its output in `log`; fails on a non-zero exit.
fn run(args: &[String], log: &Path) -> std::io::Result<Cost> {
    let out = std::fs::File::create(log)?;
    let start = Instant::now();
    let child = Command::new(BIN)
        .args(args)
        .stdout(out.try_clone()?)
        .stderr(out)
        .stdin(Stdio::null())
        .spawn()?;
    let stop = Arc::new(AtomicBool::new(false));
    let anon = sample_anon(child.id(), Arc::clone(&stop));
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it for the child it reaps.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    if unsafe { libc::wait4(pid, &mut status, 0, &mut usage) } != pid {
        return Err(std::io::Error::last_os_error());
    }
    let wall_s = start.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let peak_anon_mb = anon.join().unwrap_or(0.0);
    if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        return Err(std::io::Error::other(format!(
            "`orchestrator {}` failed (status {status}); see {}",
            args.join(" "),
            log.display()
        )));
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Ok(Cost {
        wall_s,
        cpu_s: secs(usage.ru_utime) + secs(usage.ru_stime),
        // Linux reports ru_maxrss in KiB.
        peak_rss_mb: usage.ru_maxrss as f64 / 1024.0,
        peak_anon_mb,
    })
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// What a corpus puts on disk: its shards, and the transition store built from it.
#[derive(Debug, Clone, Copy)]
struct Footprint {
    corpus_mb: f64,
    store_mb: f64,
    transitions: u64,
}

/// Bytes of the files directly in `dir`.
fn folder_bytes(dir: &Path) -> std::io::Result<u64> {
    let mut total = 0;
    for entry in std::fs::read_dir(dir)? {
        let meta = entry?.metadata()?;
        if meta.is_file() {
            total += meta.len();
        }
    }
    Ok(total)
}

/// The store's size and its transitions (record bytes over the manifest's record size).
fn footprint(corpus: &Path, featurize_log: &Path) -> std::io::Result<Footprint> {
    let text = std::fs::read_to_string(featurize_log)?;
    let store = text
        .lines()
        .find_map(|l| l.strip_prefix("transition store in "))
        .map(|d| PathBuf::from(d.trim()))
        .ok_or_else(|| {
            std::io::Error::other(format!("no store folder in {}", featurize_log.display()))
        })?;
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(store.join("manifest.json"))?)
            .map_err(std::io::Error::other)?;
    let record_bytes = manifest["record_bytes"].as_u64().unwrap_or(1).max(1);
    let mut records = 0;
    for shard in manifest["shards"].as_array().into_iter().flatten() {
        if let Some(file) = shard["records_file"].as_str() {
            records += std::fs::metadata(store.join(file))?.len();
        }
    }
    let mb = |b: u64| b as f64 / 1e6;
    Ok(Footprint {
        corpus_mb: mb(folder_bytes(corpus)?),
        store_mb: mb(folder_bytes(&store)?),
        transitions: records / record_bytes,
    })
}

/// The stages' costs on a corpus of `scenarios`, in `dir`, and its disk footprint.
fn stages(scenarios: usize, dir: &Path) -> std::io::Result<(Vec<(&'static str, Cost)>, Footprint)> {
    std::fs::create_dir_all(dir)?;
    let corpus = dir.join("corpus");
    // The shards only: `synth` also writes its config, labels and report into the folder.
    let shards = corpus.join("synth.tfrecord-*").display().to_string();
    let work = dir.join("work");
    let config = |steps: u64| -> std::io::Result<String> {
        let path = dir.join(format!("growth-{steps}.yaml"));
        let text = CONFIG
            .replace("{name}", &format!("growth-{scenarios}"))
            .replace("{steps}", &steps.to_string())
            .replace("{scenarios}", &scenarios.to_string());
        std::fs::write(&path, text)?;
        Ok(path.display().to_string())
    };
    let (short, long) = (config(SHORT_STEPS)?, config(LONG_STEPS)?);
    let suite = |cfg: &str| {
        strings(&[
            "--config",
            cfg,
            "--data",
            &shards,
            "--work-dir",
            &work.display().to_string(),
        ])
    };
    let log = |name: &str| dir.join(format!("{name}.log"));
    let mut costs = Vec::new();
    let synth = strings(&[
        "synth",
        "--out",
        &corpus.display().to_string(),
        "--scenarios",
        &scenarios.to_string(),
    ]);
    costs.push(("synth", run(&synth, &log("synth"))?));
    let featurize = [vec!["featurize".to_string()], suite(&long)].concat();
    costs.push(("featurize", run(&featurize, &log("featurize"))?));
    let disk = footprint(&corpus, &log("featurize"))?;
    costs.push(("split", run(&featurize, &log("split"))?));
    let score = [strings(&["score", "--all"]), suite(&long)].concat();
    costs.push(("score", run(&score, &log("score"))?));
    let train = |cfg: &str| {
        [
            strings(&["train", "--agent", AGENT, "--seed", "0"]),
            suite(cfg),
        ]
        .concat()
    };
    let short_cost = run(&train(&short), &log("train-short"))?;
    let long_cost = run(&train(&long), &log("train"))?;
    costs.push(("train", long_cost));
    let per_update = |a: f64, b: f64| (b - a).max(0.0) / (LONG_STEPS - SHORT_STEPS) as f64;
    costs.push((
        "train per update",
        Cost {
            wall_s: per_update(short_cost.wall_s, long_cost.wall_s),
            cpu_s: per_update(short_cost.cpu_s, long_cost.cpu_s),
            peak_rss_mb: long_cost.peak_rss_mb,
            peak_anon_mb: long_cost.peak_anon_mb,
        },
    ));
    let run_dir = trained_folder(&log("train"))?;
    let eval = strings(&[
        "eval",
        "--agent",
        &format!("{AGENT}={run_dir}"),
        "--data",
        &shards,
        "--episodes",
        &(scenarios / 10).to_string(),
        "--out",
        &dir.join("eval").display().to_string(),
        "--config",
        &long,
        "--device",
        "cpu",
    ]);
    costs.push(("evaluate", run(&eval, &log("evaluate"))?));
    Ok((costs, disk))
}

/// The run folder `orchestrator train` printed ("trained NAME seed N: DIR").
fn trained_folder(log: &Path) -> std::io::Result<String> {
    let text = std::fs::read_to_string(log)?;
    text.lines()
        .rev()
        .find_map(|l| {
            l.strip_prefix("trained ")
                .and_then(|r| r.split_once(": "))
                .map(|(_, d)| d.trim().to_string())
        })
        .ok_or_else(|| std::io::Error::other(format!("no run folder in {}", log.display())))
}

fn exponent(points: &[(f64, f64)]) -> String {
    plot::log_log_slope(points).map_or("n/a".into(), |b| format!("{b:.2}"))
}

fn main() -> std::io::Result<()> {
    let sizes: Vec<usize> = std::env::var("GROWTH_SIZES")
        .unwrap_or_else(|_| "500,2000,8000".into())
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .expect("GROWTH_SIZES: comma-separated scenario counts")
        })
        .collect();
    let root = std::env::var_os("GROWTH_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/growth"));
    let out = std::env::var_os("GROWTH_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.clone());
    std::fs::create_dir_all(&out)?;
    let mut table: Vec<(usize, &'static str, Cost)> = Vec::new();
    let mut disks = Vec::new();
    for &n in &sizes {
        let started = Instant::now();
        let (costs, disk) = stages(n, &root.join(n.to_string()))?;
        for (stage, cost) in costs {
            table.push((n, stage, cost));
        }
        disks.push((n, disk));
        println!(
            "{n} scenarios: {:.1} min",
            started.elapsed().as_secs_f64() / 60.0
        );
    }
    let stage_names: Vec<&str> = table
        .iter()
        .filter(|r| r.0 == sizes[0])
        .map(|r| r.1)
        .collect();
    let mut csv = String::from("scenarios,stage,wall_s,cpu_s,peak_rss_mb,peak_anon_mb\n");
    println!(
        "{:<17} {:>9} {:>9} {:>9} {:>8} {:>8} {:>7} {:>7} {:>7} {:>7}",
        "stage",
        "scenarios",
        "wall s",
        "CPU s",
        "RSS MB",
        "anon MB",
        "÷ wall",
        "÷ CPU",
        "÷ RSS",
        "÷ anon"
    );
    for stage in &stage_names {
        let rows: Vec<_> = table.iter().filter(|r| r.1 == *stage).collect();
        let base = rows[0].2;
        for (n, _, c) in &rows {
            println!(
                "{stage:<17} {n:>9} {:>9.3} {:>9.3} {:>8.0} {:>8.0} {:>7.2} {:>7.2} {:>7.2} {:>7.2}",
                c.wall_s,
                c.cpu_s,
                c.peak_rss_mb,
                c.peak_anon_mb,
                c.wall_s / base.wall_s,
                c.cpu_s / base.cpu_s,
                c.peak_rss_mb / base.peak_rss_mb,
                c.peak_anon_mb / base.peak_anon_mb
            );
            let _ = writeln!(
                csv,
                "{n},{stage},{:.4},{:.4},{:.1},{:.1}",
                c.wall_s, c.cpu_s, c.peak_rss_mb, c.peak_anon_mb
            );
        }
    }
    println!("fitted exponents in scenarios (wall, CPU, peak RSS, peak anonymous):");
    let series = |f: fn(&Cost) -> f64| -> Vec<plot::Series> {
        stage_names
            .iter()
            .map(|stage| plot::Series {
                name: stage.to_string(),
                points: table
                    .iter()
                    .filter(|r| r.1 == *stage)
                    .map(|r| (r.0 as f64, f(&r.2)))
                    .collect(),
            })
            .collect()
    };
    let (wall, cpu) = (series(|c| c.wall_s), series(|c| c.cpu_s));
    let (rss, anon) = (series(|c| c.peak_rss_mb), series(|c| c.peak_anon_mb));
    for i in 0..stage_names.len() {
        println!(
            "  {:<17} {:>6} {:>6} {:>6} {:>6}",
            stage_names[i],
            exponent(&wall[i].points),
            exponent(&cpu[i].points),
            exponent(&rss[i].points),
            exponent(&anon[i].points)
        );
    }
    let mut data_csv = String::from("scenarios,transitions,corpus_mb,store_mb\n");
    println!(
        "{:>9} {:>12} {:>10} {:>10} {:>14} {:>14}",
        "scenarios", "transitions", "corpus MB", "store MB", "store MB / 1M", "anon MB / 1M"
    );
    for (n, d) in &disks {
        let per_million = |v: f64| v / (d.transitions as f64 / 1e6);
        let peak = table
            .iter()
            .filter(|r| r.0 == *n)
            .map(|r| r.2.peak_anon_mb)
            .fold(0.0, f64::max);
        println!(
            "{n:>9} {:>12} {:>10.0} {:>10.0} {:>14.0} {:>14.0}",
            d.transitions,
            d.corpus_mb,
            d.store_mb,
            per_million(d.store_mb),
            per_million(peak)
        );
        let _ = writeln!(
            data_csv,
            "{n},{},{:.1},{:.1}",
            d.transitions, d.corpus_mb, d.store_mb
        );
    }
    std::fs::write(out.join("growth-data.csv"), data_csv)?;
    if sizes.len() >= 2 {
        let (a, b) = (sizes[sizes.len() - 2], sizes[sizes.len() - 1]);
        for stage in ["featurize", "score"] {
            let at = |n: usize| {
                table
                    .iter()
                    .find(|r| r.0 == n && r.1 == stage)
                    .map(|r| r.2)
                    .expect("measured")
            };
            let (ca, cb) = (at(a), at(b));
            let rss = cb.peak_rss_mb / ca.peak_rss_mb;
            let anon = cb.peak_anon_mb / ca.peak_anon_mb;
            let wall = cb.wall_s / ca.wall_s;
            let ratio = b as f64 / a as f64;
            let linear = (0.875 * ratio)..=(1.125 * ratio);
            println!(
                "{stage} {a} → {b}: peak RSS ×{rss:.2}, anonymous ×{anon:.2} ({}), wall ×{wall:.2} ({})",
                if rss < 1.5 { "streams: RSS under 1.5×" } else { "DOES NOT stream: RSS 1.5× or more" },
                if linear.contains(&wall) { "linear" } else { "outside linear ± 12.5 %" }
            );
        }
    }
    std::fs::write(out.join("growth-stages.csv"), csv)?;
    let draw = |file: &str, title: &str, label: &str, s: &[plot::Series]| {
        plot::log_log(&out.join(file), title, "scenarios", label, s).map_err(std::io::Error::other)
    };
    draw(
        "growth-stages-time.png",
        "Stage wall time against corpus size",
        "wall s",
        &wall,
    )?;
    draw(
        "growth-stages-rss.png",
        "Stage peak RSS against corpus size",
        "peak RSS MB",
        &rss,
    )?;
    draw(
        "growth-stages-anon.png",
        "Stage peak anonymous memory against corpus size",
        "peak anonymous MB",
        &anon,
    )?;
    println!("wrote {}", out.join("growth-stages.csv").display());
    Ok(())
}
