//! Samplers drawing training batches from the store (method §7), deterministic for a seed.
//!
//! - [`UniformSampler`]: transitions uniformly, with replacement.
//! - [`TimestepSampler`]: transition i ∝ clip(score_i, 0, 1) + 0.01, with replacement, O(1) per draw.
//! - [`ScenarioSampler`]: scenario s ∝ score_s + 0.01 with replacement, all its
//!   transitions in random order, mixed across scenarios through a shuffle buffer.
//!
//! Scores are looked up by key — (scenario id, timestep) or scenario id — never by position.

pub mod alias;
pub mod batch;

use std::collections::HashMap;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use alias::AliasTable;
pub use batch::{Batch, ObsBatch};

use crate::error::{FeaturesError, Result};
use crate::store::Dataset;

/// The additive floor of every sampling weight.
pub const WEIGHT_FLOOR: f64 = 0.01;
/// The training batch size of the method.
pub const DEFAULT_BATCH_SIZE: usize = 512;
/// Default capacity of the scenario sampler's shuffle buffer (transitions).
pub const DEFAULT_SHUFFLE_BUFFER: usize = 8192;

/// Timestep scores keyed by (scenario id, step t).
pub type TimestepScores = HashMap<(String, usize), f32>;
/// Scenario scores keyed by scenario id.
pub type ScenarioScores = HashMap<String, f32>;

/// Something that yields global transition indices of a [`Dataset`].
pub trait Sampler {
    /// The next transition index.
    fn next_index(&mut self) -> usize;
    /// Fills `batch` with `batch.size` draws.
    fn sample(&mut self, ds: &Dataset, batch: &mut Batch) -> Result<()> {
        let indices: Vec<usize> = (0..batch.size).map(|_| self.next_index()).collect();
        batch.gather(ds, &indices)
    }
}

/// Scenario `s` of the store, or an out-of-range error naming the store's size.
fn scenario_entry(ds: &Dataset, s: usize) -> Result<&crate::store::ScenarioEntry> {
    ds.scenarios().get(s).ok_or(FeaturesError::IndexOutOfRange {
        what: "scenario",
        index: s,
        len: ds.num_scenarios(),
    })
}

/// The transitions of the chosen scenarios, in store order.
fn pool(ds: &Dataset, scenarios: &[usize]) -> Result<Vec<usize>> {
    let mut out = Vec::new();
    for &s in scenarios {
        let e = scenario_entry(ds, s)?;
        out.extend(e.transitions.clone());
    }
    if out.is_empty() {
        return Err(FeaturesError::InvalidSampler(
            "the chosen scenarios hold no transitions".into(),
        ));
    }
    Ok(out)
}

fn check_score(v: f32, scenario: &str, step: Option<usize>) -> Result<f64> {
    if v.is_finite() {
        Ok(v as f64)
    } else {
        Err(FeaturesError::InvalidScore {
            scenario: scenario.into(),
            step,
            value: v,
            reason: "not finite",
        })
    }
}

/// Uniform draws with replacement over the transitions of the chosen scenarios.
#[derive(Debug, Clone)]
pub struct UniformSampler {
    pool: Vec<usize>,
    rng: ChaCha8Rng,
}

impl UniformSampler {
    /// Over the transitions of `scenarios` (indices into `ds.scenarios()`).
    pub fn new(ds: &Dataset, scenarios: &[usize], seed: u64) -> Result<Self> {
        Ok(Self {
            pool: pool(ds, scenarios)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }
}

impl Sampler for UniformSampler {
    fn next_index(&mut self) -> usize {
        self.pool[self.rng.gen_range(0..self.pool.len())]
    }
}

/// Timestep-weighted draws with replacement: weight clip(score, 0, 1) + 0.01.
#[derive(Debug, Clone)]
pub struct TimestepSampler {
    pool: Vec<usize>,
    table: AliasTable,
    rng: ChaCha8Rng,
}

impl TimestepSampler {
    /// Every transition of `scenarios` must have a score under its (scenario id, t) key.
    pub fn new(
        ds: &Dataset,
        scenarios: &[usize],
        scores: &TimestepScores,
        seed: u64,
    ) -> Result<Self> {
        let pool = pool(ds, scenarios)?;
        let mut weights = Vec::with_capacity(pool.len());
        let mut key = (String::new(), 0usize);
        for &i in &pool {
            let (s, t) = ds.transition_key(i)?;
            key.0.clear();
            key.0.push_str(&ds.scenarios()[s].id);
            key.1 = t;
            let v = *scores
                .get(&key)
                .ok_or_else(|| FeaturesError::MissingScore {
                    scenario: key.0.clone(),
                    step: Some(t),
                })?;
            weights.push(check_score(v, &key.0, Some(t))?.clamp(0.0, 1.0) + WEIGHT_FLOOR);
        }
        Ok(Self {
            table: AliasTable::new(&weights)?,
            pool,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }
    /// The sampling probability of each pooled transition, with its global index.
    pub fn probabilities(
        &self,
        ds: &Dataset,
        scores: &TimestepScores,
    ) -> Result<Vec<(usize, f64)>> {
        let mut w = Vec::with_capacity(self.pool.len());
        for &i in &self.pool {
            let (s, t) = ds.transition_key(i)?;
            let v = scores
                .get(&(ds.scenarios()[s].id.clone(), t))
                .copied()
                .unwrap_or(0.0) as f64;
            w.push((i, v.clamp(0.0, 1.0) + WEIGHT_FLOOR));
        }
        let total: f64 = w.iter().map(|x| x.1).sum();
        Ok(w.into_iter().map(|(i, x)| (i, x / total)).collect())
    }
}

impl Sampler for TimestepSampler {
    fn next_index(&mut self) -> usize {
        self.pool[self.table.sample(&mut self.rng)]
    }
}

/// Scenario-weighted stochastic epochs: scenarios ∝ score + 0.01 with replacement, each
/// contributing all its transitions, mixed through a shuffle buffer.
#[derive(Debug, Clone)]
pub struct ScenarioSampler {
    /// Scenario indices with at least one transition, parallel to the alias table.
    scenarios: Vec<usize>,
    ranges: Vec<std::ops::Range<usize>>,
    table: AliasTable,
    buffer: Vec<usize>,
    capacity: usize,
    draws: Vec<u64>,
    rng: ChaCha8Rng,
}

impl ScenarioSampler {
    /// Every scenario in `scenarios` must have a score under its id; `buffer` is the shuffle
    /// buffer's capacity in transitions (at least 1).
    pub fn new(
        ds: &Dataset,
        scenarios: &[usize],
        scores: &ScenarioScores,
        buffer: usize,
        seed: u64,
    ) -> Result<Self> {
        let mut chosen = Vec::new();
        let mut ranges = Vec::new();
        let mut weights = Vec::new();
        for &s in scenarios {
            let e = scenario_entry(ds, s)?;
            let v = *scores
                .get(&e.id)
                .ok_or_else(|| FeaturesError::MissingScore {
                    scenario: e.id.clone(),
                    step: None,
                })?;
            let w = check_score(v, &e.id, None)? + WEIGHT_FLOOR;
            if w < 0.0 {
                return Err(FeaturesError::InvalidScore {
                    scenario: e.id.clone(),
                    step: None,
                    value: v,
                    reason: "score + 0.01 is negative",
                });
            }
            if !e.transitions.is_empty() {
                chosen.push(s);
                ranges.push(e.transitions.clone());
                weights.push(w);
            }
        }
        if chosen.is_empty() {
            return Err(FeaturesError::InvalidSampler(
                "the chosen scenarios hold no transitions".into(),
            ));
        }
        Ok(Self {
            table: AliasTable::new(&weights)?,
            draws: vec![0; chosen.len()],
            scenarios: chosen,
            ranges,
            buffer: Vec::with_capacity(buffer.max(1) + 128),
            capacity: buffer.max(1),
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }
    /// How often each scenario has been drawn so far, as (scenario index, count).
    pub fn scenario_draws(&self) -> Vec<(usize, u64)> {
        self.scenarios
            .iter()
            .copied()
            .zip(self.draws.iter().copied())
            .collect()
    }
}

impl Sampler for ScenarioSampler {
    fn next_index(&mut self) -> usize {
        while self.buffer.len() < self.capacity {
            let k = self.table.sample(&mut self.rng);
            self.draws[k] += 1;
            let start = self.buffer.len();
            self.buffer.extend(self.ranges[k].clone());
            self.buffer[start..].shuffle(&mut self.rng);
        }
        let j = self.rng.gen_range(0..self.buffer.len());
        self.buffer.swap_remove(j)
    }
}
