//! The CSV files of an evaluation: `episodes.csv` (one row per episode and protocol),
//! `table.csv` (one row per agent, seed and protocol, the published table's columns
//! first) and `comparison.csv` (our `all` rows against the published table, cell by
//! cell). Undefined values are written as empty cells, never as NaN.

use std::fmt::Write as _;
use std::path::Path;

use crate::aggregate::{AggregateRow, SeedLabel};
use crate::episode::EpisodeRecord;
use crate::error::{io_err, EvalError, Result};
use crate::metrics::{Metric, Protocol};
use crate::outcome::Outcome;
use crate::strata::Strata;

/// Family of the reference rows.
pub const REFERENCE_FAMILY: &str = "reference";

/// Family and scale of the study's agents (`paper-results.csv`, from the agent table
/// `scoring::agents`), `reference` for the built-in references, empty for anything else.
pub fn family_scale(agent: &str) -> (&'static str, &'static str) {
    if let Some(a) = scoring::agents::agent(agent) {
        return (a.family(), a.scale());
    }
    match agent {
        crate::policy::EXPERT_LOG_NAME
        | crate::policy::EXPERT_ACTIONS_NAME
        | crate::policy::CONSTANT_VELOCITY_NAME => (REFERENCE_FAMILY, ""),
        _ => ("", ""),
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A number with 4 decimals; empty when undefined or not finite.
pub fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.4}"),
        _ => String::new(),
    }
}

/// Splits one CSV line into fields (double-quoted fields may hold commas and `""`).
pub fn parse_csv_line(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    fields.push(cur);
    fields
}

/// Writes `text` to `path`, creating its folder.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    std::fs::write(path, text).map_err(io_err(path))
}

/// The header of `episodes.csv`.
pub fn episodes_header() -> Vec<String> {
    let mut h: Vec<String> = ["scenario_id", "agent", "seed", "protocol"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.extend(Metric::ALL.iter().map(|m| m.episode_column().to_string()));
    h.extend(["failed", "failure_step", "failure_reason"].map(String::from));
    h.extend(["collision_at_fault", "stratum", "event", "map_family"].map(String::from));
    h.extend(
        crate::metrics::OffroadClauses::NAMES
            .iter()
            .map(|n| format!("offroad_{n}_step")),
    );
    h.push("failure_cause".to_string());
    h
}

/// Writes the per-episode records with each scenario's stratum and labels.
pub fn write_episodes(path: &Path, records: &[EpisodeRecord], strata: &Strata) -> Result<()> {
    let mut s = episodes_header().join(",");
    s.push('\n');
    for r in records {
        let mut f = vec![
            csv_field(&r.scenario_id),
            csv_field(&r.agent),
            r.seed.to_string(),
            r.protocol.name().to_string(),
        ];
        f.extend(Metric::ALL.iter().map(|&m| {
            if m.is_rate() {
                r.value(m).map_or(String::new(), |v| format!("{}", v as u8))
            } else {
                num(r.value(m))
            }
        }));
        f.push(if r.failure.is_some() { "1" } else { "0" }.to_string());
        f.push(
            r.failure
                .as_ref()
                .and_then(|x| x.step)
                .map_or(String::new(), |t| t.to_string()),
        );
        f.push(csv_field(
            r.failure.as_ref().map_or("", |x| x.reason.as_str()),
        ));
        f.push(
            r.collision_at_fault
                .map_or(String::new(), |b| u8::from(b).to_string()),
        );
        f.push(csv_field(&strata.names[strata.stratum_of(&r.scenario_id)]));
        let label = strata.label(&r.scenario_id);
        f.push(csv_field(label.map_or("", |l| l.event.as_str())));
        f.push(csv_field(label.map_or("", |l| l.map_family.as_str())));
        // The clauses' first steps (study records; empty where a clause never fired).
        let steps = r
            .offroad_clauses
            .map(|c| c.first_steps())
            .unwrap_or_default();
        f.extend(
            steps
                .iter()
                .map(|t| t.map_or(String::new(), |t| t.to_string())),
        );
        f.push(csv_field(r.failure_cause.as_deref().unwrap_or("")));
        let _ = writeln!(s, "{}", f.join(","));
    }
    write_file(path, &s)
}

/// The header of `table.csv`: the published columns, then the run's columns, then the
/// interval bounds of each metric.
pub fn table_header() -> Vec<String> {
    let mut h: Vec<String> = vec!["agent".into(), "family".into(), "scale".into()];
    h.extend(Metric::ALL.iter().map(|m| m.column().to_string()));
    h.push(Outcome::AtFaultCollision.column().to_string());
    h.extend(
        [
            "protocol",
            "stratum",
            "seed",
            "episodes",
            "failures",
            "successes",
            "seeds",
            "interval",
        ]
        .map(String::from),
    );
    for o in Outcome::ALL {
        h.push(format!("{}_lo", o.column()));
        h.push(format!("{}_hi", o.column()));
    }
    for o in Outcome::ALL {
        h.push(format!("{}_seeds", o.column()));
    }
    h
}

/// Writes the aggregated rows.
pub fn write_table(path: &Path, rows: &[AggregateRow]) -> Result<()> {
    let mut s = table_header().join(",");
    s.push('\n');
    for r in rows {
        let (family, scale) = family_scale(&r.agent);
        let mut f = vec![csv_field(&r.agent), family.to_string(), scale.to_string()];
        f.extend(Outcome::ALL.iter().map(|&o| num(r.outcome(o).value)));
        f.extend([
            r.protocol.name().to_string(),
            csv_field(&r.stratum),
            r.seed.to_string(),
            r.episodes.to_string(),
            r.failures.to_string(),
            r.successes.to_string(),
            r.seeds.to_string(),
            r.interval_kind.name().to_string(),
        ]);
        for o in Outcome::ALL {
            let iv = r.outcome(o).interval;
            f.push(num(iv.map(|i| i.lo)));
            f.push(num(iv.map(|i| i.hi)));
        }
        f.extend(Outcome::ALL.iter().map(|&o| r.outcome(o).seeds.to_string()));
        let _ = writeln!(s, "{}", f.join(","));
    }
    write_file(path, &s)
}

/// One row of the published table.
#[derive(Debug, Clone, PartialEq)]
pub struct PublishedRow {
    /// The agent's name.
    pub agent: String,
    /// The agent's family (`baseline`, `heuristic`, …); empty without a `family` column.
    pub family: String,
    /// The scoring scale (`timestep`, `scenario`); empty for baselines or without the column.
    pub scale: String,
    /// Indexed by [`Metric::index`].
    pub values: [Option<f64>; 9],
}

/// Reads a table in the published columns (`paper-results.csv`, `results/paper_table.csv`).
pub fn read_published(path: &Path) -> Result<Vec<PublishedRow>> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let csv_err = |line: usize, reason: String| EvalError::Csv {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| csv_err(1, "empty file".into()))?;
    let header = parse_csv_line(header);
    let col = |name: &str| header.iter().position(|h| h.trim() == name);
    let agent_col = col("agent").ok_or_else(|| csv_err(1, "no `agent` column".into()))?;
    let metric_cols: Vec<(Metric, usize)> = Metric::ALL
        .iter()
        .map(|&m| {
            col(m.column())
                .map(|c| (m, c))
                .ok_or_else(|| csv_err(1, format!("no `{}` column", m.column())))
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (i, line) in lines {
        let f = parse_csv_line(line);
        if f.len() != header.len() {
            return Err(csv_err(
                i + 1,
                format!("{} fields, header has {}", f.len(), header.len()),
            ));
        }
        let mut values = [None; 9];
        for &(m, c) in &metric_cols {
            let cell = f[c].trim();
            if !cell.is_empty() {
                values[m.index()] =
                    Some(cell.parse::<f64>().map_err(|e| {
                        csv_err(i + 1, format!("`{}` = {cell:?}: {e}", m.column()))
                    })?);
            }
        }
        let get = |name: &str| col(name).map_or(String::new(), |c| f[c].trim().to_string());
        rows.push(PublishedRow {
            agent: f[agent_col].trim().to_string(),
            family: get("family"),
            scale: get("scale"),
            values,
        });
    }
    Ok(rows)
}

/// One cell of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// The agent compared.
    pub agent: String,
    /// The protocol of our value (the published ones follow `study`).
    pub protocol: Protocol,
    /// The metric compared.
    pub metric: Metric,
    /// Our `all` row's estimate.
    pub ours: Option<f64>,
    /// Lower end of our interval.
    pub ours_lo: Option<f64>,
    /// Upper end of our interval.
    pub ours_hi: Option<f64>,
    /// The published value.
    pub published: Option<f64>,
    /// ours − published.
    pub difference: Option<f64>,
}

/// Compares our `all` rows (the whole evaluation: the `all` or prevalence-weighted `total`
/// stratum) with the published rows of the same agent, every metric of both protocols (the
/// published numbers follow the `study` protocol). Agents the published table lacks (the
/// references) are not compared. Whether a published value falls inside our interval is
/// not reported: it rewards wide intervals; the paired effects are compared instead
/// ([`crate::effects`]).
pub fn compare(rows: &[AggregateRow], published: &[PublishedRow]) -> Vec<ComparisonRow> {
    let mut out = Vec::new();
    let whole = |r: &&AggregateRow| {
        r.seed == SeedLabel::All
            && (r.stratum == crate::strata::ALL_STRATUM || r.stratum == crate::strata::TOTAL)
    };
    for r in rows.iter().filter(whole) {
        let Some(p) = published.iter().find(|p| p.agent == r.agent) else {
            continue;
        };
        for m in Metric::ALL {
            let s = r.metric(m);
            let pv = p.values[m.index()];
            out.push(ComparisonRow {
                agent: r.agent.clone(),
                protocol: r.protocol,
                metric: m,
                ours: s.value,
                ours_lo: s.interval.map(|i| i.lo),
                ours_hi: s.interval.map(|i| i.hi),
                published: pv,
                difference: s.value.zip(pv).map(|(a, b)| a - b),
            });
        }
    }
    out
}

/// The header of `comparison.csv`.
pub const COMPARISON_HEADER: [&str; 8] = [
    "agent",
    "protocol",
    "metric",
    "ours",
    "ours_lo",
    "ours_hi",
    "published",
    "difference",
];

/// Writes the comparison.
pub fn write_comparison(path: &Path, rows: &[ComparisonRow]) -> Result<()> {
    let mut s = COMPARISON_HEADER.join(",");
    s.push('\n');
    for r in rows {
        let f = [
            csv_field(&r.agent),
            r.protocol.name().to_string(),
            r.metric.column().to_string(),
            num(r.ours),
            num(r.ours_lo),
            num(r.ours_hi),
            num(r.published),
            num(r.difference),
        ];
        let _ = writeln!(s, "{}", f.join(","));
    }
    write_file(path, &s)
}
