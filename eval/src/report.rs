//! `report.md`: a free-text header (the orchestrator adds run metadata and training
//! curves), the `all` rows of both protocols with their intervals, failures, the
//! comparison with the published table and links to the figures.

use std::fmt::Write as _;
use std::path::Path;

use crate::aggregate::{AggregateRow, SeedLabel};
use crate::error::{io_err, Result};
use crate::metrics::Protocol;
use crate::outcome::Outcome;
use crate::table::{family_scale, ComparisonRow};

fn cell(v: Option<f64>, iv: Option<(f64, f64)>) -> String {
    match (v.filter(|x| x.is_finite()), iv) {
        (None, _) => "–".to_string(),
        (Some(v), Some((lo, hi))) => format!("{v:.2} [{lo:.2}, {hi:.2}]"),
        (Some(v), None) => format!("{v:.2}"),
    }
}

/// The markdown results table of one protocol and stratum (`all` rows).
pub fn results_markdown(rows: &[AggregateRow], protocol: Protocol, stratum: &str) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "| agent | family | scale | episodes | failures | successes | seeds |"
    );
    for o in Outcome::ALL {
        let _ = write!(s, " {} |", o.label());
    }
    s.push('\n');
    s.push_str(&"|---".repeat(7 + Outcome::ALL.len()));
    s.push_str("|\n");
    for r in rows
        .iter()
        .filter(|r| r.seed == SeedLabel::All && r.protocol == protocol && r.stratum == stratum)
    {
        let (family, scale) = family_scale(&r.agent);
        let _ = write!(
            s,
            "| {} | {family} | {scale} | {} | {} | {} | {} |",
            r.agent, r.episodes, r.failures, r.successes, r.seeds
        );
        for o in Outcome::ALL {
            let ms = r.outcome(o);
            // A metric that fewer seeds define than the row has says so.
            let fewer = if ms.seeds < r.seeds && ms.value.is_some() {
                format!(" ({} of {} seeds)", ms.seeds, r.seeds)
            } else {
                String::new()
            };
            let _ = write!(
                s,
                " {}{fewer} |",
                cell(ms.value, ms.interval.map(|i| (i.lo, i.hi)))
            );
        }
        s.push('\n');
    }
    s
}

/// The per-seed rates of one protocol (whole evaluation), with Wilson intervals.
pub fn per_seed_markdown(rows: &[AggregateRow], protocol: Protocol, stratum: &str) -> String {
    let rates: Vec<Outcome> = Outcome::ALL.into_iter().filter(|o| o.is_rate()).collect();
    let mut s = String::from("| agent | seed | episodes | failures |");
    for o in &rates {
        let _ = write!(s, " {} |", o.label());
    }
    s.push('\n');
    s.push_str(&"|---".repeat(4 + rates.len()));
    s.push_str("|\n");
    for r in rows.iter().filter(|r| {
        matches!(r.seed, SeedLabel::Seed(_)) && r.protocol == protocol && r.stratum == stratum
    }) {
        let _ = write!(
            s,
            "| {} | {} | {} | {} |",
            r.agent, r.seed, r.episodes, r.failures
        );
        for &o in &rates {
            let ms = r.outcome(o);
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

/// What `report.md` holds besides the tables: ready-made sections (title, markdown) placed
/// after the results, and the figures (caption, path relative to the report).
#[derive(Debug, Clone, Default)]
pub struct ReportParts {
    /// The strata slots to tabulate (`all`, or `total` and each stratum).
    pub strata: Vec<String>,
    /// Sections after the results and before the published comparison.
    pub sections: Vec<(String, String)>,
    /// The closing section (findings).
    pub findings: String,
    /// Figures as (caption, path relative to the report).
    pub figures: Vec<(String, String)>,
}

/// Writes `report.md`: `header`, the results of both protocols per stratum, the per-seed
/// rates, the sections, the comparison with the published table, the figures, the findings.
pub fn write_report(
    path: &Path,
    header: &str,
    rows: &[AggregateRow],
    comparison: &[ComparisonRow],
    parts: &ReportParts,
) -> Result<()> {
    let mut s = String::new();
    s.push_str(header.trim_end());
    s.push_str("\n\n");
    s.push_str(
        "Cells read `mean [95 % CI]`. Agent rows: the mean over seeds with a hierarchical percentile \
         bootstrap (seeds, then scenarios within each stratum; `statistics.md`), so intervals of rates \
         stay inside [0, 100]; per-seed rates: Wilson intervals. Every rate counts every episode (an \
         episode that failed before simulating counts as flagged, never as absent); under the `study` \
         protocol the non-rate metrics pool the successful episodes of all seeds (`successes`); `–` = \
         undefined, never 0; `(k of n seeds)` marks a metric fewer seeds define.\n\n",
    );
    let strata = if parts.strata.is_empty() {
        vec![crate::strata::ALL_STRATUM.to_string()]
    } else {
        parts.strata.clone()
    };
    for protocol in [Protocol::Study, Protocol::Waymax] {
        for stratum in &strata {
            let _ = writeln!(
                s,
                "## Results, `{}` protocol, stratum `{stratum}`\n",
                protocol.name()
            );
            s.push_str(&results_markdown(rows, protocol, stratum));
            s.push('\n');
        }
    }
    let _ = writeln!(
        s,
        "## Per-seed rates, `study` protocol, stratum `{}`\n",
        strata[0]
    );
    s.push_str(&per_seed_markdown(rows, Protocol::Study, &strata[0]));
    s.push('\n');
    for (title, body) in &parts.sections {
        let _ = writeln!(s, "## {title}\n");
        s.push_str(body.trim_end());
        s.push_str("\n\n");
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
    if !parts.figures.is_empty() {
        s.push_str("## Figures\n\n");
        for (caption, rel) in &parts.figures {
            let _ = writeln!(s, "![{caption}]({rel})\n");
        }
    }
    if !parts.findings.is_empty() {
        s.push_str("## Findings\n\n");
        s.push_str(parts.findings.trim_end());
        s.push('\n');
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    std::fs::write(path, s).map_err(io_err(path))
}
