//! The fixed shapes of the state features (method §4) and the flat order they are stored in.
//!
//! Every key is a `[rows, cols]` block of f32 with one mask value per row (1 = valid, 0 =
//! padding). A flat observation holds all features key by key in [`KEYS`] order
//! (`FEATURE_LEN` floats), then all masks in the same order (`MASK_LEN` floats).

/// Number of other agents in the `agents` key.
pub const NUM_AGENTS: usize = 16;
/// Values per agent: x, y, vx, vy, cos h, sin h, length, width, is_vehicle, is_pedestrian_or_cyclist.
pub const AGENT_DIM: usize = 10;
/// Number of lane centrelines in the `map` key.
pub const NUM_LANES: usize = 64;
/// Points each lane is resampled to (equally spaced in arc length, ends included).
pub const LANE_POINTS: usize = 10;
/// Values per lane: the resampled points flattened as (x, y).
pub const LANE_DIM: usize = 2 * LANE_POINTS;
/// Goal horizons in steps (1 … 5 s at 10 Hz).
pub const GOAL_OFFSETS_STEPS: [usize; 5] = [10, 20, 30, 40, 50];
/// Number of goal points.
pub const NUM_GOALS: usize = GOAL_OFFSETS_STEPS.len();

/// One feature key: its name, its shape and where it lies in a flat observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeatureKey {
    /// The key name used in batches and docs (`ego`, `agents`, `map`, `traffic_lights`, `goal`).
    pub name: &'static str,
    /// Rows; the key has one mask value per row.
    pub rows: usize,
    /// Values per row.
    pub cols: usize,
    /// Offset of the key's features in the flat feature block.
    pub feature_offset: usize,
    /// Offset of the key's masks in the flat mask block.
    pub mask_offset: usize,
    /// The shape the method gives the key (without the batch dimension).
    pub shape: &'static [usize],
}

impl FeatureKey {
    /// Number of feature values of the key.
    pub const fn len(&self) -> usize {
        self.rows * self.cols
    }
    /// Whether the key holds no values (never true for the method's keys).
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Index of `ego` in [`KEYS`].
pub const EGO: usize = 0;
/// Index of `agents` in [`KEYS`].
pub const AGENTS: usize = 1;
/// Index of `map` in [`KEYS`].
pub const MAP: usize = 2;
/// Index of `traffic_lights` in [`KEYS`].
pub const TRAFFIC_LIGHTS: usize = 3;
/// Index of `goal` in [`KEYS`].
pub const GOAL: usize = 4;

/// The five keys in storage order.
pub const KEYS: [FeatureKey; 5] = [
    FeatureKey {
        name: "ego",
        rows: 1,
        cols: 1,
        feature_offset: 0,
        mask_offset: 0,
        shape: &[1],
    },
    FeatureKey {
        name: "agents",
        rows: NUM_AGENTS,
        cols: AGENT_DIM,
        feature_offset: 1,
        mask_offset: 1,
        shape: &[NUM_AGENTS, AGENT_DIM],
    },
    FeatureKey {
        name: "map",
        rows: NUM_LANES,
        cols: LANE_DIM,
        feature_offset: 1 + NUM_AGENTS * AGENT_DIM,
        mask_offset: 1 + NUM_AGENTS,
        shape: &[NUM_LANES, LANE_DIM],
    },
    FeatureKey {
        name: "traffic_lights",
        rows: 1,
        cols: 2,
        feature_offset: 1 + NUM_AGENTS * AGENT_DIM + NUM_LANES * LANE_DIM,
        mask_offset: 1 + NUM_AGENTS + NUM_LANES,
        shape: &[2],
    },
    FeatureKey {
        name: "goal",
        rows: NUM_GOALS,
        cols: 2,
        feature_offset: 1 + NUM_AGENTS * AGENT_DIM + NUM_LANES * LANE_DIM + 2,
        mask_offset: 1 + NUM_AGENTS + NUM_LANES + 1,
        shape: &[NUM_GOALS, 2],
    },
];

/// Feature floats in one observation (1,453).
pub const FEATURE_LEN: usize =
    1 + NUM_AGENTS * AGENT_DIM + NUM_LANES * LANE_DIM + 2 + NUM_GOALS * 2;
/// Mask floats in one observation (87).
pub const MASK_LEN: usize = 1 + NUM_AGENTS + NUM_LANES + 1 + NUM_GOALS;
/// Floats of one flat observation: features then masks.
pub const OBS_LEN: usize = FEATURE_LEN + MASK_LEN;

/// The state features of one step, flat: `features` in [`KEYS`] order, `masks` likewise.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// `FEATURE_LEN` values; padding rows are zero.
    pub features: Vec<f32>,
    /// `MASK_LEN` values, 1.0 valid and 0.0 padding.
    pub masks: Vec<f32>,
}

impl Default for Observation {
    fn default() -> Self {
        Self::zeroed()
    }
}

impl Observation {
    /// All-padding observation (every value and mask 0).
    pub fn zeroed() -> Self {
        Self {
            features: vec![0.0; FEATURE_LEN],
            masks: vec![0.0; MASK_LEN],
        }
    }
    /// The feature values of key `k` (an index into [`KEYS`]).
    pub fn key(&self, k: usize) -> &[f32] {
        let key = &KEYS[k];
        &self.features[key.feature_offset..key.feature_offset + key.len()]
    }
    /// The mask values of key `k`.
    pub fn key_mask(&self, k: usize) -> &[f32] {
        let key = &KEYS[k];
        &self.masks[key.mask_offset..key.mask_offset + key.rows]
    }
    /// Row `row` of key `k` (one agent, one lane, one goal point).
    pub fn row(&self, k: usize, row: usize) -> &[f32] {
        let key = &KEYS[k];
        let start = key.feature_offset + row * key.cols;
        &self.features[start..start + key.cols]
    }
    /// Writes row `row` of key `k` and sets its mask to valid.
    pub(crate) fn set_row(&mut self, k: usize, row: usize, values: &[f32]) {
        let key = &KEYS[k];
        let start = key.feature_offset + row * key.cols;
        self.features[start..start + key.cols].copy_from_slice(values);
        self.masks[key.mask_offset + row] = 1.0;
    }
    /// Whether row `row` of key `k` is valid.
    pub fn is_valid(&self, k: usize, row: usize) -> bool {
        self.masks[KEYS[k].mask_offset + row] > 0.5
    }
    /// Copies the observation into `out` (`OBS_LEN` floats): features then masks.
    pub fn write_flat(&self, out: &mut [f32]) {
        out[..FEATURE_LEN].copy_from_slice(&self.features);
        out[FEATURE_LEN..OBS_LEN].copy_from_slice(&self.masks);
    }
    /// Reads an observation back from `OBS_LEN` flat floats.
    pub fn from_flat(flat: &[f32]) -> Self {
        Self {
            features: flat[..FEATURE_LEN].to_vec(),
            masks: flat[FEATURE_LEN..OBS_LEN].to_vec(),
        }
    }
    /// For each feature element, the index of the mask value that governs it.
    pub fn mask_index_of_feature() -> Vec<usize> {
        let mut out = vec![0; FEATURE_LEN];
        for key in &KEYS {
            for r in 0..key.rows {
                for c in 0..key.cols {
                    out[key.feature_offset + r * key.cols + c] = key.mask_offset + r;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_tile_the_flat_blocks() {
        let mut f = 0;
        let mut m = 0;
        for key in &KEYS {
            assert_eq!(key.feature_offset, f, "{}", key.name);
            assert_eq!(key.mask_offset, m, "{}", key.name);
            assert_eq!(
                key.shape.iter().product::<usize>(),
                key.len(),
                "{}",
                key.name
            );
            f += key.len();
            m += key.rows;
        }
        assert_eq!((f, m), (FEATURE_LEN, MASK_LEN));
        assert_eq!((FEATURE_LEN, MASK_LEN), (1453, 87));
    }
}
