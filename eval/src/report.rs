//! `report.md`: a free-text header (the orchestrator adds run metadata and training
//! curves), the `all` rows of both protocols with their intervals, failures, the
//! comparison with the published table and links to the figures.

use std::fmt::Write as _;
use std::path::Path;

use crate::aggregate::{AggregateRow, SeedLabel};
use crate::error::{io_err, Result};
use crate::metrics::{Metric, Protocol};
use crate::table::{family_scale, ComparisonRow};

fn cell(v: Option<f64>, iv: Option<(f64, f64)>) -> String {
    match (v.filter(|x| x.is_finite()), iv) {
        (None, _) => "–".to_string(),
        (Some(v), Some((lo, hi))) => format!("{v:.2} [{lo:.2}, {hi:.2}]"),
        (Some(v), None) => format!("{v:.2}"),
    }
}

/// The markdown results table of one protocol (`all` rows).
pub fn results_markdown(rows: &[AggregateRow], protocol: Protocol) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "| agent | family | scale | episodes | failures | successes | seeds |"
    );
    for m in Metric::ALL {
        let _ = write!(s, " {} |", m.label());
    }
    s.push('\n');
    s.push_str(&"|---".repeat(7 + Metric::ALL.len()));
    s.push_str("|\n");
    for r in rows
        .iter()
        .filter(|r| r.seed == SeedLabel::All && r.protocol == protocol)
    {
        let (family, scale) = family_scale(&r.agent);
        let _ = write!(
            s,
            "| {} | {family} | {scale} | {} | {} | {} | {} |",
            r.agent, r.episodes, r.failures, r.successes, r.seeds
        );
        for m in Metric::ALL {
            let ms = r.metric(m);
            let _ = write!(
                s,
                " {} |",
                cell(ms.value, ms.interval.map(|i| (i.lo, i.hi)))
            );
        }
        s.push('\n');
    }
    s
}

/// The markdown comparison of one protocol: ours, published, difference per cell.
pub fn comparison_markdown(cmp: &[ComparisonRow], protocol: Protocol) -> String {
    let rows: Vec<&ComparisonRow> = cmp.iter().filter(|c| c.protocol == protocol).collect();
    let mut s = String::new();
    let inside = rows
        .iter()
        .filter(|c| c.published_inside_interval == Some(true))
        .count();
    let tested = rows
        .iter()
        .filter(|c| c.published_inside_interval.is_some())
        .count();
    let _ = writeln!(
        s,
        "Published value inside our 95 % interval in {inside} of {tested} cells with an interval.\n"
    );
    s.push_str(
        "| agent | metric | ours [95 % CI] | published | difference |\n|---|---|---|---|---|\n",
    );
    for c in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            c.agent,
            c.metric.column(),
            cell(c.ours, c.ours_lo.zip(c.ours_hi)),
            c.published.map_or("–".into(), |v| format!("{v:.2}")),
            c.difference.map_or("–".into(), |v| format!("{v:+.2}")),
        );
    }
    s
}

/// Writes `report.md`: `header`, the results of both protocols, the comparison and the
/// figures (caption, path relative to the report).
pub fn write_report(
    path: &Path,
    header: &str,
    rows: &[AggregateRow],
    comparison: &[ComparisonRow],
    figures: &[(String, String)],
) -> Result<()> {
    let mut s = String::new();
    s.push_str(header.trim_end());
    s.push_str("\n\n");
    s.push_str(
        "Cells read `mean [95 % CI]`: over seeds, a t-interval of the seed means (one seed: a \
         percentile bootstrap over episodes, 1,000 resamples). Under the `study` protocol the \
         non-rate metrics average the successful episodes only (`successes`); `–` = undefined \
         (no episode to average), never 0. Failed episodes are counted, never dropped.\n\n",
    );
    for protocol in [Protocol::Study, Protocol::Waymax] {
        let _ = writeln!(s, "## Results, `{}` protocol\n", protocol.name());
        s.push_str(&results_markdown(rows, protocol));
        s.push('\n');
    }
    for protocol in [Protocol::Study, Protocol::Waymax] {
        if comparison.iter().any(|c| c.protocol == protocol) {
            let _ = writeln!(
                s,
                "## Comparison with the published table, `{}` protocol\n",
                protocol.name()
            );
            if protocol == Protocol::Waymax {
                s.push_str("The published numbers follow the `study` protocol; this comparison is for reference only.\n\n");
            }
            s.push_str(&comparison_markdown(comparison, protocol));
            s.push('\n');
        }
    }
    if !figures.is_empty() {
        s.push_str("## Figures\n\n");
        for (caption, rel) in figures {
            let _ = writeln!(s, "![{caption}]({rel})\n");
        }
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    std::fs::write(path, s).map_err(io_err(path))
}
