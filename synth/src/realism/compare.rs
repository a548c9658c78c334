//! A synthetic corpus beside a real one: the table (markdown and CSV) and the histograms
//! (the share of each corpus per bin, for side-by-side bars).

use super::scenario_stats::ScenarioStats;
use super::summary::{summarize, Statistic};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One table row: a statistic in both corpora.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The statistic's name.
    pub statistic: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its value on the synthetic corpus.
    pub synthetic: Option<f64>,
    /// Its value on the real scenes.
    pub real: Option<f64>,
}

/// The rows of the side-by-side table ([`summarize`] order).
pub fn table(synthetic: &[ScenarioStats], real: &[ScenarioStats]) -> Vec<Row> {
    summarize(synthetic)
        .into_iter()
        .zip(summarize(real))
        .map(|(s, r): (Statistic, Statistic)| Row {
            statistic: s.name,
            unit: s.unit,
            synthetic: s.value,
            real: r.value,
        })
        .collect()
}

fn cell(v: Option<f64>) -> String {
    match v {
        None => "n/a".into(),
        Some(x) if x == x.round() && x.abs() < 1e6 => format!("{x:.0}"),
        Some(x) if x.abs() >= 10.0 => format!("{x:.1}"),
        Some(x) if x.abs() >= 0.1 => format!("{x:.2}"),
        Some(x) => format!("{x:.4}"),
    }
}

/// The table as GitHub markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from("| statistic | unit | synthetic | real WOMD |\n|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.statistic,
            r.unit,
            cell(r.synthetic),
            cell(r.real)
        );
    }
    out
}

/// The table as CSV (`statistic,unit,synthetic,real`; empty cells where not measurable).
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from("statistic,unit,synthetic,real\n");
    let num = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for r in rows {
        let _ = writeln!(
            out,
            "\"{}\",{},{},{}",
            r.statistic.replace('"', "\"\""),
            r.unit,
            num(r.synthetic),
            num(r.real)
        );
    }
    out
}

/// One histogram of both corpora on shared bins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SideBySide {
    /// File stem of the figure.
    pub name: &'static str,
    /// The figure's title.
    pub title: &'static str,
    /// The x axis label.
    pub x_label: &'static str,
    /// Bin edges; values outside fall into the first or last bin.
    pub edges: Vec<f64>,
    /// Share of each corpus's values per bin (each sums to 1, or is all zero when empty).
    pub synthetic: Vec<f64>,
    /// The same for the real scenes.
    pub real: Vec<f64>,
}

/// What one histogram plots, per scenario.
struct Spec {
    name: &'static str,
    title: &'static str,
    x_label: &'static str,
    edges: &'static [f64],
    values: fn(&ScenarioStats) -> Vec<f64>,
}

const SPECS: [Spec; 7] = [
    Spec {
        name: "progression",
        title: "SDC progression over the horizon (t = 10 → 90)",
        x_label: "straight-line distance (m)",
        edges: &[
            0.0, 5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0, 125.0, 150.0, 200.0,
        ],
        values: |s| s.progression_m.into_iter().collect(),
    },
    Spec {
        name: "sdc_speed",
        title: "SDC speed (all logged steps)",
        x_label: "speed (m/s)",
        edges: &[
            0.0, 0.5, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 35.0,
        ],
        values: |s| s.sdc_speeds.clone(),
    },
    Spec {
        name: "acceleration",
        title: "SDC expert acceleration",
        x_label: "acceleration (m/s²)",
        edges: &[
            -6.0, -3.0, -2.0, -1.0, -0.5, -0.1, 0.1, 0.5, 1.0, 2.0, 3.0, 6.0,
        ],
        values: |s| s.accels.clone(),
    },
    Spec {
        name: "curvature",
        title: "SDC expert curvature",
        x_label: "curvature (1/m)",
        edges: &[
            -0.3, -0.1, -0.05, -0.02, -0.005, 0.005, 0.02, 0.05, 0.1, 0.3,
        ],
        values: |s| s.curvatures.clone(),
    },
    Spec {
        name: "stationary",
        title: "Longest SDC run below 0.5 m/s",
        x_label: "duration (s)",
        edges: &[0.0, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 9.1],
        values: |s| vec![s.longest_stationary_s],
    },
    Spec {
        name: "tracks",
        title: "Tracks per scenario",
        x_label: "tracks",
        edges: &[0.0, 10.0, 20.0, 30.0, 40.0, 60.0, 80.0, 100.0, 130.0],
        values: |s| vec![s.objects_by_type.iter().sum::<usize>() as f64],
    },
    Spec {
        name: "road_edge_distance",
        title: "Minimum distance of the SDC's centre to a road edge",
        x_label: "distance (m)",
        edges: &[0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 20.0],
        values: |s| s.min_road_edge_m.into_iter().collect(),
    },
];

fn shares(edges: &[f64], values: impl Iterator<Item = f64>) -> Vec<f64> {
    let n = edges.len() - 1;
    let mut counts = vec![0.0; n];
    let mut total = 0.0;
    for v in values.filter(|v| v.is_finite()) {
        let b = edges
            .partition_point(|e| *e <= v)
            .saturating_sub(1)
            .min(n - 1);
        counts[b] += 1.0;
        total += 1.0;
    }
    if total > 0.0 {
        counts.iter_mut().for_each(|c| *c /= total);
    }
    counts
}

/// The report's histograms.
pub fn histograms(synthetic: &[ScenarioStats], real: &[ScenarioStats]) -> Vec<SideBySide> {
    SPECS
        .iter()
        .map(|sp| SideBySide {
            name: sp.name,
            title: sp.title,
            x_label: sp.x_label,
            edges: sp.edges.to_vec(),
            synthetic: shares(sp.edges, synthetic.iter().flat_map(sp.values)),
            real: shares(sp.edges, real.iter().flat_map(sp.values)),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_clamp_outliers_into_the_end_bins() {
        let s = shares(&[0.0, 1.0, 2.0], [-5.0, 0.5, 1.0, 9.0].into_iter());
        assert_eq!(s, vec![0.5, 0.5]);
        assert_eq!(shares(&[0.0, 1.0], std::iter::empty()), vec![0.0]);
    }

    #[test]
    fn cells_keep_integers_and_mark_missing_values() {
        assert_eq!(cell(None), "n/a");
        assert_eq!(cell(Some(8.0)), "8");
        assert_eq!(cell(Some(21.34)), "21.3");
        assert_eq!(cell(Some(0.375)), "0.38");
        assert_eq!(cell(Some(0.0123)), "0.0123");
    }
}
