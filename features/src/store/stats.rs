//! Per-element normalisation statistics over valid entries only (padding excluded).
//!
//! Each shard keeps exact sums (count, sum, sum of squares) over its training scenarios.
//! Every term is converted once to a fixed-point integer with [`FRAC_BITS`] fractional bits
//! (a power-of-two scaling of an f32 value or of its exactly representable f64 square, then
//! one rounding), and the sums are integer additions. Integer addition is associative, so
//! any grouping of the same terms -- one process, or many shards merged in any order --
//! gives bit-identical sums and hence bit-identical means and standard deviations.
//! Range: the sums hold magnitudes up to 2^(127 − FRAC_BITS) ≈ 6·10^23 (saturating beyond,
//! far above any feature's sum of squares); resolution 2^−48 ≈ 3.6·10^−15 per term.

use std::path::Path;

use crate::error::{FeaturesError, Result};
use crate::layout::{Observation, FEATURE_LEN};

/// Normalised inputs are clamped to ±this.
pub const NORMALIZED_CLAMP: f32 = 10.0;
/// Elements whose standard deviation falls below this are scaled by 1 (not blown up).
pub const MIN_STD: f64 = 1e-6;
/// Fractional bits of the fixed-point sums.
pub const FRAC_BITS: i32 = 48;
/// Bytes per element in the stats file: u64 count, i128 sum, i128 sum of squares.
const ELEMENT_BYTES: usize = 8 + 16 + 16;

/// `v` as a fixed-point integer (round to nearest; saturating outside the i128 range).
#[inline]
pub fn to_fixed(v: f64) -> i128 {
    (v * (FRAC_BITS as f64).exp2()).round() as i128
}

/// A fixed-point integer back to f64 (one rounding).
#[inline]
pub fn from_fixed(v: i128) -> f64 {
    v as f64 * (-FRAC_BITS as f64).exp2()
}

/// Merge-able exact sums per feature element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StatSums {
    /// Number of valid values added, per element.
    pub count: Vec<u64>,
    /// Σ v in fixed point ([`to_fixed`]).
    pub sum: Vec<i128>,
    /// Σ v² in fixed point.
    pub sum_sq: Vec<i128>,
}

impl Default for StatSums {
    fn default() -> Self {
        Self {
            count: vec![0; FEATURE_LEN],
            sum: vec![0; FEATURE_LEN],
            sum_sq: vec![0; FEATURE_LEN],
        }
    }
}

/// Mean and standard deviation per feature element.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalization {
    /// Mean per element (0 where never valid).
    pub mean: Vec<f32>,
    /// Population standard deviation per element (1 where never valid or below [`MIN_STD`]).
    pub std: Vec<f32>,
    /// Valid entries each element's statistics rest on.
    pub count: Vec<f64>,
}

impl StatSums {
    /// Adds one value of element `e`.
    #[inline]
    pub fn add_value(&mut self, e: usize, v: f32) {
        let v = v as f64;
        self.count[e] += 1;
        self.sum[e] = self.sum[e].saturating_add(to_fixed(v));
        self.sum_sq[e] = self.sum_sq[e].saturating_add(to_fixed(v * v));
    }
    /// Adds the valid entries of one observation.
    pub fn add(&mut self, obs: &Observation, mask_of: &[usize]) {
        for (e, &m) in mask_of.iter().enumerate() {
            if obs.masks[m] > 0.5 {
                self.add_value(e, obs.features[e]);
            }
        }
    }
    /// Adds another set of sums (exact, so the order of merges does not matter).
    pub fn merge(&mut self, other: &StatSums) {
        for e in 0..FEATURE_LEN {
            self.count[e] += other.count[e];
            self.sum[e] = self.sum[e].saturating_add(other.sum[e]);
            self.sum_sq[e] = self.sum_sq[e].saturating_add(other.sum_sq[e]);
        }
    }
    /// Mean and (population) standard deviation; elements never valid get mean 0, std 1.
    pub fn finish(&self) -> Normalization {
        let mut mean = vec![0f32; FEATURE_LEN];
        let mut std = vec![1f32; FEATURE_LEN];
        for e in 0..FEATURE_LEN {
            let n = self.count[e] as f64;
            if n > 0.0 {
                let m = from_fixed(self.sum[e]) / n;
                let var = (from_fixed(self.sum_sq[e]) / n - m * m).max(0.0);
                mean[e] = m as f32;
                let s = var.sqrt();
                std[e] = if s < MIN_STD { 1.0 } else { s as f32 };
            }
        }
        Normalization {
            mean,
            std,
            count: self.count.iter().map(|&c| c as f64).collect(),
        }
    }
    /// Little-endian encoding: `FEATURE_LEN` u64 counts, then i128 sums, then i128 sums of squares.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(ELEMENT_BYTES * FEATURE_LEN);
        for c in &self.count {
            out.extend_from_slice(&c.to_le_bytes());
        }
        for v in self.sum.iter().chain(&self.sum_sq) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }
    /// Decodes [`StatSums::to_bytes`].
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        if bytes.len() != ELEMENT_BYTES * FEATURE_LEN {
            return Err(FeaturesError::CorruptStore {
                path: path.to_path_buf(),
                reason: format!(
                    "stats file has {} bytes, expected {}",
                    bytes.len(),
                    ELEMENT_BYTES * FEATURE_LEN
                ),
            });
        }
        let (counts, rest) = bytes.split_at(8 * FEATURE_LEN);
        let count = counts
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        let wide: Vec<i128> = rest
            .chunks_exact(16)
            .map(|c| i128::from_le_bytes(c.try_into().unwrap_or([0; 16])))
            .collect();
        Ok(Self {
            count,
            sum: wide[..FEATURE_LEN].to_vec(),
            sum_sq: wide[FEATURE_LEN..].to_vec(),
        })
    }
}

impl Normalization {
    /// Normalises `features` in place: valid entries become (x − mean)/std clamped to
    /// ±[`NORMALIZED_CLAMP`], padding entries stay 0. `masks` has one value per row of
    /// each key; `mask_of` maps elements to mask indices ([`Observation::mask_index_of_feature`]).
    pub fn normalize(&self, features: &mut [f32], masks: &[f32], mask_of: &[usize]) {
        for (e, x) in features.iter_mut().enumerate().take(FEATURE_LEN) {
            *x = if masks[mask_of[e]] > 0.5 {
                ((*x - self.mean[e]) / self.std[e]).clamp(-NORMALIZED_CLAMP, NORMALIZED_CLAMP)
            } else {
                0.0
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{AGENTS, KEYS};

    #[test]
    fn padding_is_excluded() {
        let mask_of = Observation::mask_index_of_feature();
        let mut sums = StatSums::default();
        // Two observations: agent row 0 valid with x = 2 and x = 4; row 1 padding (zeros) in both.
        for x in [2.0f32, 4.0] {
            let mut obs = Observation::zeroed();
            let mut row = [0f32; 10];
            row[0] = x;
            obs.set_row(AGENTS, 0, &row);
            sums.add(&obs, &mask_of);
        }
        let norm = sums.finish();
        let e0 = KEYS[AGENTS].feature_offset;
        let e1 = e0 + KEYS[AGENTS].cols; // row 1, x
        assert_eq!(norm.count[e0], 2.0);
        assert_eq!(
            (sums.sum[e0], sums.sum_sq[e0]),
            (to_fixed(6.0), to_fixed(20.0))
        );
        assert_eq!(norm.mean[e0], 3.0);
        assert_eq!(norm.std[e0], 1.0);
        assert_eq!(norm.count[e1], 0.0);
        assert_eq!((norm.mean[e1], norm.std[e1]), (0.0, 1.0));
        // Merging two halves equals the whole.
        let mut a = StatSums::default();
        let mut b = StatSums::default();
        let mut o = Observation::zeroed();
        o.set_row(AGENTS, 0, &[2.0, 0., 0., 0., 0., 0., 0., 0., 0., 0.]);
        a.add(&o, &mask_of);
        o.set_row(AGENTS, 0, &[4.0, 0., 0., 0., 0., 0., 0., 0., 0., 0.]);
        b.add(&o, &mask_of);
        a.merge(&b);
        assert_eq!(a, sums);
        assert_eq!(
            StatSums::from_bytes(&a.to_bytes(), Path::new("x")).unwrap(),
            a
        );
    }

    #[test]
    fn sums_are_exact_whatever_the_grouping() {
        // Values whose f64 sum depends on the order: 1e8, 1, -1e8, 1e-3, ... in f64 the
        // left-to-right and the pairwise sums differ; the fixed-point sums may not.
        let vals: Vec<f32> = (0..4000)
            .map(|k| {
                let x = ((k * 7919) % 1000) as f32 / 7.0;
                if k % 3 == 0 {
                    x * 1e5
                } else if k % 3 == 1 {
                    -x * 1e-3
                } else {
                    x
                }
            })
            .collect();
        let mut whole = StatSums::default();
        for &v in &vals {
            whole.add_value(5, v);
        }
        // Four interleaved parts merged in two different orders.
        let mut parts = vec![StatSums::default(); 4];
        for (k, &v) in vals.iter().enumerate() {
            parts[(k * 31 + 7) % 4].add_value(5, v);
        }
        let mut fwd = StatSums::default();
        parts.iter().for_each(|p| fwd.merge(p));
        let mut rev = StatSums::default();
        parts.iter().rev().for_each(|p| rev.merge(p));
        assert_eq!(fwd, whole);
        assert_eq!(rev, whole);
        // And the mean agrees with an f64 reference to the fixed-point resolution.
        let m64 = vals.iter().map(|&v| v as f64).sum::<f64>() / vals.len() as f64;
        let got = from_fixed(whole.sum[5]) / whole.count[5] as f64;
        assert!(
            (got - m64).abs() < 1e-9 * m64.abs().max(1.0),
            "{got} vs {m64}"
        );
        assert_eq!(to_fixed(1.5), 3i128 << (FRAC_BITS - 1));
        assert_eq!(from_fixed(to_fixed(-0.25)), -0.25);
    }
}
