//! The calibrated default corpus drives like WOMD (issue 19): its SDC progression over the
//! horizon and its stationary share, measured with `synth::realism` on a small corpus; and
//! the `sdc` config section parses, defaults and validates.

use std::path::Path;
use synth::realism::{summarize, synthetic_stats, ScenarioStats};
use synth::{SdcMix, SynthConfig};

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
