//! The report's figures, drawn with the `plot` crate: safety bars (collision and off-road
//! rates of the `all` rows with their intervals, each seed's value as a dot over its
//! bar), safety versus planning (success rate against progression), a radar of
//! normalised metrics, and the forest plot of paired effects.

use std::path::Path;

use plot::{Bar, BarMarks, LabelledPoint};

pub use plot::ForestRow;

use crate::aggregate::{AggregateRow, SeedLabel};
use crate::error::Result;
use crate::metrics::{Metric, Protocol};

fn all_rows(rows: &[AggregateRow], protocol: Protocol) -> Vec<&AggregateRow> {
    rows.iter()
        .filter(|r| r.seed == SeedLabel::All && r.protocol == protocol)
        .collect()
}

/// The defined values of `m` in the seed rows of `agent` under `protocol`, by seed.
pub fn seed_values(rows: &[AggregateRow], agent: &str, protocol: Protocol, m: Metric) -> Vec<f64> {
    let mut seeds: Vec<(u64, f64)> = rows
        .iter()
        .filter(|r| r.agent == agent && r.protocol == protocol)
        .filter_map(|r| match r.seed {
            SeedLabel::Seed(s) => Some((s, r.metric(m).value?)),
            SeedLabel::All => None,
        })
        .collect();
    seeds.sort_by_key(|&(s, _)| s);
    seeds.into_iter().map(|(_, v)| v).collect()
}

/// The bar of `m` for the `all` row `r`, with the values of its seeds in `rows`.
fn bar(rows: &[AggregateRow], r: &AggregateRow, m: Metric, label: &str) -> Bar {
    let s = r.metric(m);
    Bar {
        label: label.to_string(),
        value: s.value.unwrap_or(0.0),
        interval: s.interval.map(|i| (i.lo, i.hi)),
        points: seed_values(rows, &r.agent, r.protocol, m),
    }
}

/// What the safety bars' dots and whiskers are.
const SAFETY_MARKS: BarMarks<'static> = BarMarks {
    points: "one seed",
    interval: "95 % interval",
};

/// Collision and off-road rate per agent (the `all` row) with interval whiskers and a
/// dot per seed, agents as rows named on the left.
pub fn safety_bars(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let groups: Vec<(String, Vec<Bar>)> = all_rows(rows, protocol)
        .into_iter()
        .map(|r| {
            (
                r.agent.clone(),
                vec![
                    bar(rows, r, Metric::CollisionRate, "Collision"),
                    bar(rows, r, Metric::OffroadRate, "Off-road"),
                ],
            )
        })
        .collect();
    plot::grouped_bars(
        path,
        &format!("Safety ({} protocol)", protocol.name()),
        "rate (%)",
        &groups,
        &SAFETY_MARKS,
    )?;
    Ok(())
}

/// Success rate (safety) against progression (planning), one labelled point per agent.
pub fn safety_vs_planning(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let points: Vec<LabelledPoint> = all_rows(rows, protocol)
        .into_iter()
        .filter_map(|r| {
            Some(LabelledPoint {
                label: r.agent.clone(),
                x: r.metric(Metric::SuccessRate).value?,
                y: r.metric(Metric::Progression).value?,
            })
        })
        .collect();
    plot::labelled_scatter(
        path,
        &format!("Safety vs planning ({} protocol)", protocol.name()),
        "success rate (%)",
        "progression (m)",
        &points,
    )?;
    Ok(())
}

/// Per metric, the agents' values mapped to [0, 1] with 1 = best (min-max over agents,
/// costs inverted); all agents get 1 where they tie, 0 where undefined.
pub fn normalised(rows: &[&AggregateRow]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; Metric::ALL.len()]; rows.len()];
    for m in Metric::ALL {
        let vals: Vec<Option<f64>> = rows.iter().map(|r| r.metric(m).value).collect();
        let defined = vals.iter().flatten();
        let lo = defined.clone().fold(f64::INFINITY, |a, &b| a.min(b));
        let hi = defined.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        for (k, v) in vals.iter().enumerate() {
            out[k][m.index()] = match v {
                None => 0.0,
                Some(_) if hi - lo < 1e-12 => 1.0,
                Some(v) if m.higher_is_better() => (v - lo) / (hi - lo),
                Some(v) => (hi - v) / (hi - lo),
            };
        }
    }
    out
}

/// Radar chart of the nine metrics, normalised with [`normalised`].
pub fn radar(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let rs = all_rows(rows, protocol);
    let norm = normalised(&rs);
    let axes: Vec<String> = Metric::ALL.iter().map(|m| m.label().to_string()).collect();
    let series: Vec<(String, Vec<f64>)> = rs
        .iter()
        .zip(norm)
        .map(|(r, v)| (r.agent.clone(), v))
        .collect();
    plot::radar(
        path,
        &format!(
            "Normalised metrics ({} protocol, 1 = best)",
            protocol.name()
        ),
        &axes,
        &series,
    )?;
    Ok(())
}

/// Forest plot of paired effects: one line per [`ForestRow`] (a dot at Δ, a whisker over
/// its interval) under a heading per group (e.g. a stratum), a vertical line at Δ = 0,
/// and each effect written out on the right. The canvas grows taller with the rows.
pub fn forest_plot(path: &Path, title: &str, x_label: &str, rows: &[ForestRow]) -> Result<()> {
    plot::forest(path, title, x_label, rows)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aggregate::{Interval, IntervalKind, MetricSummary};

    fn row(agent: &str, seed: SeedLabel, collision: f64) -> AggregateRow {
        let mut metrics = [MetricSummary::default(); 9];
        metrics[Metric::CollisionRate.index()] = MetricSummary {
            value: Some(collision),
            interval: Some(Interval {
                lo: collision - 20.0,
                hi: collision + 20.0,
            }),
        };
        metrics[Metric::OffroadRate.index()].value = Some(collision / 2.0);
        AggregateRow {
            agent: agent.into(),
            protocol: Protocol::Study,
            seed,
            episodes: 200,
            failures: 0,
            successes: 100,
            seeds: 1,
            interval_kind: IntervalKind::Bootstrap,
            metrics,
        }
    }

    /// Two agents: CQL+BC over three seeds, Constant velocity over one.
    fn rows() -> Vec<AggregateRow> {
        vec![
            row("Constant velocity", SeedLabel::Seed(0), 36.0),
            row("Constant velocity", SeedLabel::All, 36.0),
            row("CQL+BC", SeedLabel::Seed(2), 70.0),
            row("CQL+BC", SeedLabel::Seed(0), 20.0),
            row("CQL+BC", SeedLabel::Seed(1), 44.0),
            row("CQL+BC", SeedLabel::All, 44.7),
        ]
    }

    #[test]
    fn seed_values_come_from_the_seed_rows_in_seed_order() {
        let rows = rows();
        let got = seed_values(&rows, "CQL+BC", Protocol::Study, Metric::CollisionRate);
        assert_eq!(got, vec![20.0, 44.0, 70.0]);
        assert!(seed_values(&rows, "CQL+BC", Protocol::Waymax, Metric::CollisionRate).is_empty());
    }

    #[test]
    fn safety_bars_and_forest_write_pngs_of_their_size() {
        let dir = tempfile::tempdir().unwrap();
        let bars = dir.path().join("bars.png");
        safety_bars(&bars, &rows(), Protocol::Study).unwrap();
        let forest = dir.path().join("forest.png");
        let effects = vec![ForestRow {
            label: "CQL-E".into(),
            group: "all".into(),
            delta: -27.7,
            lo: -66.5,
            hi: -4.2,
        }];
        forest_plot(&forest, "effects", "Δ collision (pp)", &effects).unwrap();
        for p in [&bars, &forest] {
            assert_eq!(plot::png_size(p).unwrap(), plot::SIZE, "{}", p.display());
            assert!(
                p.metadata().unwrap().len() > 5000,
                "{} is blank",
                p.display()
            );
        }
    }
}
