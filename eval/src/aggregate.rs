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
    pub lo: f64,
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
    pub interval: Option<Interval>,
    /// Seeds whose own estimate is defined (1 or 0 in a seed row).
    pub seeds: usize,
}

/// One row of `table.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct AggregateRow {
    pub agent: String,
    pub protocol: Protocol,
    pub seed: SeedLabel,
    /// The stratum (`all`, or `total` / a stratum name when the evaluation is stratified).
    pub stratum: String,
    /// Episodes summarised (failed ones included).
    pub episodes: usize,
    pub failures: usize,
    /// Successful episodes: the count the study protocol's conditional means are over.
    pub successes: usize,
    /// Seeds summarised (1 for a seed row).
    pub seeds: usize,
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

/// Mean of `xs` with the two-sided Student-t interval at `level` (interval only for ≥ 2 values).
pub fn mean_t_interval(xs: &[f64], level: f64) -> MetricSummary {
    let k = xs.len();
    if k == 0 {
        return MetricSummary::default();
    }
    let mean = xs.iter().sum::<f64>() / k as f64;
    let interval = (k >= 2).then(|| {
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
        let half = student_t_quantile(0.5 + level / 2.0, (k - 1) as f64) * (var / k as f64).sqrt();
        Interval {
            lo: mean - half,
            hi: mean + half,
        }
    });
    MetricSummary {
        value: Some(mean),
        interval,
        seeds: k,
    }
}

/// The `p` quantile (p in (0.5, 1)) of Student's t with `df` degrees of freedom, by
/// bisection on the CDF F(t) = 1 − ½·I_{df/(df+t²)}(df/2, ½).
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    let cdf = |t: f64| 1.0 - 0.5 * reg_inc_beta(df / 2.0, 0.5, df / (df + t * t));
    let (mut lo, mut hi) = (0.0f64, 1.0e4f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 coefficients).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection formula.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta I_x(a, b), by its continued fraction (modified Lentz).
pub(crate) fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - reg_inc_beta(b, a, 1.0 - x);
    }
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        let num = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        for step in [
            num,
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + step * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + step / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f / a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // Two-sided 95 % critical values from standard t tables.
        for (df, t) in [
            (1.0, 12.706),
            (2.0, 4.303),
            (4.0, 2.776),
            (9.0, 2.262),
            (30.0, 2.042),
        ] {
            let q = student_t_quantile(0.975, df);
            assert!((q - t).abs() < 1e-3, "df {df}: {q} vs {t}");
        }
        assert!((student_t_quantile(0.975, 1e6) - 1.960).abs() < 1e-3);
    }

    #[test]
    fn t_interval_by_hand() {
        // Mean 2, sd 1, k = 3: half-width 4.303 / sqrt(3).
        let s = mean_t_interval(&[1.0, 2.0, 3.0], 0.95);
        let half = 4.302_652_7 / 3f64.sqrt();
        let iv = s.interval.unwrap();
        assert_eq!(s.value, Some(2.0));
        assert!((iv.lo - (2.0 - half)).abs() < 1e-4 && (iv.hi - (2.0 + half)).abs() < 1e-4);
        assert!(mean_t_interval(&[5.0], 0.95).interval.is_none());
    }

    #[test]
    fn quantile_interpolates() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(4.0));
        assert_eq!(quantile(&v, 0.5), Some(2.5));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
