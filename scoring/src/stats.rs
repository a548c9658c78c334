//! Small statistics used by every score and the report: quantiles (linear interpolation
//! between order statistics, numpy's default), mean, population standard deviation,
//! empirical CDF ranks, Pearson and Spearman correlation.

/// Quantile `q` ∈ [0, 1] of already sorted, finite values by linear interpolation between
/// order statistics (`h = (n − 1)·q`, numpy's `linear` method); `None` when empty.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let q = q.clamp(0.0, 1.0);
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    let frac = h - lo as f64;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * frac)
}

/// Quantile `q` of unsorted finite values (see [`quantile_sorted`]); `None` when empty.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, q)
}

/// Arithmetic mean; `None` when empty.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Population standard deviation (divide by n, numpy's default); `None` when empty.
pub fn std_population(values: &[f64]) -> Option<f64> {
    let m = mean(values)?;
    let var = values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / values.len() as f64;
    Some(var.sqrt())
}

/// Ranks 1..=n with ties given their average rank.
pub fn average_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && values[order[j]] == values[order[i]] {
            j += 1;
        }
        // Positions i..j (0-based) share ranks i+1..=j, whose average is (i + 1 + j) / 2.
        let r = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = r;
        }
        i = j;
    }
    ranks
}

/// Pearson correlation; `None` when fewer than two pairs or either side is constant.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let mx = mean(x)?;
    let my = mean(y)?;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    Some(sxy / (sxx.sqrt() * syy.sqrt()))
}

/// Spearman rank correlation (Pearson on average ranks, so ties are handled).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() {
        return None;
    }
    pearson(&average_ranks(x), &average_ranks(y))
}

/// Empirical CDF of a reference sample with mid-ranks for ties:
/// `F(v) = (#{r < v} + ½·#{r = v}) / n`, in [0, 1].
#[derive(Debug, Clone)]
pub struct MidRankCdf {
    sorted: Vec<f64>,
}

impl MidRankCdf {
    /// The CDF of `reference` (finite values); `None` when empty.
    pub fn new(reference: &[f64]) -> Option<Self> {
        if reference.is_empty() {
            return None;
        }
        let mut sorted = reference.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(Self { sorted })
    }
    /// `F(v)`.
    pub fn eval(&self, v: f64) -> f64 {
        let below = self.sorted.partition_point(|r| *r < v);
        let upto = self.sorted.partition_point(|r| *r <= v);
        (below as f64 + 0.5 * (upto - below) as f64) / self.sorted.len() as f64
    }
}

/// Clips to [0, 1] (NaN stays NaN so callers can reject it).
#[inline]
pub fn clip01(v: f64) -> f64 {
    v.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_matches_numpy_linear() {
        // numpy.quantile([1, 2, 3, 4, 10], 0.99) = 4 + 0.96·6 = 9.76; q=0.5 → 3.
        let v = [10.0, 1.0, 3.0, 2.0, 4.0];
        assert!((quantile(&v, 0.99).unwrap() - 9.76).abs() < 1e-12);
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(10.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
    }

    #[test]
    fn std_and_mean() {
        let v = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean(&v), Some(5.0));
        assert_eq!(std_population(&v), Some(2.0));
    }

    #[test]
    fn ranks_average_ties() {
        assert_eq!(
            average_ranks(&[3.0, 1.0, 3.0, 2.0]),
            vec![3.5, 1.0, 3.5, 2.0]
        );
    }

    #[test]
    fn correlations() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let y = [2.0, 4.0, 6.0, 8.0];
        assert!((pearson(&x, &y).unwrap() - 1.0).abs() < 1e-12);
        // Monotone but non-linear: Spearman 1, Pearson < 1.
        let z = [1.0, 8.0, 27.0, 1000.0];
        assert!((spearman(&x, &z).unwrap() - 1.0).abs() < 1e-12);
        assert!(pearson(&x, &z).unwrap() < 0.95);
        assert_eq!(pearson(&x, &[1.0; 4]), None);
        // Hand-computed: x = [1,2,3], y = [1,3,2] → r = 0.5.
        assert!((pearson(&[1.0, 2.0, 3.0], &[1.0, 3.0, 2.0]).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn mid_rank_cdf() {
        let f = MidRankCdf::new(&[1.0, 2.0, 2.0, 3.0]).unwrap();
        assert_eq!(f.eval(0.0), 0.0);
        assert_eq!(f.eval(2.0), 0.5);
        assert_eq!(f.eval(1.0), 0.125);
        assert_eq!(f.eval(9.0), 1.0);
    }
}
