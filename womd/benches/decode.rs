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

/// Nanoseconds this thread has spent on a CPU (Linux `schedstat`), if available.
/// Reported beside wall time because the benchmark machine may be shared: on-CPU
/// time leaves out the time the thread sat preempted.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Per-call seconds of one stage: wall clock, and on-CPU when known.
#[derive(Clone, Copy)]
struct Timing {
    wall: f64,
    cpu: Option<f64>,
}

impl Timing {
    /// On-CPU seconds when known, else wall.
    fn best(self) -> f64 {
        self.cpu.unwrap_or(self.wall)
    }
}

/// Runs `f` until `MIN_TIME` has passed (at least 3 times).
fn time(mut f: impl FnMut()) -> Timing {
    f(); // warm-up
    let cpu0 = thread_cpu_ns();
    let start = Instant::now();
    let mut n = 0u64;
    while n < 3 || start.elapsed() < MIN_TIME {
        f();
        n += 1;
    }
    let wall = start.elapsed().as_secs_f64() / n as f64;
    let cpu = match (cpu0, thread_cpu_ns()) {
        (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 * 1e-9 / n as f64),
        _ => None,
    };
    Timing { wall, cpu }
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
    let mut rows = vec![
        ("memcpy of the file bytes (ceiling)", t_copy),
        ("fs::read of the file (page cache)", t_read),
        ("framing + both CRC32C checks (memory)", t_frame),
        ("open + framing + CRC from the file", t_frame_file),
    ];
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
            rows.extend([
                ("prost message tree only (no columns)", t_prost_tree),
                ("prost tree + conversion (reference)", t_prost),
                ("wire decoder → columns (default)", t_wire),
                ("read_scenarios: file → Scenario (wire)", t_full),
            ]);
        }
        womd::Payload::TfExample => {
            let t_decode = time(|| {
                let s = decode::decode_tf_example(black_box(&payload), &loc);
                black_box(s.expect("decode"));
            });
            rows.extend([
                ("prost message tree only (no columns)", t_prost_tree),
                ("tf.Example: prost tree + conversion", t_decode),
                ("read_scenarios: file → Scenario (all)", t_full),
            ]);
        }
    }

    println!(
        "{:<42} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "stage (1 thread)", "wall ms", "cpu ms", "MB/s", "scen/s", "÷memcpy"
    );
    for (name, t) in rows {
        println!(
            "{:<42} {:>9.3} {:>9.3} {:>9.1} {:>9.1} {:>9.4}",
            name,
            t.wall * 1e3,
            t.cpu.map_or(f64::NAN, |c| c * 1e3),
            mb / t.best(),
            1.0 / t.best(),
            t_copy.best() / t.best()
        );
    }
    println!(
        "end-to-end ÷ memcpy = {:.4}; end-to-end ÷ fs::read = {:.3} (MB/s, scen/s, ratios from on-CPU time; MB = file bytes)",
        t_copy.best() / t_full.best(),
        t_read.best() / t_full.best()
    );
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
