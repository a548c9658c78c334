//! Action rarity (method §6.5–6.6): a non-uniform 2-D histogram of expert (acceleration,
//! curvature) over training transitions, spanning exactly the clipped action box; CQL-AR
//! = smoothed inverse frequency normalised by its training P99, CQL-ARS = the P95 of a
//! scenario's CQL-AR.
//!
//! Edges are built from integers (acceleration in units of 0.05 m/s², curvature in units
//! of 0.001 1/m) and converted once, so there is no float drift, no duplicate edge and no
//! zero-width bin. Bins are [lo, hi) except the last of each axis, which is closed.

use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};
use crate::keys::TransitionKeys;
use crate::scoreset::{ScoreKind, ScoreSet, TimestepTable};
use crate::stats::clip01;

/// (start, end, step) runs in integer units; consecutive runs share their boundary edge.
const ACCEL_RUNS: [(i32, i32, i32); 3] = [(-120, -40, 5), (-40, 40, 2), (40, 120, 5)];
/// Acceleration edge unit: 0.05 m/s² (so 0.25 = 5 units, 0.1 = 2 units).
const ACCEL_UNITS_PER_MPS2: f64 = 20.0;
const CURV_RUNS: [(i32, i32, i32); 3] = [(-300, -50, 10), (-50, 50, 2), (50, 300, 10)];
/// Curvature edge unit: 0.001 1/m (so 0.01 = 10 units, 0.002 = 2 units).
const CURV_UNITS_PER_INV_M: f64 = 1000.0;

/// Number of acceleration bins (16 + 40 + 16).
pub const NUM_ACCEL_BINS: usize = 72;
/// Number of curvature bins (25 + 50 + 25).
pub const NUM_CURV_BINS: usize = 100;

/// Timestep component names.
pub const COMPONENTS: [&str; 3] = ["bin_count", "inverse_frequency", "bin"];
/// Scenario component names.
pub const SCENARIO_COMPONENTS: [&str; 2] = ["mean_ar", "max_ar"];

fn edges(runs: &[(i32, i32, i32)], units: f64) -> Vec<f32> {
    let mut ints = Vec::new();
    for &(a, b, step) in runs {
        let mut v = a;
        while v < b {
            ints.push(v);
            v += step;
        }
    }
    if let Some(&(_, b, _)) = runs.last() {
        ints.push(b);
    }
    ints.into_iter()
        .map(|i| (i as f64 / units) as f32)
        .collect()
}

/// The acceleration edges (73 values from −6 to 6).
pub fn accel_edges() -> Vec<f32> {
    edges(&ACCEL_RUNS, ACCEL_UNITS_PER_MPS2)
}
/// The curvature edges (101 values from −0.3 to 0.3).
pub fn curvature_edges() -> Vec<f32> {
    edges(&CURV_RUNS, CURV_UNITS_PER_INV_M)
}

/// Bin of `v` for ascending `edges`: [lo, hi) except the last bin, closed; values outside
/// are clipped to the range first (actions are clipped to the box anyway).
pub fn bin_of(edges: &[f32], v: f32) -> usize {
    let nb = edges.len() - 1;
    let v = v.clamp(edges[0], edges[nb]);
    // Number of edges ≤ v, minus one, is the bin whose lo ≤ v < hi.
    edges
        .partition_point(|e| *e <= v)
        .saturating_sub(1)
        .min(nb - 1)
}

/// Counts of expert actions per bin, `[accel bin, curvature bin]` row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionHistogram {
    /// Acceleration bin edges, ascending (m/s²); one more than the acceleration bins.
    pub accel_edges: Vec<f32>,
    /// Curvature bin edges, ascending (1/m); one more than the curvature bins.
    pub curvature_edges: Vec<f32>,
    /// Count per bin, `[accel bin · curvature bins + curvature bin]`.
    pub counts: Vec<u64>,
}

impl Default for ActionHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl ActionHistogram {
    /// An empty histogram with the method's edges.
    pub fn new() -> Self {
        let (a, c) = (accel_edges(), curvature_edges());
        let n = (a.len() - 1) * (c.len() - 1);
        Self {
            accel_edges: a,
            curvature_edges: c,
            counts: vec![0; n],
        }
    }
    /// Flat bin index of an action.
    pub fn bin(&self, action: [f32; 2]) -> usize {
        bin_of(&self.accel_edges, action[0]) * (self.curvature_edges.len() - 1)
            + bin_of(&self.curvature_edges, action[1])
    }
    /// Counts one action.
    pub fn add(&mut self, action: [f32; 2]) {
        let b = self.bin(action);
        self.counts[b] += 1;
    }
    /// The count of an action's bin.
    pub fn count(&self, action: [f32; 2]) -> u64 {
        self.counts[self.bin(action)]
    }
}

/// Rarity configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RarityConfig {
    /// Smoothing k in w = 1/(count + k).
    pub smoothing: f64,
    /// w is divided by this quantile of w over training transitions (P99).
    pub normalise_quantile: f64,
    /// CQL-ARS = this quantile of the scenario's CQL-AR (P95).
    pub scenario_quantile: f64,
}

impl Default for RarityConfig {
    fn default() -> Self {
        Self {
            smoothing: 1.0,
            normalise_quantile: 0.99,
            scenario_quantile: 0.95,
        }
    }
}

impl RarityConfig {
    /// Range checks.
    pub fn validate(&self) -> Result<()> {
        if !(self.smoothing.is_finite() && self.smoothing > 0.0) {
            return Err(ScoringError::Config {
                field: "rarity.smoothing".into(),
                reason: format!("{} must be finite and > 0", self.smoothing),
            });
        }
        for (f, q) in [
            ("normalise_quantile", self.normalise_quantile),
            ("scenario_quantile", self.scenario_quantile),
        ] {
            if !(0.0..=1.0).contains(&q) {
                return Err(ScoringError::Config {
                    field: format!("rarity.{f}"),
                    reason: format!("{q} outside [0, 1]"),
                });
            }
        }
        Ok(())
    }
}

/// An expert action keyed by its transition.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionRow {
    /// The transition's scenario.
    pub scenario_id: String,
    /// The transition's step: the action takes the SDC from t to t+1.
    pub t: usize,
    /// [acceleration m/s², curvature 1/m], clipped to the box.
    pub action: [f32; 2],
}

/// The expert actions of a store's transitions (the stored, clipped labels).
pub fn actions_from_dataset(ds: &features::store::Dataset) -> Result<Vec<ActionRow>> {
    let mut out = Vec::with_capacity(ds.num_transitions());
    let mut buf = Vec::new();
    for e in ds.scenarios() {
        let indices: Vec<usize> = e.transitions.clone().collect();
        ds.for_each_transition(&indices, &mut buf, |k, tr| {
            let a = tr.current.action();
            out.push(ActionRow {
                scenario_id: e.id.clone(),
                t: ds.transition_step(indices[k]),
                action: [a.accel, a.curvature],
            });
        })?;
    }
    Ok(out)
}

/// The expert actions of a scenario's transitions ([`features::actions::expert_action`]).
pub fn actions_from_scenario(s: &womd::Scenario) -> Result<Vec<ActionRow>> {
    Ok(crate::keys::sdc_transition_steps(s)?
        .into_iter()
        .filter_map(|t| {
            features::actions::expert_action(s, t).map(|a| ActionRow {
                scenario_id: s.id.clone(),
                t,
                action: [a.accel, a.curvature],
            })
        })
        .collect())
}

/// The histogram of the training transitions among `actions` (checked: finite, known keys).
/// Histograms of disjoint parts of the actions [`ActionHistogram::merge`] into this one.
pub fn training_histogram(actions: &[ActionRow], keys: &TransitionKeys) -> Result<ActionHistogram> {
    let ctx = "rarity actions";
    let mut hist = ActionHistogram::new();
    for r in actions {
        if !r.action.iter().all(|v| v.is_finite()) {
            return Err(ScoringError::NonFinite {
                value: if r.action[0].is_finite() {
                    r.action[1]
                } else {
                    r.action[0]
                } as f64,
                scenario: r.scenario_id.clone(),
                t: Some(r.t),
                context: ctx.into(),
            });
        }
        let entry = keys
            .get(&r.scenario_id)
            .ok_or_else(|| ScoringError::UnknownKey {
                scenario: r.scenario_id.clone(),
                t: Some(r.t),
                context: ctx.into(),
            })?;
        if entry.train {
            hist.add(r.action);
        }
    }
    Ok(hist)
}

impl ActionHistogram {
    /// Adds the counts of another histogram with the same edges.
    pub fn merge(&mut self, other: &ActionHistogram) -> Result<()> {
        if other.accel_edges != self.accel_edges || other.curvature_edges != self.curvature_edges {
            return Err(ScoringError::Incompatible {
                context: "rarity histograms".into(),
                reason: "different bin edges".into(),
            });
        }
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        Ok(())
    }

    /// Actions counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Quantile `q` (numpy linear) of w = 1/(count + `smoothing`) over the counted actions,
    /// from the counts alone: an action's w depends only on its bin's count, so the sorted
    /// w values are each occupied bin's w repeated count times, largest counts first. The
    /// result is bit-identical to [`crate::stats::quantile`] over the per-action values.
    pub fn weight_quantile(&self, q: f64, smoothing: f64) -> Option<f64> {
        let n = self.total();
        if n == 0 {
            return None;
        }
        let mut occupied: Vec<u64> = self.counts.iter().copied().filter(|&c| c > 0).collect();
        occupied.sort_unstable_by(|a, b| b.cmp(a));
        let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
        let (lo, hi) = (h.floor() as u64, h.ceil() as u64);
        let value_at = |rank: u64| -> f64 {
            let mut seen = 0u64;
            for &c in &occupied {
                seen += c;
                if rank < seen {
                    return 1.0 / (c as f64 + smoothing);
                }
            }
            1.0 / (occupied[occupied.len() - 1] as f64 + smoothing)
        };
        let (vlo, vhi) = (value_at(lo), value_at(hi));
        Some(vlo + (vhi - vlo) * (h - lo as f64))
    }
}

/// CQL-AR and CQL-ARS for every key of `keys` from the expert actions (any order; exactly
/// the keys' transitions, each once). Returns the scores and the training histogram.
pub fn score_rarity(
    actions: &[ActionRow],
    keys: &TransitionKeys,
    cfg: &RarityConfig,
) -> Result<(ScoreSet, ActionHistogram)> {
    cfg.validate()?;
    let hist = training_histogram(actions, keys)?;
    let set = score_rarity_with(actions, keys, cfg, &hist)?;
    Ok((set, hist))
}

/// CQL-AR and CQL-ARS given the training histogram (e.g. merged from parts' histograms):
/// the P99 normaliser comes from the histogram ([`ActionHistogram::weight_quantile`]).
pub fn score_rarity_with(
    actions: &[ActionRow],
    keys: &TransitionKeys,
    cfg: &RarityConfig,
    hist: &ActionHistogram,
) -> Result<ScoreSet> {
    cfg.validate()?;
    let ctx = "rarity actions";
    let w = |a: [f32; 2]| 1.0 / (hist.count(a) as f64 + cfg.smoothing);
    let p = hist
        .weight_quantile(cfg.normalise_quantile, cfg.smoothing)
        .ok_or_else(|| ScoringError::Empty {
            context: ctx.into(),
            what: "the P99 of w over training transitions".into(),
        })?;
    let mut timestep = TimestepTable::with_capacity(COMPONENTS.len(), actions.len());
    for r in actions {
        if !keys.contains(&r.scenario_id, r.t) {
            return Err(ScoringError::UnknownKey {
                scenario: r.scenario_id.clone(),
                t: Some(r.t),
                context: ctx.into(),
            });
        }
        let wi = w(r.action);
        timestep.push(
            &r.scenario_id,
            r.t,
            clip01(wi / p) as f32,
            &[
                hist.count(r.action) as f32,
                wi as f32,
                hist.bin(r.action) as f32,
            ],
        );
    }
    let set = ScoreSet {
        kind: ScoreKind::Rarity,
        config: crate::to_json(cfg)?,
        seed: None,
        source_fingerprint: keys.fingerprint(),
        derived: serde_json::json!({
            "w_normaliser": p,
            "train_transitions": hist.total(),
            "occupied_bins": hist.counts.iter().filter(|c| **c > 0).count(),
        }),
        timestep_components: COMPONENTS.iter().map(|s| s.to_string()).collect(),
        scenario_components: SCENARIO_COMPONENTS.iter().map(|s| s.to_string()).collect(),
        timestep,
        scenario: Vec::new(),
    };
    let mut set = set.finish_timestep(keys)?;
    set.scenario = crate::ensemble::scenario_rows(&set, keys, cfg.scenario_quantile);
    set.finish(Some(keys))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::quantile;

    /// The largest f32 below `x`.
    fn next_down(x: f32) -> f32 {
        if x == 0.0 {
            -f32::from_bits(1)
        } else if x > 0.0 {
            f32::from_bits(x.to_bits() - 1)
        } else {
            f32::from_bits(x.to_bits() + 1)
        }
    }

    #[test]
    fn edges_are_exact_and_strictly_increasing() {
        let a = accel_edges();
        let c = curvature_edges();
        assert_eq!(a.len() - 1, NUM_ACCEL_BINS);
        assert_eq!(c.len() - 1, NUM_CURV_BINS);
        assert_eq!((a[0], a[72]), (-6.0, 6.0));
        assert_eq!((c[0], c[100]), (-0.3, 0.3));
        assert!(a.windows(2).all(|w| w[1] > w[0]));
        assert!(c.windows(2).all(|w| w[1] > w[0]));
        // The run boundaries and widths of the method.
        assert_eq!((a[16], a[56]), (-2.0, 2.0));
        assert_eq!(a[36], 0.0);
        assert!((a[1] - a[0] - 0.25).abs() < 1e-6 && (a[17] - a[16] - 0.1).abs() < 1e-6);
        assert_eq!((c[25], c[75]), (-0.05, 0.05));
        assert_eq!(c[50], 0.0);
        assert!((c[26] - c[25] - 0.002).abs() < 1e-7 && (c[1] - c[0] - 0.01).abs() < 1e-7);
        // Each edge is the f32 nearest the exact decimal.
        assert_eq!(a[17], 0.1f32 - 2.0);
        assert_eq!(c[27], -0.046f32);
    }

    #[test]
    fn every_bin_is_reachable_and_the_last_is_closed() {
        for e in [accel_edges(), curvature_edges()] {
            let nb = e.len() - 1;
            for b in 0..nb {
                // lo belongs to its own bin; so does the midpoint and the largest float below hi.
                assert_eq!(bin_of(&e, e[b]), b);
                assert_eq!(bin_of(&e, 0.5 * (e[b] + e[b + 1])), b);
                assert_eq!(
                    bin_of(&e, next_down(e[b + 1])),
                    b,
                    "just below hi of bin {b}"
                );
            }
            // The box edge (clipped actions) is in the last bin; beyond it clips there too.
            assert_eq!(bin_of(&e, e[nb]), nb - 1);
            assert_eq!(bin_of(&e, e[nb] * 2.0), nb - 1);
            assert_eq!(bin_of(&e, e[0] * 2.0), 0);
        }
        let h = ActionHistogram::new();
        assert_eq!(h.counts.len(), 7200);
        assert_eq!(h.bin([6.0, 0.3]), 7199);
        assert_eq!(h.bin([-6.0, -0.3]), 0);
    }

    #[test]
    fn weight_quantile_from_counts_equals_the_per_action_quantile() {
        // Counts 0..=9 spread over bins, a few q levels: the histogram's quantile is the
        // per-action one, bit for bit; merged halves give the whole.
        let mut h = ActionHistogram::new();
        let mut half = ActionHistogram::new();
        let mut w = Vec::new();
        for b in 0..300usize {
            let c = ((b * 7919) % 10) as u64;
            h.counts[b * 13] = c;
            half.counts[b * 13] = c / 2;
            for _ in 0..c {
                w.push(1.0 / (c as f64 + 1.0));
            }
        }
        for q in [0.0, 0.5, 0.95, 0.99, 0.999, 1.0] {
            assert_eq!(h.weight_quantile(q, 1.0), quantile(&w, q), "q = {q}");
        }
        let mut other = ActionHistogram::new();
        for (o, (a, b)) in other
            .counts
            .iter_mut()
            .zip(h.counts.iter().zip(&half.counts))
        {
            *o = a - b;
        }
        other.merge(&half).unwrap();
        assert_eq!(other, h);
        assert_eq!(ActionHistogram::new().weight_quantile(0.99, 1.0), None);
    }

    #[test]
    fn tiny_hand_made_action_set() {
        // Training: 3 actions in bin A = (0.0, 0.0), 1 in bin B = (5.0, 0.2). Held out: one
        // in an empty bin C = (-5.9, -0.29).
        let mut keys = TransitionKeys::new();
        keys.insert("train1", true, vec![0, 1, 2]).unwrap();
        keys.insert("train2", true, vec![7]).unwrap();
        keys.insert("test", false, vec![4]).unwrap();
        let row = |id: &str, t: usize, a: [f32; 2]| ActionRow {
            scenario_id: id.into(),
            t,
            action: a,
        };
        let actions = vec![
            row("test", 4, [-5.9, -0.29]),
            row("train1", 2, [0.05, 0.001]),
            row("train2", 7, [5.0, 0.2]),
            row("train1", 0, [0.0, 0.0]),
            row("train1", 1, [0.01, 0.0015]),
        ];
        let (s, h) = score_rarity(&actions, &keys, &RarityConfig::default()).unwrap();
        assert_eq!(h.counts.iter().sum::<u64>(), 4);
        // w: A → 1/4, B → 1/2, C → 1/1. Training w = [1/4, 1/4, 1/4, 1/2]; P99 (linear) =
        // 1/4 + 0.97·(1/4) = 0.4925.
        let p = 0.25 + 0.97 * 0.25;
        let ts = s.timestep_scores();
        let get = |id: &str, t: usize| ts[&(id.to_string(), t)] as f64;
        assert!((get("train1", 0) - 0.25 / p).abs() < 1e-6);
        assert!((get("train1", 2) - 0.25 / p).abs() < 1e-6);
        assert_eq!(get("train2", 7), 1.0);
        assert_eq!(get("test", 4), 1.0);
        // CQL-ARS of train1 = P95 of three equal scores.
        assert!((s.scenario_scores()["train1"] as f64 - 0.25 / p).abs() < 1e-6);
        assert_eq!(s.derived["occupied_bins"], 2);
        // A key outside the set is an error, and so is a missing one.
        let mut extra = actions.clone();
        extra.push(row("nope", 0, [0.0, 0.0]));
        assert!(matches!(
            score_rarity(&extra, &keys, &RarityConfig::default()),
            Err(ScoringError::UnknownKey { .. })
        ));
        assert!(matches!(
            score_rarity(&actions[1..], &keys, &RarityConfig::default()),
            Err(ScoringError::MissingKeys { .. })
        ));
    }
}
