//! Featurization and batch-assembly throughput.
//!
//! `cargo bench -p features --bench featurize` prints: transitions featurized per second on
//! one core (real WOMD scenario when `../shared` has it, and a seeded road scene), and batches
//! of 512 assembled per second by each sampler next to a memcpy of the same number of bytes
//! (the memory-bandwidth ceiling), as ratios.

use std::collections::HashMap;
use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use features::layout::OBS_LEN;
use features::reward::{RewardConfig, NUM_REWARD_COMPONENTS};
use features::sampler::{
    Batch, Sampler, ScenarioSampler, TimestepSampler, UniformSampler, DEFAULT_SHUFFLE_BUFFER,
};
use features::store::{build_store, Dataset, StoreConfig, VecSource};
use features::testing::road_scene;
use features::transitions::featurize_scenario;
use womd::Scenario;

const BATCH: usize = 512;

fn real_scenario() -> Option<Scenario> {
    features::testing::shared_file("data/womd/motion_data_one_scenario.tfrecord")
        .map(|path| features::testing::read_one(&path))
}

/// Transitions per second featurizing `s` repeatedly on this thread for about `secs`.
fn featurize_rate(s: &Scenario, secs: f64) -> f64 {
    let cfg = RewardConfig::default();
    let start = Instant::now();
    let mut n = 0usize;
    while start.elapsed().as_secs_f64() < secs {
        n += black_box(featurize_scenario(black_box(s), &cfg))
            .map(|x| x.num_transitions())
            .unwrap_or(0);
    }
    n as f64 / start.elapsed().as_secs_f64()
}

/// Batches per second of `sampler` over about `secs`.
fn batch_rate(ds: &Dataset, sampler: &mut dyn Sampler, secs: f64) -> f64 {
    let mut batch = Batch::new(BATCH);
    sampler.sample(ds, &mut batch).ok();
    let start = Instant::now();
    let mut n = 0;
    while start.elapsed().as_secs_f64() < secs {
        if sampler.sample(ds, &mut batch).is_err() {
            return 0.0;
        }
        black_box(&batch);
        n += 1;
    }
    n as f64 / start.elapsed().as_secs_f64()
}

/// Copies of `bytes` per second out of a source larger than the caches (rotating offsets).
fn memcpy_rate(bytes: usize, secs: f64) -> f64 {
    let src = vec![1u8; (bytes * 40).max(256 << 20)];
    let mut dst = vec![0u8; bytes];
    let mut off = 0;
    let start = Instant::now();
    let mut n = 0;
    while start.elapsed().as_secs_f64() < secs {
        if off + bytes > src.len() {
            off = 0;
        }
        dst.copy_from_slice(&src[off..off + bytes]);
        black_box(&dst);
        off += bytes;
        n += 1;
    }
    n as f64 / start.elapsed().as_secs_f64()
}

fn main() {
    println!("## features benchmark (single thread unless noted)");
    if let Some(s) = real_scenario() {
        println!("featurize real WOMD 637f20cafde22ff8 (83 objects, 199 lanes): {:.0} transitions/s/core", featurize_rate(&s, 3.0));
    }
    let road = road_scene("bench", 1, 40, 3, 0);
    println!(
        "featurize road scene (41 objects, 36 lanes): {:.0} transitions/s/core",
        featurize_rate(&road, 3.0)
    );

    // A store of 240 road scenes (~21.8k transitions, ~135 MB) in 4 shards.
    let dir = tempfile::tempdir().expect("tempdir");
    let units = (0..4)
        .map(|u| {
            let scenes = (0..60)
                .map(|k| {
                    road_scene(
                        &format!("s{u}-{k}"),
                        (u * 100 + k) as u64,
                        10 + k % 30,
                        1 + k % 3,
                        0,
                    )
                })
                .collect();
            (format!("u{u}"), scenes)
        })
        .collect();
    let src = VecSource { units };
    let t0 = Instant::now();
    build_store(
        dir.path(),
        &src,
        &StoreConfig::default(),
        &|_| {},
        &AtomicBool::new(false),
    )
    .expect("build");
    let build_s = t0.elapsed().as_secs_f64();
    let ds = Dataset::open(dir.path()).expect("open");
    println!(
        "store build ({} threads): {} transitions in {:.2} s = {:.0} transitions/s",
        rayon::current_num_threads(),
        ds.num_transitions(),
        build_s,
        ds.num_transitions() as f64 / build_s
    );

    let all: Vec<usize> = (0..ds.num_scenarios()).collect();
    let mut ts = HashMap::new();
    let mut ss = HashMap::new();
    for i in 0..ds.num_transitions() {
        let (s, t) = ds.transition_key(i).expect("key");
        ts.insert((ds.scenarios()[s].id.clone(), t), (t % 7) as f32 / 6.0);
    }
    for (k, e) in ds.scenarios().iter().enumerate() {
        ss.insert(e.id.clone(), (k % 5) as f32 / 4.0);
    }
    let bytes = BATCH * 4 * (2 * OBS_LEN + 2 + 1 + NUM_REWARD_COMPONENTS + 1);
    let ceiling = memcpy_rate(bytes, 2.0);
    println!(
        "memcpy of one batch's bytes ({:.2} MB): {:.1} batches/s = {:.2} GB/s",
        bytes as f64 / 1e6,
        ceiling,
        ceiling * bytes as f64 / 1e9
    );
    let mut uni = UniformSampler::new(&ds, &all, 1).expect("uniform");
    let mut tim = TimestepSampler::new(&ds, &all, &ts, 1).expect("timestep");
    let mut scn =
        ScenarioSampler::new(&ds, &all, &ss, DEFAULT_SHUFFLE_BUFFER, 1).expect("scenario");
    for (name, sampler) in [
        ("uniform", &mut uni as &mut dyn Sampler),
        ("timestep (alias)", &mut tim as &mut dyn Sampler),
        ("scenario (shuffle buffer)", &mut scn as &mut dyn Sampler),
    ] {
        let r = batch_rate(&ds, sampler, 3.0);
        println!(
            "sampler {name}: {r:.1} batches of {BATCH}/s = {:.2} of the memcpy ceiling",
            r / ceiling
        );
    }
}
