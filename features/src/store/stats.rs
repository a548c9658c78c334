//! Per-element normalisation statistics over valid entries only (padding excluded).
//!
//! Each shard keeps f64 sums (count, sum, sum of squares) over its training scenarios;
//! sums merge by addition, so the store's statistics are the merge of its shards'.

use std::path::Path;

use crate::error::{FeaturesError, Result};
use crate::layout::{Observation, FEATURE_LEN};

/// Normalised inputs are clamped to ±this.
pub const NORMALIZED_CLAMP: f32 = 10.0;
/// Elements whose standard deviation falls below this are scaled by 1 (not blown up).
pub const MIN_STD: f64 = 1e-6;

/// Merge-able sums per feature element.
#[derive(Debug, Clone, PartialEq)]
pub struct StatSums {
    pub count: Vec<f64>,
    pub sum: Vec<f64>,
    pub sum_sq: Vec<f64>,
}

impl Default for StatSums {
    fn default() -> Self {
        Self {
            count: vec![0.0; FEATURE_LEN],
            sum: vec![0.0; FEATURE_LEN],
            sum_sq: vec![0.0; FEATURE_LEN],
        }
    }
}

/// Mean and standard deviation per feature element.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalization {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
    /// Valid entries each element's statistics rest on.
    pub count: Vec<f64>,
}

impl StatSums {
    /// Adds the valid entries of one observation.
    pub fn add(&mut self, obs: &Observation, mask_of: &[usize]) {
        for (e, &m) in mask_of.iter().enumerate() {
            if obs.masks[m] > 0.5 {
                let v = obs.features[e] as f64;
                self.count[e] += 1.0;
                self.sum[e] += v;
                self.sum_sq[e] += v * v;
            }
        }
    }
    /// Adds another set of sums.
    pub fn merge(&mut self, other: &StatSums) {
        for e in 0..FEATURE_LEN {
            self.count[e] += other.count[e];
            self.sum[e] += other.sum[e];
            self.sum_sq[e] += other.sum_sq[e];
        }
    }
    /// Mean and (population) standard deviation; elements never valid get mean 0, std 1.
    pub fn finish(&self) -> Normalization {
        let mut mean = vec![0f32; FEATURE_LEN];
        let mut std = vec![1f32; FEATURE_LEN];
        for e in 0..FEATURE_LEN {
            let n = self.count[e];
            if n > 0.0 {
                let m = self.sum[e] / n;
                let var = (self.sum_sq[e] / n - m * m).max(0.0);
                mean[e] = m as f32;
                let s = var.sqrt();
                std[e] = if s < MIN_STD { 1.0 } else { s as f32 };
            }
        }
        Normalization {
            mean,
            std,
            count: self.count.clone(),
        }
    }
    /// Little-endian f64 encoding: count, sum, sum_sq, each `FEATURE_LEN` values.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(3 * 8 * FEATURE_LEN);
        for v in [&self.count, &self.sum, &self.sum_sq] {
            for x in v.iter() {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out
    }
    /// Decodes [`StatSums::to_bytes`].
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        if bytes.len() != 3 * 8 * FEATURE_LEN {
            return Err(FeaturesError::CorruptStore {
                path: path.to_path_buf(),
                reason: format!(
                    "stats file has {} bytes, expected {}",
                    bytes.len(),
                    3 * 8 * FEATURE_LEN
                ),
            });
        }
        let vals: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect();
        Ok(Self {
            count: vals[..FEATURE_LEN].to_vec(),
            sum: vals[FEATURE_LEN..2 * FEATURE_LEN].to_vec(),
            sum_sq: vals[2 * FEATURE_LEN..].to_vec(),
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
}
