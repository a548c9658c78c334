//! End-to-end tests of the synthetic corpus: determinism, read-back through the womd
//! reader, WOMD conventions, expert-log validity (sim's overlap/offroad), the action box,
//! and the event share.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use synth::sdc_actions;
use synth::{Event, EventMix, SynthConfig};
use womd::{FeatureKind, ObjectType, ReadOptions, Scenario};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("synth-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read_all(dir: &Path, summary: &synth::SynthSummary) -> Vec<Scenario> {
    let reader = womd::read_scenarios(&summary.shards, ReadOptions::default());
    let out: Vec<Scenario> = reader.map(|r| r.expect("record reads back").1).collect();
    assert!(dir.join("events.csv").exists() && dir.join("summary.json").exists());
    out
}

fn corpus(seed: u64, n: usize, events: EventMix, name: &str) -> (PathBuf, synth::SynthSummary) {
    let dir = tmp(name);
    let cfg = SynthConfig {
        scenarios: n,
        seed,
        shard_size: 40,
        events,
        ..Default::default()
    };
    let s = synth::generate(&cfg, &dir, |_| {}).expect("generation succeeds");
    (dir, s)
}

fn bytes_of(paths: &[PathBuf]) -> Vec<Vec<u8>> {
    paths
        .iter()
        .map(|p| std::fs::read(p).expect("shard readable"))
        .collect()
}

#[test]
fn same_seed_is_byte_identical_and_other_seed_differs() {
    let (d1, a) = corpus(11, 60, EventMix::default(), "det-a");
    let (d2, b) = corpus(11, 60, EventMix::default(), "det-b");
    let (d3, c) = corpus(12, 60, EventMix::default(), "det-c");
    assert_eq!(a.shards.len(), 2);
    assert_eq!(
        a.shards[0].file_name().unwrap(),
        "synth.tfrecord-00000-of-00002"
    );
    assert_eq!(bytes_of(&a.shards), bytes_of(&b.shards));
    assert_eq!(
        std::fs::read(&a.events_csv).unwrap(),
        std::fs::read(&b.events_csv).unwrap()
    );
    assert_ne!(bytes_of(&a.shards), bytes_of(&c.shards));
    // Parallelism does not change the bytes: one worker thread gives the same files.
    let d4 = tmp("det-d");
    let cfg = SynthConfig {
        scenarios: 60,
        seed: 11,
        shard_size: 40,
        ..Default::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let s4 = pool.install(|| synth::generate(&cfg, &d4, |_| {})).unwrap();
    assert_eq!(bytes_of(&a.shards), bytes_of(&s4.shards));
    for d in [d1, d2, d3, d4] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Checks the WOMD conventions of one read-back scenario.
fn check_conventions(s: &Scenario) {
    let o = &s.objects;
    assert_eq!(o.num_steps, 91);
    assert_eq!(s.current_time_index, 10);
    assert_eq!(s.timestamps_seconds.len(), 91);
    assert!((s.timestamps_seconds[90] - 9.0).abs() < 1e-9);
    assert!(s.roadgraph_samples.is_none());
    let ids: HashSet<i64> = o.id.iter().copied().collect();
    assert_eq!(ids.len(), o.num_objects, "track ids unique");
    let fids: HashSet<i64> = s.map_features.iter().map(|f| f.id).collect();
    assert_eq!(fids.len(), s.map_features.len(), "feature ids unique");
    assert!(
        (0..91).all(|t| o.valid[o.idx(s.sdc_index, t)]),
        "SDC valid throughout"
    );
    assert!(!s.tracks_to_predict.is_empty() && s.tracks_to_predict.len() <= 5);
    for r in &s.tracks_to_predict {
        assert!(o.valid[o.idx(r.track_index, 10)]);
    }
    for id in &s.objects_of_interest {
        assert!(ids.contains(id));
    }
    let points: usize = s.map_features.iter().map(|f| f.points.len()).sum();
    assert!(
        points <= 20_000,
        "{points} roadgraph points exceed Waymax's cap"
    );
    let lane_ids: HashSet<i64> = s
        .map_features
        .iter()
        .filter(|f| matches!(f.kind, FeatureKind::Lane(_)))
        .map(|f| f.id)
        .collect();
    for f in &s.map_features {
        if let FeatureKind::Lane(l) = &f.kind {
            for e in l
                .entry_lanes
                .iter()
                .flatten()
                .chain(l.exit_lanes.iter().flatten())
            {
                assert!(lane_ids.contains(e), "connectivity refers to lanes");
            }
            assert!(l.speed_limit_mph.is_some_and(|v| v > 0.0));
            let gaps = f
                .points
                .windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
            assert!(
                gaps.fold(0.0f64, f64::max) <= 0.5 + 1e-9,
                "lane samples ≤ 0.5 m apart"
            );
        }
    }
    for (k, lane) in s.signals.lane_ids.iter().enumerate() {
        assert!(lane_ids.contains(lane));
        assert!((0..91).all(|t| s.signals.valid[s.signals.idx(k, t)]));
    }
    for k in 0..o.num_objects * 91 {
        let yaw = o.yaw[k];
        assert!((-std::f32::consts::PI..std::f32::consts::PI).contains(&yaw));
        if !o.valid[k] {
            assert_eq!(
                (o.x[k], o.y[k], o.vel_x[k], o.length[k]),
                (0.0, 0.0, 0.0, 0.0)
            );
        }
    }
    // Velocities are the motion: central differences of positions match them, and moving
    // vehicles head where they go.
    for a in 0..o.num_objects {
        if o.object_type[a] != ObjectType::Vehicle {
            continue;
        }
        for t in 1..90 {
            let (k0, k, k1) = (o.idx(a, t - 1), o.idx(a, t), o.idx(a, t + 1));
            if !(o.valid[k0] && o.valid[k] && o.valid[k1]) {
                continue;
            }
            let vx = (o.x[k1] - o.x[k0]) / 0.2;
            let vy = (o.y[k1] - o.y[k0]) / 0.2;
            let err = (vx - o.vel_x[k] as f64).hypot(vy - o.vel_y[k] as f64);
            assert!(
                err < 0.5,
                "object {a} step {t}: velocity off the motion by {err} m/s"
            );
            let speed = (o.vel_x[k] as f64).hypot(o.vel_y[k] as f64);
            if speed > 1.0 {
                let dir = (o.vel_y[k] as f64).atan2(o.vel_x[k] as f64);
                let dh = (dir - o.yaw[k] as f64 + std::f64::consts::PI)
                    .rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                assert!(dh.abs() < 1e-3, "heading follows the motion");
            }
        }
    }
}

#[test]
fn corpus_reads_back_and_follows_womd_conventions() {
    let (dir, summary) = corpus(5, 120, EventMix::default(), "conv");
    let scenarios = read_all(&dir, &summary);
    assert_eq!(scenarios.len(), 120);
    let csv = std::fs::read_to_string(&summary.events_csv).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 120);
    assert_eq!(
        csv.lines().next(),
        Some("scenario_id,map_family,event,event_step")
    );
    let mut ids = HashSet::new();
    for (s, row) in scenarios.iter().zip(&rows) {
        assert!(row.starts_with(&s.id), "csv row order = shard order");
        assert!(ids.insert(s.id.clone()), "scenario ids unique");
        check_conventions(s);
    }
    let families: HashSet<&str> = rows.iter().map(|r| r.split(',').nth(1).unwrap()).collect();
    assert_eq!(families.len(), 4, "every map family appears: {families:?}");
    let signal_states: HashSet<i32> = scenarios
        .iter()
        .flat_map(|s| s.signals.state.iter().map(|x| x.as_i32()))
        .collect();
    for st in [
        womd::SignalState::Go,
        womd::SignalState::Caution,
        womd::SignalState::Stop,
    ] {
        assert!(
            signal_states.contains(&st.as_i32()),
            "signals cycle through {st:?}"
        );
    }
    let types: HashSet<ObjectType> = scenarios
        .iter()
        .flat_map(|s| s.objects.object_type.clone())
        .collect();
    assert!(types.contains(&ObjectType::Pedestrian) && types.contains(&ObjectType::Cyclist));
    let _ = std::fs::remove_dir_all(dir);
}

/// Moving road vehicles of a read-back scenario (parked cars and pedestrians are exempt).
fn moving_vehicles(s: &Scenario) -> Vec<bool> {
    let o = &s.objects;
    (0..o.num_objects)
        .map(|a| {
            o.object_type[a] != ObjectType::Pedestrian
                && (0..91).any(|t| {
                    let k = o.idx(a, t);
                    o.valid[k] && (o.vel_x[k] as f64).hypot(o.vel_y[k] as f64) > 0.1
                })
        })
        .collect()
}

#[test]
fn expert_logs_are_collision_free_on_road_and_inside_the_box_unless_labelled() {
    let (dir, summary) = corpus(21, 160, EventMix::default(), "valid");
    let scenarios = read_all(&dir, &summary);
    let csv = std::fs::read_to_string(&summary.events_csv).unwrap();
    let mut out_of_box_events = 0;
    for (s, row) in scenarios.iter().zip(csv.lines().skip(1)) {
        let event = row.split(',').nth(2).unwrap();
        let checked = moving_vehicles(s);
        assert!(
            checked[s.sdc_index]
                || (0..91).all(|t| s.objects.vel_x[s.objects.idx(s.sdc_index, t)] == 0.0)
        );
        let mut checked_sdc = checked.clone();
        checked_sdc[s.sdc_index] = true;
        // sim's Waymax overlap and offroad on the log, through the same entry point.
        assert_eq!(
            synth::check(s, &checked_sdc, event == "none"),
            None,
            "scenario {row}"
        );
        for a in sdc_actions(s).into_iter().flatten() {
            let inside = a.accel.abs() <= 6.0 && a.curvature.abs() <= 0.3;
            if !inside {
                assert_ne!(
                    event, "none",
                    "mundane scenario {row} has an action {a:?} outside the box"
                );
                out_of_box_events += 1;
            }
        }
    }
    assert!(out_of_box_events > 0, "events produce rare large actions");
    // Rejections are the exception, not the way the generator meets its invariants.
    let rejected: usize = summary.rejections.values().sum();
    assert!(rejected * 5 < summary.scenarios, "{:?}", summary.rejections);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn event_share_matches_the_configured_mix() {
    let mix = EventMix {
        lead_hard_brake: 0.06,
        cut_in: 0.05,
        merge_conflict: 0.04,
        pedestrian_step_out: 0.05,
        red_light_runner: 0.05,
        stalled_vehicle: 0.05,
    };
    let n = 200;
    let (dir, summary) = corpus(33, n, mix.clone(), "share");
    let events = summary
        .events
        .iter()
        .filter(|(k, _)| *k != "none")
        .map(|(_, v)| v)
        .sum::<usize>();
    let p = mix.total();
    let sd = (n as f64 * p * (1.0 - p)).sqrt();
    assert!(
        (events as f64 - n as f64 * p).abs() < 3.0 * sd,
        "{events} events, expected {}",
        n as f64 * p
    );
    for e in Event::ALL {
        assert!(
            summary.events.get(e.name()).copied().unwrap_or(0) > 0,
            "{} appears",
            e.name()
        );
    }
    // Labels carry the firing step, inside the window.
    let csv = std::fs::read_to_string(&summary.events_csv).unwrap();
    for row in csv.lines().skip(1) {
        let cols: Vec<&str> = row.split(',').collect();
        if cols[2] == "none" {
            assert_eq!(cols[3], "");
        } else {
            let step: i64 = cols[3].parse().unwrap();
            assert!((12..=80).contains(&step));
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn config_rejects_unknown_fields_and_bad_mixes() {
    let p = Path::new("x.yaml");
    let ok =
        SynthConfig::from_yaml_str("scenarios: 10\nseed: 3\nevents:\n  cut_in: 0.2\n", p).unwrap();
    assert_eq!((ok.scenarios, ok.seed, ok.events.cut_in), (10, 3, 0.2));
    assert_eq!(
        ok.events.lead_hard_brake,
        EventMix::default().lead_hard_brake
    );
    assert!(SynthConfig::from_yaml_str("scenarios: 10\nsead: 3\n", p).is_err());
    assert!(SynthConfig::from_yaml_str("events:\n  cutin: 0.2\n", p).is_err());
    assert!(
        SynthConfig::from_yaml_str("events:\n  cut_in: 0.7\n  stalled_vehicle: 0.6\n", p).is_err()
    );
    let no_merge = "families:\n  merge: 0.0\nevents:\n  merge_conflict: 0.1\n";
    assert!(SynthConfig::from_yaml_str(no_merge, p).is_err());
}

/// The long-tail property on the method's scale: the top 1 % most extreme expert actions
/// of 2,000 scenarios come mostly from the ~8 % event scenarios. Slow (about half a minute
/// in release); run with `cargo test --release -p synth -- --ignored`.
#[test]
#[ignore]
fn top_one_percent_actions_come_mostly_from_events_on_2000_scenarios() {
    let (dir, summary) = corpus(2024, 2000, EventMix::default(), "tail");
    println!("{}", synth::report(&summary));
    assert!(
        summary.actions.top_event_share > 0.5,
        "{}",
        summary.actions.top_event_share
    );
    let _ = std::fs::remove_dir_all(dir);
}
