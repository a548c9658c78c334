//! Training batches assembled straight from the transition store.

use crate::error::Result;
use crate::layout::KEYS;
use crate::reward::NUM_REWARD_COMPONENTS;
use crate::store::record::{
    read_f32s, RecordRef, ACTION_AT, COMPONENTS_AT, FEATURES_AT, MASKS_AT, REWARD_AT,
};
use crate::store::Dataset;

/// Observations of a batch, key by key: `features[k]` is `[B, KEYS[k].shape…]` and
/// `masks[k]` is `[B, KEYS[k].rows]` (1 valid, 0 padding), all contiguous row-major f32.
#[derive(Debug, Clone, PartialEq)]
pub struct ObsBatch {
    /// Per key `k`, the features `[B, KEYS[k].shape…]`.
    pub features: [Vec<f32>; KEYS.len()],
    /// Per key `k`, the row masks `[B, KEYS[k].rows]`.
    pub masks: [Vec<f32>; KEYS.len()],
}

impl ObsBatch {
    fn new(size: usize) -> Self {
        Self {
            features: std::array::from_fn(|k| vec![0.0; size * KEYS[k].len()]),
            masks: std::array::from_fn(|k| vec![0.0; size * KEYS[k].rows]),
        }
    }
    /// The features of the key named `name`, if any.
    pub fn key(&self, name: &str) -> Option<&[f32]> {
        KEYS.iter()
            .position(|k| k.name == name)
            .map(|k| self.features[k].as_slice())
    }
    /// The masks of the key named `name`, if any.
    pub fn mask(&self, name: &str) -> Option<&[f32]> {
        KEYS.iter()
            .position(|k| k.name == name)
            .map(|k| self.masks[k].as_slice())
    }
    fn fill_row(&mut self, b: usize, rec: &RecordRef) {
        for (k, key) in KEYS.iter().enumerate() {
            let (n, m) = (key.len(), key.rows);
            read_f32s(
                rec.words(FEATURES_AT + key.feature_offset, n),
                &mut self.features[k][b * n..(b + 1) * n],
            );
            read_f32s(
                rec.words(MASKS_AT + key.mask_offset, m),
                &mut self.masks[k][b * m..(b + 1) * m],
            );
        }
    }
}

/// A batch of transitions, ready to wrap as tensors (e.g. `tch::Tensor::from_slice` then reshape).
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// B.
    pub size: usize,
    /// s_t.
    pub obs: ObsBatch,
    /// s_{t+1}.
    pub next_obs: ObsBatch,
    /// `[B, 2]` expert (accel, curvature).
    pub actions: Vec<f32>,
    /// `[B]` reward.
    pub rewards: Vec<f32>,
    /// `[B, 6]` weighted reward components.
    pub reward_components: Vec<f32>,
    /// `[B]` 1.0 on a scenario's last transition.
    pub done: Vec<f32>,
    /// `[B]` the global transition index of each row (for keys: [`Dataset::transition_key`]).
    pub indices: Vec<usize>,
}

impl Batch {
    /// A zeroed batch of `size` rows.
    pub fn new(size: usize) -> Self {
        Self {
            size,
            obs: ObsBatch::new(size),
            next_obs: ObsBatch::new(size),
            actions: vec![0.0; 2 * size],
            rewards: vec![0.0; size],
            reward_components: vec![0.0; NUM_REWARD_COMPONENTS * size],
            done: vec![0.0; size],
            indices: vec![0; size],
        }
    }

    /// Fills the batch with the transitions `indices` (one per row; `indices.len()` must be B).
    pub fn gather(&mut self, ds: &Dataset, indices: &[usize]) -> Result<()> {
        if indices.len() != self.size {
            return Err(crate::FeaturesError::InvalidSampler(format!(
                "{} indices for a batch of {}",
                indices.len(),
                self.size
            )));
        }
        ds.for_each_transition(indices, &mut Vec::new(), |row, tr| {
            self.obs.fill_row(row, &tr.current);
            self.next_obs.fill_row(row, &tr.next);
            read_f32s(
                tr.current.words(ACTION_AT, 2),
                &mut self.actions[2 * row..2 * row + 2],
            );
            self.rewards[row] = tr.current.f32_at(REWARD_AT);
            let c = NUM_REWARD_COMPONENTS;
            read_f32s(
                tr.current.words(COMPONENTS_AT, c),
                &mut self.reward_components[c * row..c * (row + 1)],
            );
            self.done[row] = if tr.current.done() { 1.0 } else { 0.0 };
            self.indices[row] = indices[row];
        })?;
        Ok(())
    }
}
