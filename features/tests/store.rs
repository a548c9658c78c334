//! The transition store end to end on seeded road scenes: layout and index invariants,
//! statistics over valid entries, resumable builds, and the samplers' distributions.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use features::layout::{Observation, AGENTS, KEYS, MAP};
use features::sampler::{Batch, Sampler, ScenarioSampler, TimestepSampler, UniformSampler};
use features::store::stats::from_fixed;
use features::store::{build_store, Dataset, StatSums, StoreConfig, VecSource};
use features::testing::road_scene;
use features::transitions::featurize_scenario;
use features::FeaturesError;

fn source() -> VecSource {
    let mut units = Vec::new();
    let mut k = 0u64;
    for (u, n) in [4usize, 3, 5].into_iter().enumerate() {
        let scenarios = (0..n)
            .map(|_| {
                k += 1;
                // Every fourth scene has a 6-step SDC gap; agent and lane counts vary.
                let gap = if k.is_multiple_of(4) { 6 } else { 0 };
                road_scene(
                    &format!("scn-{k:03}"),
                    k,
                    5 + (k as usize * 7) % 30,
                    1 + (k as usize % 3),
                    gap,
                )
            })
            .collect();
        units.push((format!("unit-{u}"), scenarios));
    }
    VecSource { units }
}

fn config() -> StoreConfig {
    let train: BTreeSet<String> = (1..=12)
        .filter(|k| k % 3 != 0)
        .map(|k| format!("scn-{k:03}"))
        .collect();
    StoreConfig {
        train_scenarios: Some(train),
        chunk_scenarios: 2,
        ..Default::default()
    }
}

fn build(dir: &Path) -> Dataset {
    let report = build_store(dir, &source(), &config(), &|_| {}, &AtomicBool::new(false)).unwrap();
    assert!(report.complete);
    Dataset::open(dir).unwrap()
}

#[test]
fn every_transition_is_a_contiguous_pair_of_one_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    assert_eq!(ds.num_scenarios(), 12);
    let src = source();
    let mut total = 0;
    for (s, e) in ds.scenarios().iter().enumerate() {
        let scenario = src
            .units
            .iter()
            .flat_map(|u| &u.1)
            .find(|x| x.id == e.id)
            .unwrap();
        let steps = featurize_scenario(scenario, &config().reward).unwrap();
        total += steps.num_transitions();
        assert_eq!(e.transitions.len(), steps.num_transitions(), "{}", e.id);
        let mut dones = 0;
        let mut buf = Vec::new();
        for i in e.transitions.clone() {
            let tr = ds.read_transition(i, &mut buf).unwrap();
            let (cur, next) = (tr.current, tr.next);
            assert!(cur.has_transition());
            assert_eq!(cur.scenario_in_shard(), next.scenario_in_shard());
            assert_eq!(next.step(), cur.step() + 1);
            let t = cur.step() as usize;
            assert_eq!(ds.transition_key(i).unwrap(), (s, t));
            assert_eq!(ds.transition_index(&e.id, t), Some(i));
            // The stored record equals the featurizer's output for that step.
            let want = steps.steps.iter().find(|r| r.t == t).unwrap();
            assert_eq!(cur.observation(), want.obs);
            let data = want.transition.as_ref().unwrap();
            assert_eq!(cur.action(), data.action);
            assert_eq!(cur.reward(), data.reward);
            assert_eq!(cur.components(), data.components);
            let sum: f32 = data.components.iter().sum();
            assert!((sum - data.reward).abs() < 1e-5);
            let want_next = steps.steps.iter().find(|r| r.t == t + 1).unwrap();
            assert_eq!(next.observation(), want_next.obs);
            dones += cur.done() as usize;
            assert_eq!(
                cur.done(),
                i + 1 == e.transitions.end,
                "done only on the last transition"
            );
        }
        assert_eq!(dones, 1);
    }
    assert_eq!(ds.num_transitions(), total);
    // A gap scene has no transition across its gap: steps 29 → 36 are absent.
    let gap = &ds.scenarios()[ds.scenario_index("scn-004").unwrap()];
    assert!(
        ds.transition_index(&gap.id, 29).is_none() && ds.transition_index(&gap.id, 30).is_none()
    );
    assert!(
        ds.transition_index(&gap.id, 28).is_some() && ds.transition_index(&gap.id, 36).is_some()
    );
    assert!(ds.transition_index(&gap.id, 90).is_none());
    assert_eq!(gap.transitions.len(), 90 - 7);
}

#[test]
fn statistics_cover_valid_training_entries_only() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let mask_of = Observation::mask_index_of_feature();
    let mut want = StatSums::default();
    let mut agent_row15_valid = 0.0;
    let mut buf = Vec::new();
    for e in ds.scenarios().iter().filter(|e| e.train) {
        for r in 0..e.steps.len() {
            let obs = ds
                .read_record(e.shard as usize, e.first_record as usize + r, &mut buf)
                .unwrap()
                .observation();
            want.add(&obs, &mask_of);
            agent_row15_valid += obs.key_mask(AGENTS)[15] as f64;
        }
    }
    let got = ds.stat_sums();
    for e in 0..features::FEATURE_LEN {
        // Exact sums: the shards' merged sums equal one pass over the records.
        assert_eq!(got.count[e], want.count[e]);
        assert_eq!(got.sum[e], want.sum[e]);
        assert_eq!(got.sum_sq[e], want.sum_sq[e]);
    }
    // Padding excluded: a row's count is the number of observations where that row is valid.
    let row15_x = KEYS[AGENTS].feature_offset + 15 * KEYS[AGENTS].cols;
    assert_eq!(got.count[row15_x] as f64, agent_row15_valid);
    assert!(agent_row15_valid > 0.0);
    // Scenes have at most 3 × 12 lanes, so map row 63 is always padding: mean 0, std 1.
    let norm = ds.normalization();
    let row63 = KEYS[MAP].feature_offset + 63 * KEYS[MAP].cols;
    assert_eq!(
        (norm.count[row63], norm.mean[row63], norm.std[row63]),
        (0.0, 0.0, 1.0)
    );
    // The ego speed statistics equal the plain mean over training states.
    let n = want.count[0] as f64;
    let plain_mean = from_fixed(want.sum[0]) / n;
    assert!((norm.mean[0] as f64 - plain_mean).abs() < 1e-5);
    assert!(norm.std[0] > 0.1);
}

fn dir_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn interrupted_build_resumes_byte_identical() {
    let full = tempfile::tempdir().unwrap();
    build(full.path());

    let part = tempfile::tempdir().unwrap();
    let cancel = AtomicBool::new(false);
    let stop_after_first = |p: &features::store::Progress| {
        if p.units_done >= 1 {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let r = build_store(
        part.path(),
        &source(),
        &config(),
        &stop_after_first,
        &cancel,
    )
    .unwrap();
    assert_eq!((r.built.clone(), r.complete), (vec![0], false));
    assert!(matches!(
        Dataset::open(part.path()),
        Err(FeaturesError::Incomplete {
            done: 1,
            total: 3,
            ..
        })
    ));
    // A half-written shard from a crash is overwritten, not trusted.
    std::fs::write(part.path().join("shard-00001.rec.tmp"), b"garbage").unwrap();

    let seen = std::sync::Mutex::new(Vec::new());
    let r = build_store(
        part.path(),
        &source(),
        &config(),
        &|p| seen.lock().unwrap().push(p.units_done),
        &AtomicBool::new(false),
    );
    let r = r.unwrap();
    // Progress starts from the skipped shard and ends with all three.
    let seen = seen.into_inner().unwrap();
    assert_eq!((seen[0], *seen.last().unwrap()), (1, 3));
    assert_eq!(
        (r.skipped, r.built, r.complete),
        (vec![0], vec![1, 2], true)
    );
    assert_eq!(dir_files(part.path()), dir_files(full.path()));

    // Resuming with another configuration is refused.
    let mut other = config();
    other.reward.w_safety = -2.0;
    let err = build_store(
        part.path(),
        &source(),
        &other,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(matches!(err, FeaturesError::ConfigMismatch { .. }), "{err}");
}

/// Chi-square statistic of observed counts against expected probabilities.
fn chi_square(counts: &[u64], probs: &[f64]) -> f64 {
    let n: u64 = counts.iter().sum();
    counts
        .iter()
        .zip(probs)
        .map(|(&c, &p)| (c as f64 - n as f64 * p).powi(2) / (n as f64 * p))
        .sum()
}

fn timestep_scores(ds: &Dataset) -> HashMap<(String, usize), f32> {
    // Scores −0.5, 0, 1/3, 2/3, 1.5 by t mod 5: weights 0.01, 0.01, 0.343, 0.677, 1.01 after clipping.
    let mut m = HashMap::new();
    for i in 0..ds.num_transitions() {
        let (s, t) = ds.transition_key(i).unwrap();
        m.insert(
            (ds.scenarios()[s].id.clone(), t),
            [-0.5, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.5][t % 5],
        );
    }
    m
}

#[test]
fn timestep_sampler_frequencies_match_weights() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let train = ds.train_scenarios();
    let scores = timestep_scores(&ds);
    let mut sampler = TimestepSampler::new(&ds, &train, &scores, 42).unwrap();
    let probs = sampler.probabilities(&ds, &scores).unwrap();
    let slot: HashMap<usize, usize> = probs
        .iter()
        .enumerate()
        .map(|(k, (i, _))| (*i, k))
        .collect();
    let draws = 1_000_000;
    let mut counts = vec![0u64; probs.len()];
    let mut by_class = [0u64; 5];
    for _ in 0..draws {
        let i = sampler.next_index();
        counts[slot[&i]] += 1;
        by_class[ds.transition_step(i) % 5] += 1;
    }
    // Per transition: df = n − 1; the p = 0.001 critical value is below df + 3.1·√(2·df) + 10.
    let p: Vec<f64> = probs.iter().map(|x| x.1).collect();
    let df = (p.len() - 1) as f64;
    let chi = chi_square(&counts, &p);
    assert!(
        chi < df + 3.1 * (2.0 * df).sqrt() + 10.0,
        "chi² {chi} over {df} df"
    );
    // Per score class: 4 df, p = 0.001 critical value 18.47.
    let mut class_p = [0f64; 5];
    for (i, q) in &probs {
        class_p[ds.transition_step(*i) % 5] += q;
    }
    let chi = chi_square(&by_class, &class_p);
    assert!(chi < 18.47, "chi² {chi}: {by_class:?} vs {class_p:?}");
    // Clipping: the 1.5 class weighs exactly as much per transition as a score of 1.
    let w1 = probs
        .iter()
        .find(|(i, _)| ds.transition_step(*i) % 5 == 4)
        .unwrap()
        .1;
    let w0 = probs
        .iter()
        .find(|(i, _)| ds.transition_step(*i).is_multiple_of(5))
        .unwrap()
        .1;
    assert!((w1 / w0 - 101.0).abs() < 1e-9);
    // Only training scenarios are drawn.
    assert!(
        counts.iter().all(|&c| c > 0)
            && probs
                .iter()
                .all(|(i, _)| ds.scenarios()[ds.transition_key(*i).unwrap().0].train)
    );
}

#[test]
fn scenario_sampler_draws_scenarios_in_proportion_to_scores() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let all: Vec<usize> = (0..ds.num_scenarios()).collect();
    let scores: HashMap<String, f32> = ds
        .scenarios()
        .iter()
        .enumerate()
        .map(|(k, e)| (e.id.clone(), (k % 4) as f32 / 3.0))
        .collect();
    let mut sampler = ScenarioSampler::new(&ds, &all, &scores, 4096, 7).unwrap();
    let mut yielded = vec![0u64; ds.num_scenarios()];
    let mut batch_mix = Vec::new();
    for b in 0..4000 {
        let mut in_batch = BTreeSet::new();
        for _ in 0..512 {
            let (s, _) = ds.transition_key(sampler.next_index()).unwrap();
            yielded[s] += 1;
            in_batch.insert(s);
        }
        if b % 100 == 0 {
            batch_mix.push(in_batch.len());
        }
    }
    let draws = sampler.scenario_draws();
    let w: Vec<f64> = draws
        .iter()
        .map(|(s, _)| (s % 4) as f64 / 3.0 + 0.01)
        .collect();
    let total: f64 = w.iter().sum();
    let p: Vec<f64> = w.iter().map(|x| x / total).collect();
    let counts: Vec<u64> = draws.iter().map(|d| d.1).collect();
    // 12 scenarios: 11 df, p = 0.001 critical value 31.26.
    let chi = chi_square(&counts, &p);
    assert!(chi < 31.26, "chi² {chi}: {counts:?}");
    // Each draw yields all of the scenario's transitions (up to what is still buffered).
    for (s, n) in &draws {
        let len = ds.scenarios()[*s].transitions.len() as u64;
        assert!(
            yielded[*s] <= n * len && yielded[*s] + 4096 >= n * len,
            "scenario {s}"
        );
    }
    // Batches mix scenarios through the buffer.
    assert!(batch_mix.iter().all(|&k| k >= 4), "{batch_mix:?}");
}

#[test]
fn batches_are_deterministic_and_match_records() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let train = ds.train_scenarios();
    let mut a = UniformSampler::new(&ds, &train, 3).unwrap();
    let mut b = UniformSampler::new(&ds, &train, 3).unwrap();
    let (mut ba, mut bb) = (Batch::new(64), Batch::new(64));
    a.sample(&ds, &mut ba).unwrap();
    b.sample(&ds, &mut bb).unwrap();
    assert_eq!(ba, bb);
    let mut c = UniformSampler::new(&ds, &train, 4).unwrap();
    c.sample(&ds, &mut bb).unwrap();
    assert_ne!(ba.indices, bb.indices);
    let mut buf = Vec::new();
    for row in 0..64 {
        let tr = ds.read_transition(ba.indices[row], &mut buf).unwrap();
        let (obs, next) = (tr.current.observation(), tr.next.observation());
        for (k, key) in KEYS.iter().enumerate() {
            let n = key.len();
            assert_eq!(&ba.obs.features[k][row * n..(row + 1) * n], obs.key(k));
            assert_eq!(
                &ba.next_obs.features[k][row * n..(row + 1) * n],
                next.key(k)
            );
            assert_eq!(
                &ba.obs.masks[k][row * key.rows..(row + 1) * key.rows],
                obs.key_mask(k)
            );
            assert_eq!(
                &ba.next_obs.masks[k][row * key.rows..(row + 1) * key.rows],
                next.key_mask(k)
            );
        }
        let act = tr.current.action();
        assert_eq!(
            &ba.actions[2 * row..2 * row + 2],
            &[act.accel, act.curvature]
        );
        assert_eq!(ba.rewards[row], tr.current.reward());
        assert_eq!(
            &ba.reward_components[6 * row..6 * row + 6],
            &tr.current.components()
        );
        assert_eq!(ba.done[row], tr.current.done() as u8 as f32);
    }
    assert_eq!(ba.obs.key("map").unwrap().len(), 64 * 64 * 20);
}

#[test]
fn missing_scores_are_errors_not_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let train = ds.train_scenarios();
    let mut scores = timestep_scores(&ds);
    let (s, t) = ds
        .transition_key(ds.scenarios()[train[0]].transitions.start + 3)
        .unwrap();
    scores.remove(&(ds.scenarios()[s].id.clone(), t));
    let err = TimestepSampler::new(&ds, &train, &scores, 1).unwrap_err();
    assert!(
        matches!(err, FeaturesError::MissingScore { step: Some(st), .. } if st == t),
        "{err}"
    );
    let err = ScenarioSampler::new(&ds, &train, &HashMap::new(), 16, 1).unwrap_err();
    assert!(
        matches!(err, FeaturesError::MissingScore { step: None, .. }),
        "{err}"
    );
}

#[test]
fn parts_merge_into_the_store_one_build_makes() {
    use features::store::{build_part, merge_parts};
    let full = tempfile::tempdir().unwrap();
    build(full.path());
    for n in [1usize, 2, 3] {
        let tmp = tempfile::tempdir().unwrap();
        let mut parts = Vec::new();
        // Built in reverse order: the merge may not depend on which part came first.
        for i in (0..n).rev() {
            let p = womd::Partition::new(i, n).unwrap();
            let dir = tmp.path().join(p.stem());
            let keep = move |id: &str| p.contains(id);
            let done = build_part(
                &dir,
                &p.to_string(),
                &source(),
                &keep,
                &config(),
                &|_| {},
                &AtomicBool::new(false),
            )
            .unwrap();
            assert!(done);
            // A second run of the same part finds it finished and leaves it as it is.
            let before = dir_files(&dir);
            build_part(
                &dir,
                "again",
                &source(),
                &keep,
                &config(),
                &|_| {},
                &AtomicBool::new(false),
            )
            .unwrap();
            assert_eq!(dir_files(&dir), before);
            parts.push(dir);
        }
        let out = tmp.path().join("merged");
        let report = merge_parts(&parts, &out).unwrap();
        assert_eq!((report.parts, report.scenarios), (n, 12));
        assert_eq!(dir_files(&out), dir_files(full.path()), "{n} parts");
        assert_eq!(
            Dataset::open(&out).unwrap().normalization(),
            Dataset::open(full.path()).unwrap().normalization()
        );
    }
    // The same part twice duplicates its scenarios: refused.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("all");
    build_part(
        &dir,
        "0/1",
        &source(),
        &|_: &str| true,
        &config(),
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let err = merge_parts(&[dir.clone(), dir], &tmp.path().join("m")).unwrap_err();
    assert!(
        matches!(err, FeaturesError::DuplicateScenario { .. }),
        "{err}"
    );
}

#[test]
fn a_shard_cut_short_after_opening_is_a_read_error_naming_the_file_and_records() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let last = ds.num_transitions() - 1;
    let loc = ds.transition_loc(last);
    let mut buf = Vec::new();
    let before = ds
        .read_transition(0, &mut buf)
        .unwrap()
        .current
        .bytes()
        .to_vec();
    let manifest: features::store::manifest::Manifest =
        features::store::manifest::read_json(&dir.path().join("manifest.json")).unwrap();
    let file = dir
        .path()
        .join(&manifest.shards[loc.shard as usize].records_file);
    let len = std::fs::metadata(&file).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&file)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let err = ds.read_transition(last, &mut buf).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, FeaturesError::CorruptStore { .. }), "{text}");
    assert!(
        text.contains(&manifest.shards[loc.shard as usize].records_file),
        "{text}"
    );
    assert!(
        text.contains(&format!("reading records {}..", loc.record)),
        "{text}"
    );
    // The first transition lies in the half that is left, and reads as before the cut.
    let after = ds
        .read_transition(0, &mut buf)
        .unwrap()
        .current
        .bytes()
        .to_vec();
    assert_eq!(before, after);
    assert!(matches!(
        ds.read_transition(ds.num_transitions(), &mut buf),
        Err(FeaturesError::IndexOutOfRange { .. })
    ));
}

/// Every value of row `r` of a batch, in a fixed order.
fn batch_row(b: &Batch, r: usize) -> Vec<f32> {
    let mut v = Vec::new();
    for (k, key) in KEYS.iter().enumerate() {
        let (n, m) = (key.len(), key.rows);
        for o in [&b.obs, &b.next_obs] {
            v.extend_from_slice(&o.features[k][r * n..(r + 1) * n]);
            v.extend_from_slice(&o.masks[k][r * m..(r + 1) * m]);
        }
    }
    v.extend_from_slice(&b.actions[2 * r..2 * r + 2]);
    v.push(b.rewards[r]);
    v.extend_from_slice(&b.reward_components[6 * r..6 * r + 6]);
    v.push(b.done[r]);
    v.push(b.indices[r] as f32);
    v
}

#[test]
fn consecutive_transitions_are_read_in_runs_and_gather_as_one_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let ds = build(dir.path());
    let first = ds.scenarios()[0].transitions.clone();
    let mut buf = Vec::new();
    // A scenario's transitions in order are one run; the run stops where the next index is
    // not the next record (a scenario's last record has no transition of its own).
    let all: Vec<usize> = (0..ds.num_transitions()).collect();
    let (n, bytes) = ds.read_transition_run(&all, &mut buf).unwrap();
    assert_eq!(n, first.len());
    assert_eq!(bytes.len(), (n + 1) * features::store::record::RECORD_BYTES);
    assert_eq!(ds.read_transition_run(&[0, 2], &mut buf).unwrap().0, 1);
    assert_eq!(ds.read_transition_run(&[1, 0], &mut buf).unwrap().0, 1);
    assert!(ds.read_transition_run(&[], &mut buf).is_err());
    // Gathering runs (the whole store in order, crossing scenarios and shards) gives each
    // row exactly what gathering that transition alone gives.
    let mut batch = Batch::new(all.len());
    batch.gather(&ds, &all).unwrap();
    let mut single = Batch::new(1);
    for (r, &i) in all.iter().enumerate() {
        single.gather(&ds, &[i]).unwrap();
        assert_eq!(
            batch_row(&batch, r),
            batch_row(&single, 0),
            "transition {i}"
        );
    }
}
