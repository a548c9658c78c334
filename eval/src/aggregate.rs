//! Aggregation of episode records into table rows: per (agent, seed, protocol) the nine
//! metrics with 95 % percentile-bootstrap intervals over episodes, and per (agent,
//! protocol) the mean over seed means with a Student-t interval (seed label `all`).
//!
//! Point statistics: rates are 100 × the mean of the episode flags; the other metrics
//! are means over the episodes where they are defined, and under the `study` protocol
//! over the successful episodes only (undefined, written empty, when none succeeds).
//! The bootstrap resamples whole episodes (the same 1,000 index draws serve every
//! metric of a row, so the conditional means are resampled as ratios); resamples in
//! which a statistic is undefined are left out of its percentiles.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::episode::EpisodeRecord;
use crate::metrics::{Metric, Protocol};

/// The bootstrap's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BootstrapConfig {
    /// Resamples per row (1,000).
    pub resamples: usize,
    /// Base seed; each row's generator is seeded from it and the row's key.
    pub seed: u64,
    /// Two-sided confidence level (0.95).
    pub level: f64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        Self {
            resamples: 1000,
            seed: 0,
            level: 0.95,
        }
    }
}

/// Which seed a row summarises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SeedLabel {
    Seed(u64),
    /// All seeds: the mean of the seed means.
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
    /// Percentile bootstrap over episodes (seed rows; `all` rows of a single seed).
    Bootstrap,
    /// Student-t over seed means (`all` rows of two or more seeds).
    T,
}

impl IntervalKind {
    /// The name written in the table's `interval` column.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bootstrap => "bootstrap",
            Self::T => "t",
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
}

/// One row of `table.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct AggregateRow {
    pub agent: String,
    pub protocol: Protocol,
    pub seed: SeedLabel,
    /// Episodes summarised (failed ones included).
    pub episodes: usize,
    pub failures: usize,
    /// Successful episodes: the count the study protocol's conditional means are over.
    pub successes: usize,
    /// Seeds summarised (1 for a seed row).
    pub seeds: usize,
    pub interval_kind: IntervalKind,
    /// Indexed by [`Metric::index`].
    pub metrics: [MetricSummary; 9],
}

impl AggregateRow {
    /// The summary of `m`.
    pub fn metric(&self, m: Metric) -> &MetricSummary {
        &self.metrics[m.index()]
    }
}

/// The point statistic of `m` over the records `idx` of `recs`.
fn statistic(recs: &[&EpisodeRecord], idx: &[usize], m: Metric, protocol: Protocol) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for &i in idx {
        let r = recs[i];
        if !m.is_rate() && protocol.success_conditional() && !r.is_success() {
            continue;
        }
        if let Some(v) = r.value(m).filter(|v| v.is_finite()) {
            sum += v;
            n += 1;
        }
    }
    (n > 0).then(|| {
        let mean = sum / n as f64;
        if m.is_rate() {
            100.0 * mean
        } else {
            mean
        }
    })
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

/// FNV-1a of a row key, to give every row its own bootstrap stream.
fn key_hash(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The nine summaries of one group of episode records with bootstrap intervals.
pub fn bootstrap_row(
    recs: &[&EpisodeRecord],
    protocol: Protocol,
    cfg: &BootstrapConfig,
    key: &str,
) -> [MetricSummary; 9] {
    let n = recs.len();
    let all: Vec<usize> = (0..n).collect();
    let mut out = [MetricSummary::default(); 9];
    for m in Metric::ALL {
        out[m.index()].value = statistic(recs, &all, m, protocol);
    }
    if n == 0 || cfg.resamples == 0 {
        return out;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ key_hash(key));
    let mut draws: Vec<Vec<f64>> = (0..9).map(|_| Vec::with_capacity(cfg.resamples)).collect();
    let mut idx = vec![0usize; n];
    for _ in 0..cfg.resamples {
        for slot in idx.iter_mut() {
            *slot = rng.gen_range(0..n);
        }
        for m in Metric::ALL {
            if let Some(v) = statistic(recs, &idx, m, protocol) {
                draws[m.index()].push(v);
            }
        }
    }
    let alpha = (1.0 - cfg.level) / 2.0;
    for m in Metric::ALL {
        let d = &mut draws[m.index()];
        d.sort_by(f64::total_cmp);
        if let (Some(lo), Some(hi)) = (quantile(d, alpha), quantile(d, 1.0 - alpha)) {
            out[m.index()].interval = Some(Interval { lo, hi });
        }
    }
    out
}

/// Groups records by (agent, seed, protocol) into seed rows, then adds one `all` row per
/// (agent, protocol). Rows come sorted by agent (first appearance), protocol, seed.
pub fn aggregate(records: &[EpisodeRecord], cfg: &BootstrapConfig) -> Vec<AggregateRow> {
    let mut agent_order: Vec<&str> = Vec::new();
    let mut groups: BTreeMap<(usize, Protocol, u64), Vec<&EpisodeRecord>> = BTreeMap::new();
    for r in records {
        let a = match agent_order.iter().position(|&x| x == r.agent) {
            Some(a) => a,
            None => {
                agent_order.push(&r.agent);
                agent_order.len() - 1
            }
        };
        groups.entry((a, r.protocol, r.seed)).or_default().push(r);
    }
    let mut rows = Vec::new();
    let mut current: Vec<AggregateRow> = Vec::new();
    let flush = |current: &mut Vec<AggregateRow>, rows: &mut Vec<AggregateRow>| {
        if let Some(first) = current.first() {
            let all = across_seeds(current, cfg.level, &first.agent.clone(), first.protocol);
            rows.append(current);
            rows.push(all);
        }
    };
    let mut last_key: Option<(usize, Protocol)> = None;
    for ((a, protocol, seed), recs) in &groups {
        if last_key.is_some_and(|k| k != (*a, *protocol)) {
            flush(&mut current, &mut rows);
        }
        last_key = Some((*a, *protocol));
        let agent = agent_order[*a].to_string();
        let key = format!("{agent}\u{1f}{seed}\u{1f}{}", protocol.name());
        current.push(AggregateRow {
            episodes: recs.len(),
            failures: recs.iter().filter(|r| r.failure.is_some()).count(),
            successes: recs.iter().filter(|r| r.is_success()).count(),
            seeds: 1,
            interval_kind: IntervalKind::Bootstrap,
            metrics: bootstrap_row(recs, *protocol, cfg, &key),
            agent,
            protocol: *protocol,
            seed: SeedLabel::Seed(*seed),
        });
    }
    flush(&mut current, &mut rows);
    rows
}

/// The `all` row over seed rows: the mean of the defined seed means, with a t-interval
/// over them when two or more seeds define it; a single seed carries its bootstrap interval.
fn across_seeds(
    seed_rows: &[AggregateRow],
    level: f64,
    agent: &str,
    protocol: Protocol,
) -> AggregateRow {
    let k = seed_rows.len();
    let mut metrics = [MetricSummary::default(); 9];
    for m in Metric::ALL {
        let means: Vec<f64> = seed_rows.iter().filter_map(|r| r.metric(m).value).collect();
        metrics[m.index()] = if k == 1 {
            *seed_rows[0].metric(m)
        } else {
            mean_t_interval(&means, level)
        };
    }
    AggregateRow {
        agent: agent.to_string(),
        protocol,
        seed: SeedLabel::All,
        episodes: seed_rows.iter().map(|r| r.episodes).sum(),
        failures: seed_rows.iter().map(|r| r.failures).sum(),
        successes: seed_rows.iter().map(|r| r.successes).sum(),
        seeds: k,
        interval_kind: if k == 1 {
            IntervalKind::Bootstrap
        } else {
            IntervalKind::T
        },
        metrics,
    }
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
fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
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
