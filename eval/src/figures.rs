//! The report's figures, drawn with the `plot` crate from the `all` rows of one
//! protocol: safety bars (collision and off-road rates with their intervals), safety
//! versus planning (success rate against progression) and a radar of normalised metrics.

use std::path::Path;

use plot::{Bar, LabelledPoint};

use crate::aggregate::{AggregateRow, SeedLabel};
use crate::error::Result;
use crate::metrics::{Metric, Protocol};

fn all_rows(rows: &[AggregateRow], protocol: Protocol) -> Vec<&AggregateRow> {
    rows.iter()
        .filter(|r| r.seed == SeedLabel::All && r.protocol == protocol)
        .collect()
}

fn bar(r: &AggregateRow, m: Metric, label: &str) -> Bar {
    let s = r.metric(m);
    Bar {
        label: label.to_string(),
        value: s.value.unwrap_or(0.0),
        interval: s.interval.map(|i| (i.lo, i.hi)),
    }
}

/// Collision and off-road rate per agent with interval whiskers.
pub fn safety_bars(path: &Path, rows: &[AggregateRow], protocol: Protocol) -> Result<()> {
    let groups: Vec<(String, Vec<Bar>)> = all_rows(rows, protocol)
        .into_iter()
        .map(|r| {
            (
                r.agent.clone(),
                vec![
                    bar(r, Metric::CollisionRate, "Collision"),
                    bar(r, Metric::OffroadRate, "Off-road"),
                ],
            )
        })
        .collect();
    plot::grouped_bars(
        path,
        &format!("Safety ({} protocol, 95 % intervals)", protocol.name()),
        "rate (%)",
        &groups,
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
