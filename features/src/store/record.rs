//! The fixed record layout of the store: one record per stored step, little-endian 4-byte words.
//!
//! | word | content |
//! |---|---|
//! | 0 | scenario index within the shard (u32) |
//! | 1 | step t (u32) |
//! | 2 | flags (u32): bit 0 a transition starts here, bit 1 `done` |
//! | 3 | reserved, 0 |
//! | 4 … 4+1453 | features at t (f32, [`crate::KEYS`] order) |
//! | … +87 | masks at t (f32, 1 valid / 0 padding) |
//! | … +2 | expert action (accel, curvature) (f32; 0 when no transition) |
//! | … +1 | reward (f32) |
//! | … +6 | reward components (f32) |
//!
//! The next observation of the transition in record `r` is the observation of record
//! `r + 1`: a scenario's steps are stored consecutively and a transition exists only where
//! step t+1 is stored right after step t.

use crate::actions::Action;
use crate::layout::{Observation, FEATURE_LEN, MASK_LEN, OBS_LEN};
use crate::reward::NUM_REWARD_COMPONENTS;
use crate::transitions::StepRecord;

/// Words before the observation.
pub const HEADER_WORDS: usize = 4;
/// Word offset of the features.
pub const FEATURES_AT: usize = HEADER_WORDS;
/// Word offset of the masks.
pub const MASKS_AT: usize = FEATURES_AT + FEATURE_LEN;
/// Word offset of the action.
pub const ACTION_AT: usize = HEADER_WORDS + OBS_LEN;
/// Word offset of the reward.
pub const REWARD_AT: usize = ACTION_AT + 2;
/// Word offset of the reward components.
pub const COMPONENTS_AT: usize = REWARD_AT + 1;
/// Words per record (1,553).
pub const RECORD_WORDS: usize = COMPONENTS_AT + NUM_REWARD_COMPONENTS;
/// Bytes per record (6,212).
pub const RECORD_BYTES: usize = 4 * RECORD_WORDS;

/// Flag bit: a transition starts at this record.
pub const FLAG_TRANSITION: u32 = 1;
/// Flag bit: this transition is its scenario's last.
pub const FLAG_DONE: u32 = 2;

/// Appends the little-endian encoding of one step to `out`.
pub fn encode(scenario_in_shard: u32, step: &StepRecord, out: &mut Vec<u8>) {
    let start = out.len();
    out.reserve(RECORD_BYTES);
    let flags = step.transition.as_ref().map_or(0, |tr| {
        FLAG_TRANSITION | if tr.done { FLAG_DONE } else { 0 }
    });
    for w in [scenario_in_shard, step.t as u32, flags, 0] {
        out.extend_from_slice(&w.to_le_bytes());
    }
    let put = |out: &mut Vec<u8>, v: &[f32]| {
        v.iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes()))
    };
    put(out, &step.obs.features);
    put(out, &step.obs.masks);
    match &step.transition {
        Some(tr) => {
            put(out, &[tr.action.accel, tr.action.curvature, tr.reward]);
            put(out, &tr.components);
        }
        None => put(out, &[0.0; 3 + NUM_REWARD_COMPONENTS]),
    }
    debug_assert_eq!(out.len() - start, RECORD_BYTES);
}

/// A view of one encoded record.
#[derive(Debug, Clone, Copy)]
pub struct RecordRef<'a> {
    bytes: &'a [u8],
}

#[inline]
fn word(bytes: &[u8], w: usize) -> [u8; 4] {
    [
        bytes[4 * w],
        bytes[4 * w + 1],
        bytes[4 * w + 2],
        bytes[4 * w + 3],
    ]
}

/// Decodes little-endian f32 words `src` into `dst` (same length in words).
#[inline]
pub fn read_f32s(src: &[u8], dst: &mut [f32]) {
    for (d, c) in dst.iter_mut().zip(src.chunks_exact(4)) {
        *d = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
}

impl<'a> RecordRef<'a> {
    /// Wraps `RECORD_BYTES` bytes.
    pub fn new(bytes: &'a [u8]) -> Self {
        debug_assert_eq!(bytes.len(), RECORD_BYTES);
        Self { bytes }
    }
    /// The raw bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.bytes
    }
    /// Scenario index within the shard.
    pub fn scenario_in_shard(&self) -> u32 {
        u32::from_le_bytes(word(self.bytes, 0))
    }
    /// Step t.
    pub fn step(&self) -> u32 {
        u32::from_le_bytes(word(self.bytes, 1))
    }
    /// Flag bits.
    pub fn flags(&self) -> u32 {
        u32::from_le_bytes(word(self.bytes, 2))
    }
    /// Whether a transition starts here.
    pub fn has_transition(&self) -> bool {
        self.flags() & FLAG_TRANSITION != 0
    }
    /// Whether this is the scenario's last transition.
    pub fn done(&self) -> bool {
        self.flags() & FLAG_DONE != 0
    }
    /// Bytes of words `[from, from + len)`.
    #[inline]
    pub fn words(&self, from: usize, len: usize) -> &'a [u8] {
        &self.bytes[4 * from..4 * (from + len)]
    }
    /// Float word `w`.
    #[inline]
    pub fn f32_at(&self, w: usize) -> f32 {
        f32::from_le_bytes(word(self.bytes, w))
    }
    /// The observation (features and masks).
    pub fn observation(&self) -> Observation {
        let mut obs = Observation::zeroed();
        read_f32s(self.words(FEATURES_AT, FEATURE_LEN), &mut obs.features);
        read_f32s(self.words(MASKS_AT, MASK_LEN), &mut obs.masks);
        obs
    }
    /// The expert action.
    pub fn action(&self) -> Action {
        Action {
            accel: self.f32_at(ACTION_AT),
            curvature: self.f32_at(ACTION_AT + 1),
        }
    }
    /// The reward.
    pub fn reward(&self) -> f32 {
        self.f32_at(REWARD_AT)
    }
    /// The reward components.
    pub fn components(&self) -> [f32; NUM_REWARD_COMPONENTS] {
        std::array::from_fn(|k| self.f32_at(COMPONENTS_AT + k))
    }
}
