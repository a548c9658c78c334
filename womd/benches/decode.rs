//! Decode throughput on the real WOMD records, single thread, in scenarios/s and MB/s
//! per core, each as a ratio to the ceiling measured in the same run: `memcpy` of the
//! record file's bytes (and `fs::read` of the file from the page cache beside it).
//! Scenario record: framing + CRCs, prost's message tree alone, the prost reference
//! path (tree + conversion), the default wire decoder, and the reader end to end.
//! tf.Example record: prost, prost + conversion, reader end to end.
//! Run: `cargo bench -p womd --bench decode`. Skips with a message when the shared
//! records are absent.

use std::hint::black_box;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use prost::Message;
use womd::{decode, proto, read_scenarios, ReadMode, ReadOptions, TfRecordReader};

const MIN_TIME: Duration = Duration::from_millis(1500);
const BATCH_TIME: Duration = Duration::from_millis(250);

/// Nanoseconds this thread has spent on a CPU (Linux `schedstat`), if available.
/// Reported beside wall time because the benchmark machine may be shared: on-CPU
/// time leaves out the time the thread sat preempted.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Per-call seconds of one stage: wall clock, and on-CPU when known (medians over
/// batches), plus the fastest batch's on-CPU time.
#[derive(Clone, Copy)]
struct Timing {
    wall: f64,
    cpu: Option<f64>,
    cpu_min: Option<f64>,
}

impl Timing {
    /// Median on-CPU seconds when known, else wall.
    fn best(self) -> f64 {
        self.cpu.unwrap_or(self.wall)
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `f` in batches of about `BATCH_TIME` until `MIN_TIME` has passed; per-call
/// times are taken per batch, and the median batch is reported (the machine is shared,
/// so single batches can be slowed by neighbours).
fn time(mut f: impl FnMut()) -> Timing {
    f(); // warm-up
    let t0 = Instant::now();
    f();
    let per_batch =
        (BATCH_TIME.as_secs_f64() / t0.elapsed().as_secs_f64().max(1e-9)).clamp(1.0, 1e6) as u64;
    let start = Instant::now();
    let (mut walls, mut cpus) = (Vec::new(), Vec::new());
    while walls.len() < 7 || start.elapsed() < MIN_TIME {
        let c0 = thread_cpu_ns();
        let w0 = Instant::now();
        for _ in 0..per_batch {
            f();
        }
        walls.push(w0.elapsed().as_secs_f64() / per_batch as f64);
        if let (Some(a), Some(b)) = (c0, thread_cpu_ns()) {
            cpus.push(b.saturating_sub(a) as f64 * 1e-9 / per_batch as f64);
        }
    }
    let known = cpus.len() == walls.len();
    Timing {
        wall: median(walls),
        cpu: known.then(|| median(cpus.clone())),
        cpu_min: known.then(|| cpus.iter().copied().fold(f64::INFINITY, f64::min)),
    }
}

/// Re-encodes the record with only some parts kept, to time the decoder per part.
fn part_payload(full: &proto::Scenario, keep: &str) -> Vec<u8> {
    let mut p = full.clone();
    if keep != "tracks" {
        p.tracks.clear();
        p.tracks_to_predict.clear();
        p.objects_of_interest.clear();
        p.sdc_track_index = None;
    }
    if keep != "map features" {
        p.map_features.clear();
    }
    if keep != "signals" {
        p.dynamic_map_states.clear();
    }
    p.encode_to_vec()
}

fn shared_dir() -> PathBuf {
    match std::env::var_os("WOMD_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
    }
}

fn bench_file(path: &Path) {
    let bytes = std::fs::read(path).expect("read record file");
    let mb = bytes.len() as f64 / 1e6;
    let len = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let payload = bytes[12..12 + len].to_vec();
    let loc = womd::RecordLocation::memory(0);
    let kind = decode::detect_payload(&payload).expect("known payload");
    println!("\n{} ({:?}, {:.3} MB, 1 record)", path.display(), kind, mb);

    let mut dst = vec![0u8; bytes.len()];
    let t_copy = time(|| {
        dst.copy_from_slice(black_box(&bytes));
        black_box(&dst);
    });
    let t_read = time(|| {
        black_box(std::fs::read(path).expect("read"));
    });
    let mut buf = Vec::new();
    let t_frame = time(|| {
        let mut r = TfRecordReader::new(Cursor::new(black_box(&bytes[..])), path, ReadMode::Strict);
        while r.read_next(&mut buf).expect("frame").is_some() {}
        black_box(&buf);
    });
    let t_frame_file = time(|| {
        let mut r = TfRecordReader::open(path, ReadMode::Strict).expect("open");
        while r.read_next(&mut buf).expect("frame").is_some() {}
        black_box(&buf);
    });
    let t_prost_tree = time(|| match kind {
        womd::Payload::Scenario => {
            black_box(proto::Scenario::decode(black_box(&payload[..])).expect("decode"));
        }
        womd::Payload::TfExample => {
            black_box(proto::Example::decode(black_box(&payload[..])).expect("decode"));
        }
    });
    let files = [path.to_path_buf()];
    let t_full = time(|| {
        for item in read_scenarios(&files, ReadOptions::default()) {
            black_box(item.expect("scenario"));
        }
    });
    let rows = vec![
        ("memcpy of the file bytes (ceiling)", t_copy),
        ("fs::read of the file (page cache)", t_read),
        ("framing + both CRC32C checks (memory)", t_frame),
        ("open + framing + CRC from the file", t_frame_file),
    ];
    // (name, timing, MB the stage handles); ratios compare throughput with memcpy's.
    let mut rows: Vec<(String, Timing, f64)> = rows
        .into_iter()
        .map(|(n, t)| (n.to_string(), t, mb))
        .collect();
    let mut t_wire_full = None;
    match kind {
        womd::Payload::Scenario => {
            let t_prost = time(|| {
                black_box(
                    decode::decode_scenario_prost(black_box(&payload), &loc).expect("decode"),
                );
            });
            let t_wire = time(|| {
                black_box(
                    decode::decode_scenario_proto(black_box(&payload), &loc).expect("decode"),
                );
            });
            t_wire_full = Some(t_wire);
            rows.extend([
                (
                    "prost message tree only (no columns)".into(),
                    t_prost_tree,
                    mb,
                ),
                ("prost tree + conversion (reference)".into(), t_prost, mb),
                ("wire decoder → columns (default)".into(), t_wire, mb),
                ("read_scenarios: file → Scenario (wire)".into(), t_full, mb),
            ]);
            let full = proto::Scenario::decode(&payload[..]).expect("decode");
            for part in ["tracks", "map features", "signals"] {
                let b = part_payload(&full, part);
                let t = time(|| {
                    black_box(decode::decode_scenario_proto(black_box(&b), &loc).expect("decode"));
                });
                rows.push((
                    format!("  wire, {part} only ({:.3} MB)", b.len() as f64 / 1e6),
                    t,
                    b.len() as f64 / 1e6,
                ));
            }
        }
        womd::Payload::TfExample => {
            let t_decode = time(|| {
                let s = decode::decode_tf_example(black_box(&payload), &loc);
                black_box(s.expect("decode"));
            });
            rows.extend([
                (
                    "prost message tree only (no columns)".into(),
                    t_prost_tree,
                    mb,
                ),
                ("tf.Example: prost tree + conversion".into(), t_decode, mb),
                ("read_scenarios: file → Scenario (all)".into(), t_full, mb),
            ]);
        }
    }

    let copy_rate = mb / t_copy.best();
    println!(
        "{:<42} {:>8} {:>8} {:>8} {:>9} {:>9} {:>8}",
        "stage (1 thread)", "wall ms", "cpu ms", "min ms", "MB/s", "scen/s", "÷memcpy"
    );
    for (name, t, size) in rows {
        println!(
            "{:<42} {:>8.3} {:>8.3} {:>8.3} {:>9.1} {:>9.1} {:>8.4}",
            name,
            t.wall * 1e3,
            t.cpu.map_or(f64::NAN, |c| c * 1e3),
            t.cpu_min.map_or(f64::NAN, |c| c * 1e3),
            size / t.best(),
            1.0 / t.best(),
            size / t.best() / copy_rate
        );
    }
    println!(
        "end-to-end ÷ memcpy = {:.4}; end-to-end ÷ fs::read = {:.3}",
        t_copy.best() / t_full.best(),
        t_read.best() / t_full.best(),
    );
    if let (Some(w), Some(c)) = (t_wire_full.and_then(|t| t.cpu_min), t_copy.cpu_min) {
        println!("fastest batches only: wire decoder ÷ memcpy = {:.4}", c / w);
    }
    println!("(medians of 7+ batches of ~250 ms, schedstat is tick-granular; cpu = on-CPU time of this thread; MB/s, scen/s and ÷memcpy from the median on-CPU time; min = fastest batch)");
}

fn main() {
    let dir = shared_dir().join("data/womd");
    let mut any = false;
    for name in [
        "motion_data_one_scenario.tfrecord",
        "motion_data_one_example.tfrecord",
    ] {
        let p = dir.join(name);
        if p.is_file() {
            bench_file(&p);
            any = true;
        } else {
            println!("SKIPPED: {name} not found at {}", p.display());
        }
    }
    if !any {
        println!("SKIPPED: no real WOMD records; nothing measured");
    }
}
