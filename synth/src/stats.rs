//! Corpus statistics: family and event counts, rejection reasons, and the distribution of
//! the SDC's expert actions (bicycle-model inverse, clipped to the action box): quantiles,
//! histograms on the method's rarity bins, and how much of the extreme tail comes from
//! event scenarios.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Quantile levels reported for accelerations and curvatures.
pub const QUANTILES: [f64; 9] = [0.001, 0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99, 0.999];
/// Share of the most extreme transitions whose provenance is reported.
pub const TOP_SHARE: f64 = 0.01;

/// A 1-D histogram; bins are [lo, hi) except the last, which is closed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin edges, ascending (one more than the bins).
    pub edges: Vec<f64>,
    /// Count per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// An empty histogram over `edges`.
    pub fn new(edges: Vec<f64>) -> Self {
        let n = edges.len() - 1;
        Self {
            edges,
            counts: vec![0; n],
        }
    }
    /// Bin of `v`, or None outside [first edge, last edge].
    pub fn bin(&self, v: f64) -> Option<usize> {
        let n = self.counts.len();
        if !(v >= self.edges[0] && v <= self.edges[n]) {
            return None;
        }
        Some((self.edges.partition_point(|e| *e <= v).saturating_sub(1)).min(n - 1))
    }

    /// Counts `v` (values outside the edges are dropped).
    pub fn add(&mut self, v: f64) {
        if let Some(b) = self.bin(v) {
            self.counts[b] += 1;
        }
    }
}

/// Edges from piecewise-uniform segments (start, stop, step), computed on an integer grid
/// so no duplicate or drifting edges appear.
fn piecewise_edges(segments: &[(f64, f64, f64)], unit: f64) -> Vec<f64> {
    let mut ticks: Vec<i64> = Vec::new();
    for &(a, b, step) in segments {
        let (a, b, st) = (
            (a / unit).round() as i64,
            (b / unit).round() as i64,
            (step / unit).round() as i64,
        );
        let mut k = a;
        while k <= b {
            if ticks.last() != Some(&k) {
                ticks.push(k);
            }
            k += st;
        }
    }
    ticks.into_iter().map(|k| k as f64 * unit).collect()
}

/// The method's acceleration rarity edges: 0.25 from −6 to −2, 0.1 to 2, 0.25 to 6 (72 bins).
pub fn accel_edges() -> Vec<f64> {
    piecewise_edges(
        &[(-6.0, -2.0, 0.25), (-2.0, 2.0, 0.1), (2.0, 6.0, 0.25)],
        0.05,
    )
}

/// The method's curvature rarity edges: 0.01 to ±0.05, 0.002 inside (100 bins).
pub fn curvature_edges() -> Vec<f64> {
    piecewise_edges(
        &[(-0.3, -0.05, 0.01), (-0.05, 0.05, 0.002), (0.05, 0.3, 0.01)],
        0.001,
    )
}

/// Distribution of the SDC's clipped expert actions over the corpus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionStats {
    /// Valid SDC transitions (t → t+1, both steps valid).
    pub transitions: usize,
    /// (level, value) pairs of the clipped acceleration (m/s²).
    pub accel_quantiles: Vec<(f64, f64)>,
    /// (level, value) pairs of the clipped curvature (1/m).
    pub curvature_quantiles: Vec<(f64, f64)>,
    /// Histogram of the clipped acceleration (m/s²).
    pub accel_histogram: Histogram,
    /// Histogram of the clipped curvature (1/m).
    pub curvature_histogram: Histogram,
    /// Joint counts, accel-major: `[accel_bin * n_curvature_bins + curvature_bin]`.
    pub joint_counts: Vec<u64>,
    /// Unclipped actions outside the box in mundane scenarios.
    pub out_of_box_mundane: usize,
    /// Unclipped actions outside the box in event scenarios.
    pub out_of_box_event: usize,
    /// Share of all transitions that belong to event scenarios.
    pub event_transition_share: f64,
    /// Size of the top-`TOP_SHARE` set by extremeness max(|a|/6, |κ|/0.3).
    pub top_count: usize,
    /// How many of those come from event scenarios.
    pub top_from_events: usize,
    /// Their share of the top set.
    pub top_event_share: f64,
    /// Extremeness of the smallest transition in the top set.
    pub top_threshold: f64,
}

/// One SDC transition as the statistics see it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActionSample {
    pub accel: f32,
    pub curvature: f32,
    pub unclipped_out_of_box: bool,
    pub event_scenario: bool,
}

/// Extremeness of a clipped action: its larger normalised component.
pub fn extremeness(accel: f64, curvature: f64) -> f64 {
    (accel.abs() / 6.0).max(curvature.abs() / 0.3)
}

/// Linear-interpolation quantile of sorted data (numpy's default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

impl ActionStats {
    /// Statistics of samples in corpus order (the order breaks ties in the top set).
    pub fn from_samples(samples: &[ActionSample]) -> Self {
        let mut ah = Histogram::new(accel_edges());
        let mut ch = Histogram::new(curvature_edges());
        let nc = ch.counts.len();
        let mut joint = vec![0u64; ah.counts.len() * nc];
        let (mut acc, mut cur) = (
            Vec::with_capacity(samples.len()),
            Vec::with_capacity(samples.len()),
        );
        let (mut oob_m, mut oob_e, mut n_event) = (0, 0, 0);
        for s in samples {
            let (a, k) = (s.accel as f64, s.curvature as f64);
            ah.add(a);
            ch.add(k);
            if let (Some(i), Some(j)) = (ah.bin(a), ch.bin(k)) {
                joint[i * nc + j] += 1;
            }
            acc.push(a);
            cur.push(k);
            if s.unclipped_out_of_box {
                if s.event_scenario {
                    oob_e += 1;
                } else {
                    oob_m += 1;
                }
            }
            n_event += s.event_scenario as usize;
        }
        acc.sort_by(f64::total_cmp);
        cur.sort_by(f64::total_cmp);
        let mut ranked: Vec<(f64, usize)> = samples
            .iter()
            .enumerate()
            .map(|(i, s)| (extremeness(s.accel as f64, s.curvature as f64), i))
            .collect();
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let top_count = ((samples.len() as f64 * TOP_SHARE).ceil() as usize).min(samples.len());
        let top = &ranked[..top_count];
        let top_from_events = top
            .iter()
            .filter(|(_, i)| samples[*i].event_scenario)
            .count();
        Self {
            transitions: samples.len(),
            accel_quantiles: QUANTILES.iter().map(|&q| (q, quantile(&acc, q))).collect(),
            curvature_quantiles: QUANTILES.iter().map(|&q| (q, quantile(&cur, q))).collect(),
            accel_histogram: ah,
            curvature_histogram: ch,
            joint_counts: joint,
            out_of_box_mundane: oob_m,
            out_of_box_event: oob_e,
            event_transition_share: if samples.is_empty() {
                0.0
            } else {
                n_event as f64 / samples.len() as f64
            },
            top_count,
            top_from_events,
            top_event_share: if top_count == 0 {
                0.0
            } else {
                top_from_events as f64 / top_count as f64
            },
            top_threshold: top.last().map_or(0.0, |t| t.0),
        }
    }
}

/// What `generate` wrote and what the corpus holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthSummary {
    /// Scenarios written.
    pub scenarios: usize,
    /// The corpus seed.
    pub seed: u64,
    /// The shard files, in order.
    pub shards: Vec<PathBuf>,
    /// The `events.csv` sidecar.
    pub events_csv: PathBuf,
    /// Scenarios per map family.
    pub families: BTreeMap<String, usize>,
    /// Scenarios per event label ("none" for mundane).
    pub events: BTreeMap<String, usize>,
    /// Attempts made in total (≥ scenarios; each rejection costs one).
    pub attempts: usize,
    /// Rejected attempts by reason.
    pub rejections: BTreeMap<String, usize>,
    /// Statistics of the SDC's expert actions.
    pub actions: ActionStats,
}

/// A plain-text report of the corpus statistics.
pub fn report(s: &SynthSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "synthetic corpus: {} scenarios, seed {}, {} shards",
        s.scenarios,
        s.seed,
        s.shards.len()
    );
    let _ = writeln!(out, "families:");
    for (k, v) in &s.families {
        let _ = writeln!(
            out,
            "  {k:<22} {v:>7} ({:.1} %)",
            100.0 * *v as f64 / s.scenarios.max(1) as f64
        );
    }
    let _ = writeln!(out, "events:");
    for (k, v) in &s.events {
        let _ = writeln!(
            out,
            "  {k:<22} {v:>7} ({:.2} %)",
            100.0 * *v as f64 / s.scenarios.max(1) as f64
        );
    }
    let _ = writeln!(
        out,
        "attempts: {} ({:.1} per scenario); rejections:",
        s.attempts,
        s.attempts as f64 / s.scenarios.max(1) as f64
    );
    for (k, v) in &s.rejections {
        let _ = writeln!(out, "  {k:<28} {v:>7}");
    }
    let a = &s.actions;
    let _ = writeln!(
        out,
        "expert SDC actions (bicycle inverse, clipped), {} transitions:",
        a.transitions
    );
    let _ = writeln!(out, "  quantile   accel (m/s²)   curvature (1/m)");
    for (qa, qc) in a.accel_quantiles.iter().zip(&a.curvature_quantiles) {
        let _ = writeln!(out, "  {:>7.3}   {:>11.3}   {:>14.4}", qa.0, qa.1, qc.1);
    }
    let _ = writeln!(
        out,
        "  unclipped outside the box: {} in mundane, {} in event scenarios",
        a.out_of_box_mundane, a.out_of_box_event
    );
    let _ = writeln!(
        out,
        "  top {:.0} % most extreme (max(|a|/6, |κ|/0.3) ≥ {:.3}): {} transitions, {} ({:.1} %) from event scenarios, which hold {:.1} % of all transitions",
        100.0 * TOP_SHARE,
        a.top_threshold,
        a.top_count,
        a.top_from_events,
        100.0 * a.top_event_share,
        100.0 * a.event_transition_share
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rarity_edges_match_the_method() {
        let a = accel_edges();
        assert_eq!(a.len() - 1, 72);
        assert_eq!((a[0], a[16], a[56], a[72]), (-6.0, -2.0, 2.0, 6.0));
        let c = curvature_edges();
        assert_eq!(c.len() - 1, 100);
        assert!((c[25] + 0.05).abs() < 1e-12 && (c[75] - 0.05).abs() < 1e-12);
        assert!(a.windows(2).all(|w| w[1] > w[0]) && c.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn last_bin_is_closed_and_outside_is_dropped() {
        let mut h = Histogram::new(accel_edges());
        h.add(6.0);
        h.add(-6.0);
        h.add(6.5);
        assert_eq!(h.counts[71], 1);
        assert_eq!(h.counts[0], 1);
        assert_eq!(h.counts.iter().sum::<u64>(), 2);
    }

    #[test]
    fn quantile_interpolates_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 1.0 / 3.0), 2.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
    }

    #[test]
    fn top_share_counts_event_provenance() {
        let mut samples: Vec<ActionSample> = (0..200)
            .map(|i| ActionSample {
                accel: (i % 10) as f32 * 0.1,
                curvature: 0.0,
                unclipped_out_of_box: false,
                event_scenario: false,
            })
            .collect();
        samples[7].accel = -5.0;
        samples[7].event_scenario = true;
        samples[9].curvature = 0.2;
        let st = ActionStats::from_samples(&samples);
        assert_eq!(st.top_count, 2);
        assert_eq!(st.top_from_events, 1);
        assert!((st.top_threshold - 0.2 / 0.3).abs() < 1e-6);
    }
}
