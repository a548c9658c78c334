//! The calibrated default corpus drives like WOMD (issue 19): its SDC progression over the
//! horizon, its stationary share and its track count, measured with `synth::realism` on a
//! small corpus; parked cars stand off the roads and apart; and the `sdc` and `background`
//! config sections parse, default and validate.

use std::path::Path;
use synth::realism::{summarize, synthetic_stats, ScenarioStats};
use synth::{Background, SdcMix, SynthConfig};

/// The range the median SDC progression must fall in (m): the published agents' 19–41 m,
/// which is also the inter-quartile range of the real scenes quoted in issue 19 (docs/synth.md).
const MEDIAN_PROGRESSION_RANGE_M: (f64, f64) = (19.0, 41.0);

fn value(stats: &[ScenarioStats], name: &str) -> f64 {
    summarize(stats)
        .into_iter()
        .find(|s| s.name == name)
        .and_then(|s| s.value)
        .unwrap_or_else(|| panic!("statistic {name} measured"))
}

#[test]
fn default_corpus_median_progression_lies_in_the_real_range() {
    let cfg = SynthConfig {
        scenarios: 160,
        seed: 11,
        ..Default::default()
    };
    let stats = synthetic_stats(&cfg).expect("generation succeeds");
    let median = value(&stats, "progression p50");
    let (lo, hi) = MEDIAN_PROGRESSION_RANGE_M;
    assert!(
        (lo..=hi).contains(&median),
        "median progression {median:.1} m outside [{lo}, {hi}]"
    );
    // WOMD's SDC waits and queues: a real share of scenarios stand still for 2 s or more,
    // which the free-flow generator (under 10 %) did not have.
    let stationary = value(&stats, "SDC below 0.5 m/s for >= 2 s");
    assert!(stationary >= 0.2, "stationary share {stationary:.2}");
}

#[test]
fn cruise_only_corpus_drives_far_beyond_the_real_range() {
    // The same check fails without the calibration, so it measures something.
    let cfg = SynthConfig {
        scenarios: 60,
        seed: 11,
        sdc: SdcMix::cruise_only(),
        ..Default::default()
    };
    let stats = synthetic_stats(&cfg).expect("generation succeeds");
    assert!(value(&stats, "progression p50") > MEDIAN_PROGRESSION_RANGE_M.1);
}

/// Tracks per scenario in the two shared real WOMD scenes (docs/synth.md, "Realism report"):
/// 83 and 128 (the tf.Example format's cap).
const REAL_TRACKS: (f64, f64) = (83.0, 128.0);

#[test]
fn default_corpus_track_count_lies_in_the_real_range() {
    let cfg = SynthConfig {
        scenarios: 80,
        seed: 12,
        ..Default::default()
    };
    let tracks = value(&synthetic_stats(&cfg).unwrap(), "tracks per scenario");
    let (lo, hi) = REAL_TRACKS;
    assert!(
        (lo..=hi).contains(&tracks),
        "{tracks:.1} tracks per scenario"
    );
    // Without car parks and with the old pedestrian count the corpus has half as many.
    let sparse = SynthConfig {
        background: Background::sparse(),
        ..cfg
    };
    let tracks = value(&synthetic_stats(&sparse).unwrap(), "tracks per scenario");
    assert!(
        tracks < lo,
        "sparse corpus: {tracks:.1} tracks per scenario"
    );
}

/// Boxes (and heights) of the vehicles that never move in a scenario (parked), at the
/// current step.
fn parked_boxes(s: &womd::Scenario) -> Vec<(sim::geometry::Box2, f32)> {
    let o = &s.objects;
    (0..o.id.len())
        .filter(|&i| o.object_type[i] == womd::ObjectType::Vehicle && i != s.sdc_index)
        .filter(|&i| {
            let steps: Vec<usize> = (0..s.num_steps())
                .filter(|&t| o.valid[o.idx(i, t)])
                .collect();
            steps.len() == s.num_steps()
                && steps.iter().all(|&t| {
                    let k = o.idx(i, t);
                    o.vel_x[k].hypot(o.vel_y[k]) < 1e-6
                        && o.x[k] == o.x[o.idx(i, 0)]
                        && o.y[k] == o.y[o.idx(i, 0)]
                })
        })
        .map(|i| {
            let k = o.idx(i, s.current_time_index);
            let b = sim::geometry::Box2 {
                x: o.x[k] as f32,
                y: o.y[k] as f32,
                yaw: o.yaw[k],
                length: o.length[k],
                width: o.width[k],
            };
            (b, o.z[k] as f32)
        })
        .collect()
}

#[test]
fn parked_cars_stand_apart_and_off_the_roads() {
    let cfg = SynthConfig {
        scenarios: 40,
        seed: 13,
        ..Default::default()
    };
    let mut parked = 0;
    for i in 0..cfg.scenarios {
        let s = synth::generate_scenario(&cfg, i).unwrap().scenario;
        let edges = synth::EdgeIndex::new(&s);
        let boxes = parked_boxes(&s);
        parked += boxes.len();
        for (a, (b1, z)) in boxes.iter().enumerate() {
            for (b2, _) in &boxes[a + 1..] {
                assert!(
                    !sim::metrics::overlap::has_overlap(b1, b2),
                    "scenario {i}: parked cars at ({}, {}) and ({}, {}) overlap",
                    b1.x,
                    b1.y,
                    b2.x,
                    b2.y
                );
            }
            assert!(
                edges.offroad(b1, *z),
                "scenario {i}: a parked car at ({}, {}) stands on the road",
                b1.x,
                b1.y
            );
        }
    }
    // About half the scenes are urban, with dozens of parked cars each.
    assert!(parked > 20 * cfg.scenarios, "{parked} parked cars");
}

#[test]
fn background_section_defaults_parses_and_validates() {
    let p = Path::new("x.yaml");
    let cfg = SynthConfig::from_yaml_str("scenarios: 10\n", p).unwrap();
    assert_eq!(cfg.background, Background::default());
    let cfg = SynthConfig::from_yaml_str(
        "background:\n  car_park_share: 0.0\n  pedestrians: [2, 16]\n",
        p,
    )
    .unwrap();
    assert_eq!(cfg.background, Background::sparse());
    for bad in [
        "background:\n  car_park_share: 1.5\n",
        "background:\n  car_park_rows: [3, 1]\n",
        "background:\n  car_park_rows: [1, 9]\n",
        "background:\n  pedestrians: [9, 2]\n",
        "background:\n  parks: 0.1\n",
    ] {
        let err = SynthConfig::from_yaml_str(bad, p).unwrap_err().to_string();
        assert!(
            err.contains("background") || err.contains("parks"),
            "{bad}: {err}"
        );
    }
}

#[test]
fn sdc_section_defaults_parses_and_validates() {
    let p = Path::new("x.yaml");
    let old = SynthConfig::from_yaml_str("scenarios: 10\nseed: 3\n", p).unwrap();
    assert_eq!(old.sdc, SdcMix::default());
    let cfg = SynthConfig::from_yaml_str("sdc:\n  parked: 0.0\n  congested: 0.5\n", p).unwrap();
    assert_eq!((cfg.sdc.parked, cfg.sdc.congested), (0.0, 0.5));
    assert_eq!(cfg.sdc.waiting, SdcMix::default().waiting);
    assert!(SynthConfig::from_yaml_str("sdc:\n  parkd: 0.1\n", p).is_err());
    assert!(SynthConfig::from_yaml_str(
        "sdc:\n  parked: 0.5\n  waiting: 0.4\n  congested: 0.3\n",
        p
    )
    .is_err());
    assert!(SynthConfig::from_yaml_str("sdc:\n  depart_after_s: [5.0, 2.0]\n", p).is_err());
    assert!(SynthConfig::from_yaml_str("sdc:\n  intersection_green: 1.5\n", p).is_err());
}
