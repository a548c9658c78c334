//! What each score picks: quantiles, histograms, Pearson and Spearman correlations between
//! scores over their shared keys, the top scenarios and transitions, and — given the
//! synthetic corpus' event labels — how strongly each score concentrates on event
//! scenarios (share of the top 5 % of scenarios that hold an event, and share of the top
//! 1 % of transitions within ±10 steps of an event, each against its uniform base rate).
//!
//! Ties at a top-k threshold are shared fractionally (the expectation under random
//! tie-breaking), so saturated scores (many exact 1s) are not flattered or penalised by
//! an arbitrary order.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{io_err, Result, ScoringError};
use crate::events::EventTable;
use crate::scoreset::{Level, ScoreSet};
use crate::stats::{mean, pearson, quantile_sorted, spearman};

/// Report knobs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportConfig {
    /// Keys listed per score in the top lists (20).
    pub top_n: usize,
    /// Equal-width bins of each score's histogram on [0, 1] (20).
    pub histogram_bins: usize,
    /// Share of scenarios in the "top" set for scenario-level concentration (5 %).
    pub top_scenario_share: f64,
    /// Share of transitions in the "top" set for timestep-level concentration (1 %).
    pub top_timestep_share: f64,
    /// A transition "hits" an event when |t − event_step| ≤ this (10 steps).
    pub event_window_steps: usize,
}

impl Default for ReportConfig {
    fn default() -> Self {
        Self {
            top_n: 20,
            histogram_bins: 20,
            top_scenario_share: 0.05,
            top_timestep_share: 0.01,
            event_window_steps: 10,
        }
    }
}

/// Distribution summary of one score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuantileRow {
    /// The agent name of the score (`CQL-H`, …).
    pub agent: String,
    /// Timestep or scenario scores.
    pub level: Level,
    /// Number of scores.
    pub n: usize,
    /// Their mean (0 when there are none).
    pub mean: f64,
    /// (q, value) for q in 0, 0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99, 1.
    pub quantiles: Vec<(f64, f64)>,
    /// Share of scores exactly 0.
    pub share_zero: f64,
    /// Share of scores exactly 1.
    pub share_one: f64,
}

/// Equal-width histogram of one score on [0, 1] (last bin closed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistogramData {
    /// The agent name of the score.
    pub agent: String,
    /// Timestep or scenario scores.
    pub level: Level,
    /// Bin edges `i / bins` for i in 0..=bins.
    pub edges: Vec<f64>,
    /// Scores per bin (`bins` entries).
    pub counts: Vec<u64>,
}

/// Correlation of two scores over their shared keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationRow {
    /// The first score's agent name.
    pub a: String,
    /// The second score's agent name.
    pub b: String,
    /// Timestep or scenario scores.
    pub level: Level,
    /// Keys both scores cover (the pairs correlated).
    pub shared: usize,
    /// Pearson correlation (`None` with fewer than two pairs or a constant side).
    pub pearson: Option<f64>,
    /// Spearman rank correlation (`None` as for `pearson`).
    pub spearman: Option<f64>,
}

/// Highest-scoring keys of one score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopList {
    /// The agent name of the score.
    pub agent: String,
    /// Timestep or scenario scores.
    pub level: Level,
    /// (scenario id, t for timestep level, score, event label if known).
    pub rows: Vec<(String, Option<usize>, f32, Option<String>)>,
}

/// Concentration of one score on labelled events.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConcentrationRow {
    /// The agent name of the score.
    pub agent: String,
    /// Timestep keys (hit: within the event window of the event step) or scenario keys
    /// (hit: the scenario holds an event).
    pub level: Level,
    /// Keys with a label (unlabelled keys are left out).
    pub labelled: usize,
    /// Size of the top set: ⌈share · labelled⌉, at least 1 when any key is labelled.
    pub top: usize,
    /// Expected hits in the top set (ties shared fractionally).
    pub top_hits: f64,
    /// top_hits / top (0 when the top set is empty).
    pub top_share: f64,
    /// Share of hits among all labelled keys.
    pub base_rate: f64,
    /// top_share / base_rate (None when the base rate is 0).
    pub lift: Option<f64>,
}

/// The full report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The knobs the report was built with.
    pub config: ReportConfig,
    /// One row per score set and level.
    pub quantiles: Vec<QuantileRow>,
    /// One histogram per score set and level.
    pub histograms: Vec<HistogramData>,
    /// One row per pair of score sets and level.
    pub correlations: Vec<CorrelationRow>,
    /// The top `top_n` keys per score set and level, highest score first.
    pub top: Vec<TopList>,
    /// One row per score set and level; empty without event labels.
    pub concentration: Vec<ConcentrationRow>,
    /// Keys without an event label (when labels were given).
    pub unlabelled_scenarios: usize,
    /// The whole report rendered as Markdown.
    pub markdown: String,
}

const QS: [f64; 9] = [0.0, 0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99, 1.0];

/// One score's keyed values: (scenario id, t or None, score), in the set's sorted order.
fn series(set: &ScoreSet, level: Level) -> Vec<(&str, Option<usize>, f64)> {
    match level {
        Level::Timestep => set
            .timestep
            .iter()
            .map(|r| (r.scenario_id, Some(r.t), r.score as f64))
            .collect(),
        Level::Scenario => set
            .scenario
            .iter()
            .map(|r| (r.scenario_id.as_str(), None, r.score as f64))
            .collect(),
    }
}

/// One score's values, in the set's sorted order.
fn values(set: &ScoreSet, level: Level) -> Vec<f64> {
    match level {
        Level::Timestep => set.timestep.scores().iter().map(|&s| s as f64).collect(),
        Level::Scenario => set.scenario.iter().map(|r| r.score as f64).collect(),
    }
}

/// The scores of the keys `a` and `b` share, in `a`'s order: by position when both hold
/// the same keys (every finished set of one dataset), else by lookup.
fn paired_scores(a: &ScoreSet, b: &ScoreSet, level: Level) -> (Vec<f64>, Vec<f64>) {
    let same_keys = match level {
        Level::Timestep => a.timestep.same_keys(&b.timestep),
        Level::Scenario => a
            .scenario
            .iter()
            .map(|r| &r.scenario_id)
            .eq(b.scenario.iter().map(|r| &r.scenario_id)),
    };
    if same_keys {
        return (values(a, level), values(b, level));
    }
    let b: HashMap<(&str, Option<usize>), f64> = series(b, level)
        .into_iter()
        .map(|(id, t, s)| ((id, t), s))
        .collect();
    series(a, level)
        .into_iter()
        .filter_map(|(id, t, s)| b.get(&(id, t)).map(|v| (s, *v)))
        .unzip()
}

fn quantile_row(agent: &str, level: Level, v: &[f64]) -> QuantileRow {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len().max(1) as f64;
    QuantileRow {
        agent: agent.into(),
        level,
        n: s.len(),
        mean: mean(&s).unwrap_or(0.0),
        quantiles: QS
            .iter()
            .map(|q| (*q, quantile_sorted(&s, *q).unwrap_or(0.0)))
            .collect(),
        share_zero: s.iter().filter(|x| **x == 0.0).count() as f64 / n,
        share_one: s.iter().filter(|x| **x == 1.0).count() as f64 / n,
    }
}

/// Equal-width bins on [0, 1]; the last bin is closed so a score of exactly 1 is counted.
pub fn histogram01(agent: &str, level: Level, v: &[f64], bins: usize) -> HistogramData {
    let bins = bins.max(1);
    let mut counts = vec![0u64; bins];
    for x in v {
        let b = ((x.clamp(0.0, 1.0) * bins as f64).floor() as usize).min(bins - 1);
        counts[b] += 1;
    }
    HistogramData {
        agent: agent.into(),
        level,
        edges: (0..=bins).map(|i| i as f64 / bins as f64).collect(),
        counts,
    }
}

/// Expected number of hits among the top `k` of `(score, hit)` under random tie-breaking.
pub fn expected_top_hits(items: &[(f64, bool)], k: usize) -> f64 {
    if k == 0 || items.is_empty() {
        return 0.0;
    }
    let mut v = items.to_vec();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    let k = k.min(v.len());
    let thr = v[k - 1].0;
    let above: Vec<&(f64, bool)> = v.iter().filter(|x| x.0 > thr).collect();
    let tied: Vec<&(f64, bool)> = v.iter().filter(|x| x.0 == thr).collect();
    let slots = (k - above.len()) as f64;
    let hits_above = above.iter().filter(|x| x.1).count() as f64;
    let hits_tied = tied.iter().filter(|x| x.1).count() as f64;
    hits_above + slots * hits_tied / tied.len() as f64
}

fn concentration(agent: &str, level: Level, items: &[(f64, bool)], share: f64) -> ConcentrationRow {
    let n = items.len();
    let top = ((share * n as f64).ceil() as usize).clamp(usize::from(n > 0), n);
    let hits = expected_top_hits(items, top);
    let base = items.iter().filter(|x| x.1).count() as f64 / n.max(1) as f64;
    let top_share = if top > 0 { hits / top as f64 } else { 0.0 };
    ConcentrationRow {
        agent: agent.into(),
        level,
        labelled: n,
        top,
        top_hits: hits,
        top_share,
        base_rate: base,
        lift: (base > 0.0).then(|| top_share / base),
    }
}

/// Builds the report over `sets` (each contributes its timestep and scenario scores).
pub fn build_report(
    sets: &[&ScoreSet],
    events: Option<&EventTable>,
    cfg: &ReportConfig,
) -> Result<Report> {
    let mut seen = std::collections::HashSet::new();
    for s in sets {
        if !seen.insert(s.kind) {
            return Err(ScoringError::Incompatible {
                context: "report".into(),
                reason: format!("two {} score sets", s.kind.name()),
            });
        }
    }
    let mut quantiles = Vec::new();
    let mut histograms = Vec::new();
    let mut top = Vec::new();
    let mut conc = Vec::new();
    let mut unlabelled = 0usize;
    let label = |id: &str| events.and_then(|e| e.get(id)).map(|l| l.event.clone());
    for level in [Level::Timestep, Level::Scenario] {
        for set in sets {
            let agent = set.kind.agent(level);
            let ser = series(set, level);
            let v = values(set, level);
            quantiles.push(quantile_row(agent, level, &v));
            histograms.push(histogram01(agent, level, &v, cfg.histogram_bins));
            let mut order: Vec<usize> = (0..ser.len()).collect();
            order.sort_by(|&a, &b| {
                ser[b]
                    .2
                    .total_cmp(&ser[a].2)
                    .then(ser[a].0.cmp(ser[b].0))
                    .then(ser[a].1.cmp(&ser[b].1))
            });
            top.push(TopList {
                agent: agent.into(),
                level,
                rows: order
                    .iter()
                    .take(cfg.top_n)
                    .map(|&i| {
                        (
                            ser[i].0.to_string(),
                            ser[i].1,
                            ser[i].2 as f32,
                            label(ser[i].0),
                        )
                    })
                    .collect(),
            });
            if let Some(ev) = events {
                let mut items = Vec::new();
                let mut missing = std::collections::HashSet::new();
                for (id, t, s) in &ser {
                    match ev.get(id) {
                        None => {
                            missing.insert(*id);
                        }
                        Some(l) => {
                            let hit = match (level, t) {
                                (Level::Scenario, _) => l.is_event(),
                                (Level::Timestep, Some(t)) => {
                                    l.is_event()
                                        && l.event_step.is_some_and(|e| {
                                            t.abs_diff(e) <= cfg.event_window_steps
                                        })
                                }
                                (Level::Timestep, None) => false,
                            };
                            items.push((*s, hit));
                        }
                    }
                }
                unlabelled = unlabelled.max(missing.len());
                let share = match level {
                    Level::Timestep => cfg.top_timestep_share,
                    Level::Scenario => cfg.top_scenario_share,
                };
                conc.push(concentration(agent, level, &items, share));
            }
        }
    }
    let mut correlations = Vec::new();
    for level in [Level::Timestep, Level::Scenario] {
        for i in 0..sets.len() {
            for j in i + 1..sets.len() {
                let (x, y) = paired_scores(sets[i], sets[j], level);
                correlations.push(CorrelationRow {
                    a: sets[i].kind.agent(level).into(),
                    b: sets[j].kind.agent(level).into(),
                    level,
                    shared: x.len(),
                    pearson: pearson(&x, &y),
                    spearman: spearman(&x, &y),
                });
            }
        }
    }
    let mut r = Report {
        config: cfg.clone(),
        quantiles,
        histograms,
        correlations,
        top,
        concentration: conc,
        unlabelled_scenarios: unlabelled,
        markdown: String::new(),
    };
    r.markdown = render_markdown(&r, events.is_some());
    Ok(r)
}

fn opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{v:.3}"))
}

fn render_markdown(r: &Report, with_events: bool) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Criticality scores\n");
    let _ = writeln!(m, "## Distributions\n");
    let _ = write!(m, "| score | level | n | mean |");
    for q in QS {
        let _ = write!(m, " P{} |", (q * 100.0).round());
    }
    let _ = writeln!(m, " = 0 | = 1 |");
    let _ = writeln!(m, "|{}", "---|".repeat(QS.len() + 6));
    for q in &r.quantiles {
        let _ = write!(
            m,
            "| {} | {} | {} | {:.4} |",
            q.agent,
            q.level.name(),
            q.n,
            q.mean
        );
        for (_, v) in &q.quantiles {
            let _ = write!(m, " {v:.4} |");
        }
        let _ = writeln!(
            m,
            " {:.1} % | {:.1} % |",
            100.0 * q.share_zero,
            100.0 * q.share_one
        );
    }
    let _ = writeln!(m, "\n## Correlations (over shared keys)\n");
    let _ = writeln!(
        m,
        "| a | b | level | shared | Pearson | Spearman |\n|---|---|---|---|---|---|"
    );
    for c in &r.correlations {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} |",
            c.a,
            c.b,
            c.level.name(),
            c.shared,
            opt(c.pearson),
            opt(c.spearman)
        );
    }
    if with_events {
        let _ = writeln!(
            m,
            "\n## Concentration on labelled events\n\nScenario level: share of the top {:.0} % of scenarios that hold an event. \
             Timestep level: share of the top {:.0} % of transitions within ±{} steps of their scenario's event step. \
             Base rate = the same share over all labelled keys; lift = share / base rate. Ties at the cut are shared fractionally.\n",
            100.0 * r.config.top_scenario_share,
            100.0 * r.config.top_timestep_share,
            r.config.event_window_steps
        );
        if r.unlabelled_scenarios > 0 {
            let _ = writeln!(
                m,
                "{} scored scenarios have no label and are left out.\n",
                r.unlabelled_scenarios
            );
        }
        let _ = writeln!(m, "| score | level | labelled | top | hits in top | share | base rate | lift |\n|---|---|---|---|---|---|---|---|");
        for c in &r.concentration {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {} | {:.1} | {:.3} | {:.3} | {} |",
                c.agent,
                c.level.name(),
                c.labelled,
                c.top,
                c.top_hits,
                c.top_share,
                c.base_rate,
                opt(c.lift)
            );
        }
    }
    let _ = writeln!(m, "\n## Top keys\n");
    for t in &r.top {
        let _ = writeln!(m, "### {} ({})\n", t.agent, t.level.name());
        let _ = writeln!(
            m,
            "| # | scenario | t | score | event |\n|---|---|---|---|---|"
        );
        for (k, (id, step, s, ev)) in t.rows.iter().enumerate() {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {:.4} | {} |",
                k + 1,
                id,
                step.map_or("".into(), |t| t.to_string()),
                s,
                ev.clone().unwrap_or_default()
            );
        }
        let _ = writeln!(m);
    }
    m
}

/// Writes `report.md`, `report.json` (everything, histogram bins included) and, when
/// `png` is set, one histogram PNG per score (`hist-<agent>.png`, log-scaled counts).
pub fn write_report(report: &Report, dir: &Path, png: bool) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut out = Vec::new();
    let md = dir.join("report.md");
    std::fs::write(&md, &report.markdown).map_err(io_err(&md))?;
    out.push(md);
    let js = dir.join("report.json");
    let text = serde_json::to_string_pretty(report).map_err(|e| ScoringError::Parse {
        path: js.clone(),
        line: 0,
        reason: format!("serializing: {e}"),
    })?;
    std::fs::write(&js, text).map_err(io_err(&js))?;
    out.push(js);
    if png {
        for h in &report.histograms {
            let p = dir.join(format!("hist-{}.png", h.agent));
            let bins: Vec<plot::Bin> = h
                .counts
                .iter()
                .enumerate()
                .map(|(i, c)| plot::Bin {
                    lo: h.edges[i],
                    hi: h.edges[i + 1],
                    count: *c as f64,
                })
                .collect();
            plot::histogram(
                &p,
                &format!("{} ({})", h.agent, h.level.name()),
                "score",
                &bins,
                true,
            )
            .map_err(|e| ScoringError::Plot {
                path: p.clone(),
                reason: e.to_string(),
            })?;
            out.push(p);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_at_the_cut_are_shared() {
        // Top 2 of: 0.9 (hit), then three tied at 0.5 of which one hits: 1 + 1·(1/3).
        let items = [
            (0.9, true),
            (0.5, false),
            (0.5, true),
            (0.5, false),
            (0.1, true),
        ];
        assert!((expected_top_hits(&items, 2) - (1.0 + 1.0 / 3.0)).abs() < 1e-12);
        assert_eq!(expected_top_hits(&items, 1), 1.0);
        assert!((expected_top_hits(&items, 5) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn histogram_counts_one_in_last_bin() {
        let h = histogram01("x", Level::Timestep, &[0.0, 0.05, 0.5, 1.0, 1.0], 10);
        assert_eq!(h.counts, vec![2, 0, 0, 0, 0, 1, 0, 0, 0, 2]);
        assert_eq!(h.edges.len(), 11);
    }
}
