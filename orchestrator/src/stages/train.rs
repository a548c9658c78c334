//! Training the eight agents: the same schedule and training scenarios for all, differing
//! only in the BC term and in how their batches are sampled.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context;
use features::sampler::{
    Sampler, ScenarioSampler, TimestepSampler, UniformSampler, DEFAULT_SHUFFLE_BUFFER,
};
use features::store::Dataset;
use learn::train::{train, ClosedLoopValidation, Outcome, TrainInputs, TrainSpec};
use scoring::{Level, ScoreKind};

use super::data::Index;
use super::featurize::{store_key, validation_rows};
use super::score::{score_stage, ScoreInputs, Scores};
use super::{json, stable_hash};
use crate::config::{SuiteConfig, TrainSection};
use crate::progress;
use crate::validation::ClosedLoopValidator;

pub use scoring::agents::{Agent, AgentDef, Sampling, AGENTS};

/// A folder-safe form of an agent name (`CQL+BC` → `CQL_BC`).
pub fn folder_name(agent: &str) -> String {
    agent
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn sampler_seed(seed: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(17)
}

/// What every run of a suite trains and validates on.
#[derive(Clone, Copy)]
pub struct TrainData<'a> {
    pub store_key: &'a str,
    pub ds: &'a Dataset,
    /// The store rows of the validation scenarios (the held-out metrics).
    pub validation: &'a [usize],
    /// Closed-loop validation on the validation scenarios (`None`: off).
    pub closed_loop: Option<&'a dyn ClosedLoopValidation>,
    pub scores: &'a Scores,
}

/// What training reads, owned ([`TrainData`] borrows it): the store and its key, the scores,
/// the store rows of the validation scenarios and the closed-loop validator.
pub struct TrainSources {
    pub store_key: String,
    pub ds: Dataset,
    pub scores: Scores,
    pub validation: Vec<usize>,
    pub closed_loop: Option<ClosedLoopValidator>,
}

impl TrainSources {
    /// Scores the featurized store (or finds the cached scores) and builds the validator.
    pub fn build(
        cfg: &SuiteConfig,
        work: &Path,
        store_dir: &Path,
        ds: Dataset,
        index: &Index,
        events_csv: Option<&Path>,
        device: tch::Device,
    ) -> anyhow::Result<Self> {
        let store_key = store_key(store_dir);
        let inputs = ScoreInputs::for_suite(cfg, work, &store_key, &ds, index, events_csv, device);
        let scores = score_stage(&inputs, &[ScoreKind::Hybrid])?;
        let validation = validation_rows(index, &ds);
        let closed_loop = ClosedLoopValidator::for_index(index, &cfg.train, &cfg.eval)?;
        Ok(Self {
            store_key,
            ds,
            scores,
            validation,
            closed_loop,
        })
    }

    pub fn data(&self) -> TrainData<'_> {
        TrainData {
            store_key: &self.store_key,
            ds: &self.ds,
            validation: &self.validation,
            closed_loop: self.closed_loop.as_ref().map(|v| v as _),
            scores: &self.scores,
        }
    }
}

/// Trains (or resumes, or finds finished) one agent for one seed; returns its run folder.
pub fn train_agent(
    root: &Path,
    data: &TrainData<'_>,
    agent: &AgentDef,
    section: &TrainSection,
    seed: u64,
    device: tch::Device,
    pb: &indicatif::ProgressBar,
) -> anyhow::Result<PathBuf> {
    let mut cql = section.cql.clone();
    cql.bc = agent.bc;
    let spec = TrainSpec {
        cql,
        seed,
        log_every: section.log_every,
        validate_every: section.validate_every,
        checkpoint_every: section.checkpoint_every,
        validation_transitions: section.validation_transitions,
    };
    // One folder for all agents trained on these inputs; each run's train.json guards its spec.
    let TrainData {
        store_key,
        ds,
        validation,
        closed_loop,
        scores,
    } = *data;
    let key = stable_hash(&[
        "train",
        store_key,
        &scores.dir.display().to_string(),
        &json(section)?,
    ]);
    let dir = root
        .join(format!("agents-{}", &key[..12]))
        .join(folder_name(agent.name))
        .join(format!("seed-{seed}"));
    if dir.join("final.safetensors").exists() {
        pb.inc(spec.cql.steps);
        return Ok(dir);
    }
    let train_scenarios = ds.train_scenarios();
    let make_sampler = || -> learn::Result<Box<dyn Sampler>> {
        let err = |e: features::FeaturesError| {
            learn::LearnError::Config(format!("sampler of {}: {e}", agent.name))
        };
        let s = sampler_seed(seed);
        Ok(match agent.sampling {
            Sampling::Uniform => {
                Box::new(UniformSampler::new(ds, &train_scenarios, s).map_err(err)?)
            }
            Sampling::Scores(kind, Level::Timestep) => {
                let (_, map) =
                    scoring::read_timestep_scores(&scores.path(kind, Level::Timestep), None)
                        .map_err(|e| learn::LearnError::Config(e.to_string()))?;
                Box::new(TimestepSampler::new(ds, &train_scenarios, &map, s).map_err(err)?)
            }
            Sampling::Scores(kind, Level::Scenario) => {
                let (_, map) =
                    scoring::read_scenario_scores(&scores.path(kind, Level::Scenario), None)
                        .map_err(|e| learn::LearnError::Config(e.to_string()))?;
                Box::new(
                    ScenarioSampler::new(ds, &train_scenarios, &map, DEFAULT_SHUFFLE_BUFFER, s)
                        .map_err(err)?,
                )
            }
        })
    };
    // Runs side by side share the bar, so each adds what it did since its last call.
    let reported = std::cell::Cell::new(0);
    let progress = |n: u64| {
        pb.inc(n.saturating_sub(reported.replace(n)));
    };
    let inputs = TrainInputs {
        dataset: ds,
        validation_scenarios: validation,
        make_sampler: &make_sampler,
        device,
        progress: &progress,
        stop: &progress::STOP,
        closed_loop,
    };
    pb.set_message(format!("{} seed {seed}", agent.name));
    match train(&dir, &spec, &inputs)
        .with_context(|| format!("training {} (seed {seed})", agent.name))?
    {
        Outcome::Finished => Ok(dir),
        Outcome::Interrupted { at_step } => {
            anyhow::bail!(
                "interrupted while training {} at update {at_step}; run again to resume",
                agent.name
            )
        }
    }
}

/// How many runs train side by side: on a CPU, one per libtorch thread, each with one
/// thread (`learn::parallel_runs`), so a run's weights do not depend on the arrangement; on
/// CUDA one at a time.
pub fn lanes(device: tch::Device, runs: usize) -> usize {
    match device {
        tch::Device::Cpu => (tch::get_num_threads().max(1) as usize).clamp(1, runs.max(1)),
        _ => 1,
    }
}

/// Every agent for every seed of the suite (finished runs come from their cache), trained
/// side by side where that is faster ([`lanes`]); returned in table order: seeds, then
/// agents, as (agent, seed, run folder).
pub fn train_all(
    root: &Path,
    data: &TrainData<'_>,
    section: &TrainSection,
    seeds: &[u64],
    device: tch::Device,
) -> anyhow::Result<Vec<(&'static str, u64, PathBuf)>> {
    let jobs: Vec<(&AgentDef, u64)> = seeds
        .iter()
        .flat_map(|&seed| AGENTS.iter().map(move |a| (a, seed)))
        .collect();
    let dirs = train_runs(root, data, section, &jobs, device)?;
    Ok(jobs
        .iter()
        .zip(dirs)
        .map(|((a, seed), dir)| (a.name, *seed, dir))
        .collect())
}

/// One run of agent `name`, arranged as `run-suite` arranges its runs (one libtorch thread on a
/// CPU), so its weights are the suite's; returns the run folder.
pub fn train_one(
    root: &Path,
    data: &TrainData<'_>,
    section: &TrainSection,
    agent: Agent,
    seed: u64,
    device: tch::Device,
) -> anyhow::Result<PathBuf> {
    let mut dirs = train_runs(root, data, section, &[(agent.def(), seed)], device)
        .with_context(|| format!("training {agent} seed {seed}"))?;
    Ok(dirs.remove(0))
}

/// Trains `jobs` (agent, seed) side by side in [`lanes`]; returns their run folders in order.
/// After a failure the other lanes finish the run they are in and start no other.
pub fn train_runs(
    root: &Path,
    data: &TrainData<'_>,
    section: &TrainSection,
    jobs: &[(&AgentDef, u64)],
    device: tch::Device,
) -> anyhow::Result<Vec<PathBuf>> {
    let pb = progress::bar("train", jobs.len() as u64 * section.cql.steps);
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let work = |_: usize, _: &mut ()| -> anyhow::Result<Vec<(usize, PathBuf)>> {
        let mut done = Vec::new();
        while !failed.load(Ordering::SeqCst) {
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(&(agent, seed)) = jobs.get(i) else {
                break;
            };
            match train_agent(root, data, agent, section, seed, device, &pb) {
                Ok(dir) => done.push((i, dir)),
                Err(e) => {
                    failed.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
        Ok(done)
    };
    let mut lane_slots = vec![(); lanes(device, jobs.len())];
    let per_lane = if device == tch::Device::Cpu {
        learn::parallel_runs(&mut lane_slots, work)
    } else {
        lane_slots
            .iter_mut()
            .enumerate()
            .map(|(i, l)| work(i, l))
            .collect()
    };
    pb.finish_and_clear();
    let mut dirs: Vec<Option<PathBuf>> = vec![None; jobs.len()];
    for lane in per_lane {
        for (i, dir) in lane? {
            dirs[i] = Some(dir);
        }
    }
    Ok(dirs
        .into_iter()
        .map(|d| d.expect("every job ran"))
        .collect())
}
