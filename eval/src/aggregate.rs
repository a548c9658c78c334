//! Table rows of an evaluation: per (agent, protocol, stratum) an `all` row (the mean over
//! seeds with a hierarchical-bootstrap interval, [`crate::study_stats`]) and one row per
//! seed (Wilson intervals of rates, a scenario bootstrap of means), the nine published
//! metrics and the at-fault collision rate. Denominators: [`crate::outcome`].

use crate::episode::EpisodeRecord;
use crate::metrics::{Metric, Protocol};
use crate::outcome::Outcome;
use crate::strata::Strata;
use crate::study_stats::{Analysis, AnalysisConfig};

/// The bootstrap's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BootstrapConfig {
    /// Bootstrap resamples (2,000).
    pub resamples: usize,
    /// Base seed; each row's generator is seeded from it and the row's key.
    pub seed: u64,
    /// Two-sided confidence level (0.95).
    pub level: f64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        Self {
            resamples: 2000,
            seed: 0,
            level: 0.95,
        }
    }
}

/// Which seed a row summarises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SeedLabel {
    /// One training seed of the agent.
    Seed(u64),
    /// All seeds: the mean over seeds.
    All,
}

impl std::fmt::Display for SeedLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Seed(s) => write!(f, "{s}"),
            Self::All => write!(f, "all"),
        }
    }
}

/// How a row's intervals were formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalKind {
    /// Hierarchical percentile bootstrap over seeds and scenarios (`all` rows).
    Hierarchical,
    /// A seed's own interval: Wilson for rates, a scenario bootstrap for means (seed rows).
    WilsonOrScenario,
}

impl IntervalKind {
    /// The name written in the table's `interval` column.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hierarchical => "hierarchical_bootstrap",
            Self::WilsonOrScenario => "wilson_or_scenario_bootstrap",
        }
    }
}

/// A confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end, in the metric's unit (percent for rates).
    pub lo: f64,
    /// Upper end, in the metric's unit (percent for rates).
    pub hi: f64,
}

impl Interval {
    /// Whether `x` lies in [lo, hi].
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// One metric of one row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MetricSummary {
    /// The point estimate, `None` when undefined.
    pub value: Option<f64>,
    /// Its interval at the bootstrap's level (see [`IntervalKind`]), `None` when undefined.
    pub interval: Option<Interval>,
    /// Seeds whose own estimate is defined (1 or 0 in a seed row).
    pub seeds: usize,
}

/// One row of `table.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct AggregateRow {
    /// The agent or reference driver (`Expert (log)`, …) the row summarises.
    pub agent: String,
    /// The metric protocol the row follows.
    pub protocol: Protocol,
    /// The seed summarised, or `all`.
    pub seed: SeedLabel,
    /// The stratum (`all`, or `total` / a stratum name when the evaluation is stratified).
    pub stratum: String,
    /// Episodes summarised (failed ones included).
    pub episodes: usize,
    /// Failed episodes among `episodes` (setup or policy failures).
    pub failures: usize,
    /// Successful episodes: the count the study protocol's conditional means are over.
    pub successes: usize,
    /// Seeds summarised (1 for a seed row).
    pub seeds: usize,
    /// How the row's intervals were formed.
    pub interval_kind: IntervalKind,
    /// Indexed by [`Outcome::index`]: the nine metrics, then the at-fault collision rate.
    pub outcomes: [MetricSummary; 10],
}

impl AggregateRow {
    /// The summary of `m`.
    pub fn metric(&self, m: Metric) -> &MetricSummary {
        &self.outcomes[m.index()]
    }
    /// The summary of `o`.
    pub fn outcome(&self, o: Outcome) -> &MetricSummary {
        &self.outcomes[o.index()]
    }
}

/// The `q` quantile (0..=1) of sorted values, linear between order statistics.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

/// Aggregates records of one stratum (every scenario in one) into table rows with the
/// analysis of [`crate::study_stats`]: per (agent, protocol) one `all` row and one row per seed.
pub fn aggregate(records: &[EpisodeRecord], cfg: &BootstrapConfig) -> Vec<AggregateRow> {
    let an = Analysis::run(
        records,
        &Strata::single(),
        &AnalysisConfig {
            resamples: cfg.resamples,
            seed: cfg.seed,
            level: cfg.level,
            ..AnalysisConfig::default()
        },
    );
    rows(&an)
}

/// The table rows of an analysis: per agent (first appearance), protocol (Waymax, study) and
/// stratum slot (total first), the seed rows then the `all` row.
pub fn rows(an: &Analysis) -> Vec<AggregateRow> {
    let mut out = Vec::new();
    let Some(first) = an.protocols.first() else {
        return out;
    };
    for agent in &first.panel.agents {
        for pa in &an.protocols {
            let Some(ai) = pa.panel.agent(agent) else {
                continue;
            };
            let seeds = &pa.panel.seeds[ai];
            for slot in 0..an.strata.slots() {
                let stratum = an.strata.slot_name(slot).to_string();
                for (s, &seed) in seeds.iter().enumerate() {
                    let mut outcomes = [MetricSummary::default(); 10];
                    for o in Outcome::ALL {
                        let (_, e) = pa.summaries[ai][o.index()][slot].per_seed[s];
                        outcomes[o.index()] = MetricSummary {
                            value: e.value,
                            interval: e.interval,
                            seeds: usize::from(e.value.is_some()),
                        };
                    }
                    out.push(AggregateRow {
                        agent: agent.clone(),
                        protocol: pa.panel.protocol,
                        seed: SeedLabel::Seed(seed),
                        stratum: stratum.clone(),
                        episodes: pa.panel.seed_count(ai, s, slot, |_| true),
                        failures: pa.panel.seed_count(ai, s, slot, |r| r.failed),
                        successes: pa.panel.seed_count(ai, s, slot, |r| r.success),
                        seeds: 1,
                        interval_kind: IntervalKind::WilsonOrScenario,
                        outcomes,
                    });
                }
                let mut outcomes = [MetricSummary::default(); 10];
                for o in Outcome::ALL {
                    let sm = &pa.summaries[ai][o.index()][slot];
                    outcomes[o.index()] = MetricSummary {
                        value: sm.mean.value,
                        interval: sm.mean.interval,
                        seeds: sm.seeds_defined,
                    };
                }
                out.push(AggregateRow {
                    agent: agent.clone(),
                    protocol: pa.panel.protocol,
                    seed: SeedLabel::All,
                    stratum,
                    episodes: (0..seeds.len())
                        .map(|s| pa.panel.seed_count(ai, s, slot, |_| true))
                        .sum(),
                    failures: (0..seeds.len())
                        .map(|s| pa.panel.seed_count(ai, s, slot, |r| r.failed))
                        .sum(),
                    successes: (0..seeds.len())
                        .map(|s| pa.panel.seed_count(ai, s, slot, |r| r.success))
                        .sum(),
                    seeds: seeds.len(),
                    interval_kind: IntervalKind::Hierarchical,
                    outcomes,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_interpolates() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
