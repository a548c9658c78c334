//! Run-level statistics for comparing agents (`shared/docs/statistics.md`): intervals of one
//! seed's rate (Wilson, Clopper–Pearson), the interquartile mean, the sign-flip permutation
//! test over seeds, Holm's correction, the probability of improvement, Kendall's τ and the
//! minimum detectable difference. Pure functions of numbers; the bootstrap that uses them
//! over episode records is [`crate::study_stats`].

use crate::aggregate::{quantile, Interval};

/// z for a two-sided 95 % interval.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The standard normal CDF Φ(x) (via the regularised incomplete gamma of erf; accurate to
/// ~1e-12).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * (1.0 + erf(x / std::f64::consts::SQRT_2))
}

/// erf by its series for |x| < 3 and its continued fraction beyond.
fn erf(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax < 3.0 {
        // erf x = 2/√π Σ (−1)^n x^(2n+1) / (n! (2n+1))
        let (mut term, mut sum) = (ax, ax);
        for n in 1..200 {
            term *= -ax * ax / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 {
                break;
            }
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    } else {
        // erfc x = exp(−x²)/√π · 1/(x + 1/2/(x + 1/(x + 3/2/(x + …)))), Lentz-free backward form.
        let mut f = 0.0;
        for k in (1..60).rev() {
            f = (k as f64 / 2.0) / (ax + f);
        }
        1.0 - (-ax * ax).exp() / std::f64::consts::PI.sqrt() / (ax + f)
    };
    v.copysign(x)
}

/// The `p` quantile of the standard normal (bisection on [`normal_cdf`]).
pub fn normal_quantile(p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "normal quantile of {p}");
    let (mut lo, mut hi) = (-40.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Wilson's score interval for a proportion `p` of `n` trials, in percent. `n` may be an
/// effective (Kish) size of a weighted proportion. `None` when `n` is not positive.
pub fn wilson_pct(p: f64, n: f64, z: f64) -> Option<Interval> {
    if n.is_nan() || n <= 0.0 || !p.is_finite() {
        return None;
    }
    let p = p.clamp(0.0, 1.0);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    // The bounds at p = 0 and p = 1 are exact; round-off would move them off 0 and 100.
    let lo = if p == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if p == 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some(Interval {
        lo: 100.0 * lo,
        hi: 100.0 * hi,
    })
}

/// The Clopper–Pearson (exact) interval for `k` of `n`, in percent, at `level`.
pub fn clopper_pearson_pct(k: u64, n: u64, level: f64) -> Option<Interval> {
    if n == 0 || k > n {
        return None;
    }
    let alpha = 1.0 - level;
    let (k, nf) = (k as f64, n as f64);
    let lo = if k == 0.0 {
        0.0
    } else {
        beta_quantile(alpha / 2.0, k, nf - k + 1.0)
    };
    let hi = if k == nf {
        1.0
    } else {
        beta_quantile(1.0 - alpha / 2.0, k + 1.0, nf - k)
    };
    Some(Interval {
        lo: 100.0 * lo,
        hi: 100.0 * hi,
    })
}

/// The `p` quantile of Beta(a, b) (bisection on the regularised incomplete beta).
pub fn beta_quantile(p: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if reg_inc_beta(a, b, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The interquartile mean: the mean of the middle 50 % of the values, the boundary values
/// counted by the fraction of them inside the quartiles (rliable's definition on a sample).
pub fn iqm(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let (lo, hi) = (0.25 * n, 0.75 * n);
    let mut sum = 0.0;
    for (i, x) in v.iter().enumerate() {
        // Element i covers [i, i + 1) of the n positions; weight = its overlap with [lo, hi).
        let w = ((i as f64 + 1.0).min(hi) - (i as f64).max(lo)).max(0.0);
        sum += w * x;
    }
    Some(sum / (hi - lo))
}

/// The two-sided p-value of the sign-flip permutation test of H0: mean(d) = 0, over the
/// per-seed paired differences `d`: the share of sign patterns whose |mean| is at least the
/// observed one. Exact (all 2^S patterns) for S ≤ 20; `None` for no difference.
pub fn sign_flip_p(d: &[f64]) -> Option<f64> {
    let s = d.len();
    if s == 0 || s > 20 {
        return None;
    }
    let observed = d.iter().sum::<f64>().abs();
    // A tolerance so that patterns equal to the observed statistic up to round-off count.
    let tol = 1e-9 * (1.0 + observed);
    let patterns = 1u64 << s;
    let extreme = (0..patterns)
        .filter(|mask| {
            let t: f64 = d
                .iter()
                .enumerate()
                .map(|(i, x)| if mask >> i & 1 == 1 { -x } else { *x })
                .sum();
            t.abs() >= observed - tol
        })
        .count();
    Some(extreme as f64 / patterns as f64)
}

/// The smallest two-sided p-value a sign-flip test over `seeds` seeds can give (2 / 2^S).
pub fn sign_flip_min_p(seeds: usize) -> f64 {
    if seeds == 0 {
        1.0
    } else {
        (2.0 / 2f64.powi(seeds as i32)).min(1.0)
    }
}

/// Holm's step-down correction: the adjusted p-values (monotone, capped at 1), in input order.
/// H(k) is rejected at α exactly when its adjusted p is ≤ α.
pub fn holm_adjust(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// The probability of improvement P(X_a better than X_b) over every pair of runs, ties ½:
/// the Mann–Whitney statistic over |a|·|b|. `lower_is_better` says which way is better.
pub fn prob_improvement(a: &[f64], b: &[f64], lower_is_better: bool) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut wins = 0.0;
    for x in a {
        for y in b {
            wins += if x == y {
                0.5
            } else if (x < y) == lower_is_better {
                1.0
            } else {
                0.0
            };
        }
    }
    Some(wins / (a.len() * b.len()) as f64)
}

/// Kendall's τ-b between two paired sequences (ties corrected); `None` with fewer than two
/// pairs or when either sequence is constant.
pub fn kendall_tau_b(x: &[f64], y: &[f64]) -> Option<f64> {
    assert_eq!(x.len(), y.len(), "kendall τ of unequal lengths");
    let n = x.len();
    let (mut concordant, mut discordant, mut tie_x, mut tie_y) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..n {
        for j in i + 1..n {
            let dx = (x[i] - x[j]).signum() * f64::from(x[i] != x[j]);
            let dy = (y[i] - y[j]).signum() * f64::from(y[i] != y[j]);
            match (dx == 0.0, dy == 0.0) {
                (true, true) => {}
                (true, false) => tie_x += 1.0,
                (false, true) => tie_y += 1.0,
                (false, false) if dx == dy => concordant += 1.0,
                (false, false) => discordant += 1.0,
            }
        }
    }
    let denom = ((concordant + discordant + tie_x) * (concordant + discordant + tie_y)).sqrt();
    (n >= 2 && denom > 0.0).then(|| (concordant - discordant) / denom)
}

/// The minimum detectable difference of two agents' mean rates at two-sided `alpha` and
/// `power`: (z_{1−α/2} + z_{power}) · sqrt(var_a + var_b), where each variance is that of
/// one agent's estimate (seed variance over S plus what the episodes add).
pub fn min_detectable_difference(var_a: f64, var_b: f64, alpha: f64, power: f64) -> f64 {
    (normal_quantile(1.0 - alpha / 2.0) + normal_quantile(power)) * (var_a + var_b).sqrt()
}

/// The variance of one agent's mean rate (in pp²) from its per-seed rates (pp) over `j`
/// episodes each: the sample variance of the seed rates over S (which holds the episode
/// noise), floored at the binomial episode variance p(1−p)/(S·J) so that seeds that happen
/// to agree do not claim more precision than their episodes give. `None` below two seeds.
pub fn mean_rate_variance(seed_rates_pct: &[f64], episodes_per_seed: usize) -> Option<f64> {
    let s = seed_rates_pct.len();
    if s < 2 || episodes_per_seed == 0 {
        return None;
    }
    let mean = seed_rates_pct.iter().sum::<f64>() / s as f64;
    let var = seed_rates_pct
        .iter()
        .map(|r| (r - mean).powi(2))
        .sum::<f64>()
        / (s - 1) as f64;
    let p = (mean / 100.0).clamp(0.0, 1.0);
    let binomial = 1e4 * p * (1.0 - p) / (s * episodes_per_seed) as f64;
    Some((var / s as f64).max(binomial))
}

/// Seeds per agent needed to detect `delta` (pp) at `alpha`/`power` with seed SD `sd` (pp)
/// on both agents, ignoring episode noise: 2·((z_{1−α/2} + z_power)·sd/δ)².
pub fn seeds_needed(delta: f64, sd: f64, alpha: f64, power: f64) -> f64 {
    let z = normal_quantile(1.0 - alpha / 2.0) + normal_quantile(power);
    2.0 * (z * sd / delta).powi(2)
}

/// The percentile interval of the draws at `level` (sorts them).
pub fn percentile_interval(draws: &mut [f64], level: f64) -> Option<Interval> {
    draws.sort_by(f64::total_cmp);
    let alpha = (1.0 - level) / 2.0;
    Some(Interval {
        lo: quantile(draws, alpha)?,
        hi: quantile(draws, 1.0 - alpha)?,
    })
}

/// Kish's effective sample size of weights w: (Σw)² / Σw².
pub fn kish_n(weights: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut s2) = (0.0, 0.0);
    for w in weights {
        s += w;
        s2 += w * w;
    }
    if s2 > 0.0 {
        s * s / s2
    } else {
        0.0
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
pub fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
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
    use proptest::prelude::*;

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
    fn normal_quantiles_match_tables() {
        assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-5);
        assert!((normal_quantile(0.8) - 0.841_621).abs() < 1e-5);
        assert!((normal_quantile(0.5)).abs() < 1e-9);
        assert!((normal_cdf(-1.0) - 0.158_655_25).abs() < 1e-8);
        assert!((normal_cdf(3.5) - 0.999_767_37).abs() < 1e-8);
    }

    #[test]
    fn wilson_by_hand() {
        // 10 of 100: centre (0.1 + 1.9208/100)/(1.038415) = 0.114799; half-width
        // 1.96·sqrt(0.0009 + 0.0000960)/1.038415 = 0.059567 → [5.52, 17.44] %.
        let iv = wilson_pct(0.1, 100.0, Z_95).unwrap();
        assert!(
            (iv.lo - 5.523).abs() < 0.01 && (iv.hi - 17.437).abs() < 0.01,
            "{iv:?}"
        );
        // 0 of 200 has a non-zero upper bound.
        let zero = wilson_pct(0.0, 200.0, Z_95).unwrap();
        assert_eq!(zero.lo, 0.0);
        assert!((zero.hi - 1.885).abs() < 0.01, "{zero:?}");
    }

    #[test]
    fn clopper_pearson_by_hand() {
        // 0 of 200: upper bound 1 − 0.025^(1/200) = 1.827 % (statistics.md: 1.8 %).
        let iv = clopper_pearson_pct(0, 200, 0.95).unwrap();
        assert_eq!(iv.lo, 0.0);
        assert!((iv.hi - 1.827).abs() < 0.005, "{iv:?}");
        // 5 of 10: [18.71, 81.29] % (standard tables).
        let iv = clopper_pearson_pct(5, 10, 0.95).unwrap();
        assert!(
            (iv.lo - 18.71).abs() < 0.01 && (iv.hi - 81.29).abs() < 0.01,
            "{iv:?}"
        );
    }

    #[test]
    fn iqm_by_hand() {
        // Eight values: the middle four (3, 4, 5, 6) → 4.5.
        assert_eq!(iqm(&[8.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]), Some(4.5));
        // Five values: positions [1.25, 3.75) take 0.75 of 2, all of 3, 0.75 of 4: 7.5 / 2.5.
        assert!((iqm(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap() - 3.0).abs() < 1e-12);
        // The outer quarter does not move it.
        assert!((iqm(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(iqm(&[]), None);
    }

    #[test]
    fn sign_flip_known_answers() {
        // Three seeds, all positive: only the all-positive and all-negative patterns are as
        // extreme: p = 2/8 = 0.25, the smallest a 3-seed run can reach.
        assert_eq!(sign_flip_p(&[1.0, 2.0, 3.0]), Some(0.25));
        assert_eq!(sign_flip_min_p(3), 0.25);
        // [3, -1]: patterns sum to 2, 4, -4, -2 → |T*| ≥ 2 for all four: p = 1.
        assert_eq!(sign_flip_p(&[3.0, -1.0]), Some(1.0));
        // Five equal positive differences: p = 2/32.
        assert_eq!(sign_flip_p(&[1.0; 5]), Some(0.0625));
        // [5, 1, 1, 1]: the 16 sums are ±{8, 6, 6, 6, 4, 4, 4, 2}; |T*| ≥ 8 in 2 of 16.
        assert_eq!(sign_flip_p(&[5.0, 1.0, 1.0, 1.0]), Some(2.0 / 16.0));
        assert_eq!(sign_flip_p(&[]), None);
    }

    #[test]
    fn holm_textbook() {
        // p = (0.01, 0.04, 0.03, 0.005), m = 4: sorted 0.005·4 = 0.02, 0.01·3 = 0.03,
        // 0.03·2 = 0.06, 0.04·1 = 0.04 → running max 0.06.
        let adj = holm_adjust(&[0.01, 0.04, 0.03, 0.005]);
        let want = [0.03, 0.06, 0.06, 0.02];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        // At α = 0.05 Holm rejects the first two sorted hypotheses only.
        let rejected: Vec<bool> = adj.iter().map(|&a| a <= 0.05).collect();
        assert_eq!(rejected, [true, false, false, true]);
        assert_eq!(holm_adjust(&[0.9, 0.8]), vec![1.0, 1.0]);
    }

    #[test]
    fn probability_of_improvement_counts_ties_half() {
        assert_eq!(prob_improvement(&[1.0, 2.0], &[3.0, 4.0], true), Some(1.0));
        assert_eq!(prob_improvement(&[1.0, 2.0], &[3.0, 4.0], false), Some(0.0));
        assert_eq!(prob_improvement(&[2.0], &[2.0, 1.0], true), Some(0.25));
    }

    #[test]
    fn kendall_by_hand() {
        assert_eq!(kendall_tau_b(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), Some(1.0));
        assert_eq!(
            kendall_tau_b(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]),
            Some(-1.0)
        );
        // (1,2,3,4) vs (1,3,2,4): 5 concordant, 1 discordant → 4/6.
        let t = kendall_tau_b(&[1.0, 2.0, 3.0, 4.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!((t - 4.0 / 6.0).abs() < 1e-12);
        assert_eq!(kendall_tau_b(&[1.0, 1.0], &[1.0, 2.0]), None);
    }

    #[test]
    fn power_matches_closed_form_binomial() {
        // Two binomial rates with no seed variance, one seed of J episodes each: the MDE is
        // (1.96 + 0.8416)·sqrt(2·p(1−p)/J). p = 0.1, J = 200: 8.40 pp.
        let var = mean_rate_variance(&[10.0, 10.0], 100).unwrap(); // 2 seeds × 100 = 200 episodes
        assert!((var - 1e4 * 0.09 / 200.0).abs() < 1e-9);
        let mde = min_detectable_difference(var, var, 0.05, 0.8);
        let closed = (1.959_964 + 0.841_621) * (2.0 * 1e4 * 0.09 / 200.0f64).sqrt();
        assert!((mde - closed).abs() < 1e-4, "{mde} vs {closed}");
        assert!((mde - 8.40).abs() < 0.01);
        // statistics.md: σ_seed = 5 pp, 14.0 → 5.5 %: about 7 seeds per agent.
        let n = seeds_needed(8.5, 5.0, 0.05, 0.8);
        assert!((5.0..8.0).contains(&n), "{n}");
    }

    #[test]
    fn kish_of_equal_weights_is_the_count() {
        assert!((kish_n([2.0; 10]) - 10.0).abs() < 1e-12);
        assert!((kish_n([1.0, 0.0]) - 1.0).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn rate_intervals_stay_in_0_100(k in 0u64..500, extra in 0u64..500) {
            let n = k + extra;
            prop_assume!(n > 0);
            let p = k as f64 / n as f64;
            for iv in [wilson_pct(p, n as f64, Z_95).unwrap(), clopper_pearson_pct(k, n, 0.95).unwrap()] {
                prop_assert!(0.0 <= iv.lo && iv.lo <= 100.0 * p + 1e-9);
                prop_assert!(100.0 * p - 1e-9 <= iv.hi && iv.hi <= 100.0);
            }
        }
    }
}
