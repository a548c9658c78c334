//! Input normalisation carried with the networks: per-element mean and std of the training
//! set's valid entries (the featurizer's statistics), clamped to ±10, padding kept at 0.
//! It lives in the checkpoint, so a saved agent evaluates on the same scale it trained on.

use features::layout::{FeatureKey, KEYS};
use features::sampler::ObsBatch;
use features::store::Normalization;
use features::{Observation, FEATURE_LEN};
use tch::{Device, Tensor};

use crate::batch::Obs;
use crate::error::{LearnError, Result};

/// Normalised values are clamped to ± this (method.md §4).
pub const NORMALIZED_CLAMP: f64 = 10.0;

/// Per-key mean and std tensors shaped [rows, cols].
#[derive(Debug)]
pub struct ObsNormalizer {
    mean: Vec<Tensor>,
    std: Vec<Tensor>,
    flat_mean: Vec<f32>,
    flat_std: Vec<f32>,
}

fn per_key(flat: &[f32], key: &FeatureKey, device: Device) -> Tensor {
    let part = &flat[key.feature_offset..key.feature_offset + key.len()];
    Tensor::from_slice(part)
        .reshape([key.rows as i64, key.cols as i64])
        .to_device(device)
}

impl ObsNormalizer {
    /// From flat per-element statistics (`FEATURE_LEN` each).
    pub fn new(mean: Vec<f32>, std: Vec<f32>, device: Device) -> Result<Self> {
        if mean.len() != FEATURE_LEN || std.len() != FEATURE_LEN {
            return Err(LearnError::BatchShape {
                field: "normalizer",
                expected: FEATURE_LEN,
                got: mean.len().min(std.len()),
            });
        }
        if std.iter().any(|s| !(s.is_finite() && *s > 0.0)) || mean.iter().any(|m| !m.is_finite()) {
            return Err(LearnError::Config(
                "normalisation statistics must be finite with std > 0".into(),
            ));
        }
        Ok(Self::build(mean, std, device))
    }
    fn build(mean: Vec<f32>, std: Vec<f32>, device: Device) -> Self {
        Self {
            mean: KEYS.iter().map(|k| per_key(&mean, k, device)).collect(),
            std: KEYS.iter().map(|k| per_key(&std, k, device)).collect(),
            flat_mean: mean,
            flat_std: std,
        }
    }
    /// From the featurizer's dataset statistics; fails as [`ObsNormalizer::new`] does.
    pub fn from_stats(stats: &Normalization, device: Device) -> Result<Self> {
        Self::new(stats.mean.clone(), stats.std.clone(), device)
    }
    /// Mean 0, std 1: inputs pass unchanged except for the clamp and the zeroed padding.
    pub fn identity(device: Device) -> Self {
        Self::build(vec![0.0; FEATURE_LEN], vec![1.0; FEATURE_LEN], device)
    }
    /// The flat statistics, for checkpoints.
    pub fn tensors(&self) -> [(String, Tensor); 2] {
        [
            ("norm.mean".into(), Tensor::from_slice(&self.flat_mean)),
            ("norm.std".into(), Tensor::from_slice(&self.flat_std)),
        ]
    }
    /// From the `norm.mean` / `norm.std` tensors of a checkpoint (`FEATURE_LEN` values each, any
    /// shape); fails as [`ObsNormalizer::new`] does.
    pub fn from_tensors(mean: &Tensor, std: &Tensor, device: Device) -> Result<Self> {
        let to_vec =
            |t: &Tensor| -> Result<Vec<f32>> { Ok(Vec::<f32>::try_from(t.flatten(0, -1))?) };
        Self::new(to_vec(mean)?, to_vec(std)?, device)
    }

    /// Normalises key `k`'s features [B, rows·cols] with its row masks [B, rows].
    fn key(
        &self,
        k: usize,
        features: &[f32],
        masks: &[f32],
        b: i64,
        device: Device,
    ) -> Result<(Tensor, Tensor)> {
        let key = &KEYS[k];
        let (rows, cols) = (key.rows as i64, key.cols as i64);
        if features.len() as i64 != b * rows * cols || masks.len() as i64 != b * rows {
            return Err(LearnError::BatchShape {
                field: key.name,
                expected: (b * rows * cols) as usize,
                got: features.len(),
            });
        }
        let x = Tensor::from_slice(features)
            .reshape([b, rows, cols])
            .to_device(device);
        let m = Tensor::from_slice(masks)
            .reshape([b, rows])
            .to_device(device);
        let z = ((x - &self.mean[k]) / &self.std[k]).clamp(-NORMALIZED_CLAMP, NORMALIZED_CLAMP)
            * m.unsqueeze(-1);
        Ok((z, m))
    }

    /// Tensors of a sampler batch, normalised.
    pub fn obs_from_batch(&self, batch: &ObsBatch, b: usize, device: Device) -> Result<Obs> {
        let b = b as i64;
        let mut keys = Vec::with_capacity(KEYS.len());
        for k in 0..KEYS.len() {
            keys.push(self.key(k, &batch.features[k], &batch.masks[k], b, device)?);
        }
        Ok(assemble(keys, b))
    }

    /// Tensors of individual observations (closed-loop evaluation), normalised.
    pub fn obs_from_observations(&self, obs: &[&Observation], device: Device) -> Result<Obs> {
        let b = obs.len();
        let mut keys = Vec::with_capacity(KEYS.len());
        for (k, key) in KEYS.iter().enumerate() {
            let mut f = Vec::with_capacity(b * key.len());
            let mut m = Vec::with_capacity(b * key.rows);
            for o in obs {
                f.extend_from_slice(o.key(k));
                m.extend_from_slice(o.key_mask(k));
            }
            keys.push(self.key(k, &f, &m, b as i64, device)?);
        }
        Ok(assemble(keys, b as i64))
    }
}

/// Builds `Obs` from the per-key (features [B, rows, cols], masks [B, rows]) in `KEYS` order.
fn assemble(mut keys: Vec<(Tensor, Tensor)>, b: i64) -> Obs {
    use features::layout::{AGENTS, EGO, GOAL, MAP, TRAFFIC_LIGHTS};
    let mut take = |k: usize| std::mem::replace(&mut keys[k], (Tensor::new(), Tensor::new()));
    let (ego, _) = take(EGO);
    let (agents, agents_mask) = take(AGENTS);
    let (map, map_mask) = take(MAP);
    let (tl, _) = take(TRAFFIC_LIGHTS);
    let (goal, goal_mask) = take(GOAL);
    Obs {
        ego: ego.reshape([b, -1]),
        agents,
        agents_mask,
        map,
        map_mask,
        traffic_lights: tl.reshape([b, -1]),
        goal,
        goal_mask,
    }
}

/// A training batch of the featurizer as tensors, normalised.
pub fn batch_from_features(
    norm: &ObsNormalizer,
    batch: &features::sampler::Batch,
    device: Device,
) -> Result<crate::batch::Batch> {
    let b = batch.size;
    Ok(crate::batch::Batch {
        obs: norm.obs_from_batch(&batch.obs, b, device)?,
        next_obs: norm.obs_from_batch(&batch.next_obs, b, device)?,
        action: Tensor::from_slice(&batch.actions)
            .reshape([b as i64, 2])
            .to_device(device),
        reward: Tensor::from_slice(&batch.rewards).to_device(device),
        done: Tensor::from_slice(&batch.done).to_device(device),
    })
}
