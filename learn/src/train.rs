//! A training run: draws batches from the featurizer's store, updates the agent, logs curves,
//! checkpoints, and resumes after a kill with the same result as an uninterrupted run.
//!
//! Resumption is exact because nothing random escapes the checkpoint: update noise is drawn
//! from (seed, step), and the sampler is rebuilt from its seed and fast-forwarded by the
//! number of draws already made.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use features::sampler::{Batch as FeatureBatch, Sampler};
use features::store::Dataset;
use serde::{Deserialize, Serialize};
use tch::{Device, Kind, Tensor};

use crate::config::{CqlConfig, ObsShape};
use crate::cql::{Cql, StepLog};
use crate::error::{LearnError, Result};
use crate::nets::half_width;
use crate::normalize::{batch_from_features, ObsNormalizer};

/// What a run needs besides data: the schedule and where to write.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainSpec {
    /// The agent's hyper-parameters and schedule.
    pub cql: CqlConfig,
    /// Fixes the agent's initial weights and every update's noise.
    pub seed: u64,
    /// Write a curve row every this many updates.
    pub log_every: u64,
    /// Held-out metrics every this many updates (and at the end).
    pub validate_every: u64,
    /// Save a resumable checkpoint every this many updates.
    pub checkpoint_every: u64,
    /// At most this many held-out transitions for the validation metrics.
    pub validation_transitions: usize,
}

/// The error a [`ClosedLoopValidation`] may return; anything `Send + Sync` converts into it.
pub type ValidationError = Box<dyn std::error::Error + Send + Sync>;

/// Closed-loop validation during training: rolls the current actor out in a simulator on
/// held-out scenarios and returns named metrics for the curves. The orchestrator implements
/// it with the evaluation crate, so this crate needs no simulator.
///
/// An implementation must leave the agent unchanged and draw from no generator the
/// training uses, so a run with validation trains exactly the weights of one without.
/// It is `Sync` because runs trained side by side share one validator.
pub trait ClosedLoopValidation: Sync {
    /// The curve columns the values fill, in order; fixed for the run.
    fn columns(&self) -> Vec<String>;
    /// One value per [`columns`](Self::columns) entry for `agent` after `updates` updates.
    fn validate(&self, agent: &Cql, updates: u64)
        -> std::result::Result<Vec<f64>, ValidationError>;
    /// The score a checkpoint is selected by (lower is better) from one validation's values;
    /// `None`: no selection. The run keeps the weights of the first validation with the
    /// lowest score as `best_validation.safetensors`.
    fn selection_score(&self, _values: &[f64]) -> Option<f64> {
        None
    }
}

/// The validation a run's `best_validation.safetensors` comes from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct BestValidation {
    /// Updates done when the weights were validated.
    pub updates: u64,
    /// Its [`ClosedLoopValidation::selection_score`].
    pub score: f64,
}

/// One row of the training curves.
#[derive(Debug, Clone, Copy, Serialize, Default, PartialEq)]
pub struct CurveRow {
    /// The update's losses and statistics.
    #[serde(flatten)]
    pub log: StepLog,
    /// Mean min(Q1, Q2)(s, π(s)) over the held-out transitions (NaN between validations).
    pub val_q: f64,
    /// MSE of π(s) against the expert actions, per dimension divided by the half-width.
    pub val_mse: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// All `steps` updates done; the final weights and figures are written.
    Finished,
    /// Stopped on request after saving a checkpoint; running again resumes.
    Interrupted {
        /// Updates done when it stopped (the checkpoint's step).
        at_step: u64,
    },
}

/// Files of a run directory.
pub struct RunFiles {
    /// The run directory.
    pub dir: PathBuf,
}

impl RunFiles {
    /// `checkpoint.safetensors`: the resumable state (weights, moments, counters, normalisation).
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.safetensors")
    }
    /// `final.safetensors`: the state after the last update; present only once the run finished.
    pub fn final_weights(&self) -> PathBuf {
        self.dir.join("final.safetensors")
    }
    /// `curves.csv`: the training curves.
    pub fn curves(&self) -> PathBuf {
        self.dir.join("curves.csv")
    }
    /// `train.json`: the run's resolved [`TrainSpec`].
    pub fn spec(&self) -> PathBuf {
        self.dir.join("train.json")
    }
    /// The weights of the best closed-loop validation so far (when the validation selects).
    pub fn best_validation_weights(&self) -> PathBuf {
        self.dir.join("best_validation.safetensors")
    }
    /// Which validation [`best_validation_weights`](Self::best_validation_weights) holds.
    pub fn best_validation(&self) -> PathBuf {
        self.dir.join("best_validation.json")
    }

    /// The recorded best validation, if any.
    pub fn read_best_validation(&self) -> Result<Option<BestValidation>> {
        let path = self.best_validation();
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| LearnError::Checkpoint {
                path,
                message: e.to_string(),
            })
    }

    /// Saves `agent` as the best validation (weights first, then the record naming them).
    fn write_best_validation(&self, agent: &Cql, best: BestValidation) -> Result<()> {
        agent.save(&self.best_validation_weights())?;
        let path = self.best_validation();
        let text =
            serde_json::to_string_pretty(&best).map_err(|e| LearnError::Config(e.to_string()))?;
        std::fs::write(&path, text).map_err(io_err(&path))
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> LearnError + '_ {
    move |source| LearnError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Held-out transitions as tensors, for the validation metrics.
struct Validation {
    obs: Option<(crate::batch::Obs, Tensor)>,
}

impl Validation {
    fn new(
        ds: &Dataset,
        scenarios: &[usize],
        limit: usize,
        norm: &ObsNormalizer,
        device: Device,
    ) -> Result<Self> {
        let mut indices = Vec::new();
        for &s in scenarios {
            if let Some(e) = ds.scenarios().get(s) {
                indices.extend(e.transitions.clone());
            }
        }
        if indices.is_empty() || limit == 0 {
            return Ok(Self { obs: None });
        }
        // An even spread over the held-out transitions, fixed for the whole run.
        let n = indices.len().min(limit);
        let picked: Vec<usize> = (0..n).map(|i| indices[i * indices.len() / n]).collect();
        let mut batch = FeatureBatch::new(n);
        batch
            .gather(ds, &picked)
            .map_err(|e| LearnError::Config(format!("validation set: {e}")))?;
        let tensors = batch_from_features(norm, &batch, device)?;
        Ok(Self {
            obs: Some((tensors.obs, tensors.action)),
        })
    }

    fn metrics(&self, agent: &Cql) -> (f64, f64) {
        let Some((obs, expert)) = &self.obs else {
            return (f64::NAN, f64::NAN);
        };
        let action = agent.act(obs);
        let (q1, q2) = agent.q_values(obs, &action);
        let half = half_width(agent.device);
        let mse = ((&action - expert) / &half)
            .square()
            .mean(Kind::Float)
            .double_value(&[]);
        (q1.minimum(&q2).mean(Kind::Float).double_value(&[]), mse)
    }
}

/// Reads the curve rows of an earlier attempt that lie before `step` (a killed run may have
/// logged past its last checkpoint; those rows are recomputed).
fn curve_lines_before(path: &Path, step: u64) -> Result<Vec<String>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    Ok(text
        .lines()
        .skip(1)
        .filter(|l| {
            l.split(',')
                .next()
                .and_then(|s| s.parse::<u64>().ok())
                .is_some_and(|s| s < step)
        })
        .map(str::to_string)
        .collect())
}

/// The columns every curves.csv starts with; closed-loop validation columns follow.
const CURVE_HEADER: &str = "step,critic_loss,td_loss,cql_loss,actor_loss,q_data,q_policy,bc_lambda,bc_mse,critic_grad_norm,actor_grad_norm,val_q,val_mse";

/// A curve cell: the value in scientific notation, empty when not finite.
fn curve_cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6e}")
    } else {
        String::new()
    }
}

/// One curves.csv line: the row, then `closed_loop` (one cell per closed-loop column; all
/// empty on rows without closed-loop validation).
fn curve_line(r: &CurveRow, closed_loop: &[f64]) -> String {
    let l = &r.log;
    let f = curve_cell;
    let mut line = format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{}",
        l.step,
        f(l.critic_loss),
        f(l.td_loss),
        f(l.cql_loss),
        f(l.actor_loss),
        f(l.q_data),
        f(l.q_policy),
        f(l.bc_lambda),
        f(l.bc_mse),
        f(l.critic_grad_norm),
        f(l.actor_grad_norm),
        f(r.val_q),
        f(r.val_mse)
    );
    for &v in closed_loop {
        line.push(',');
        line.push_str(&f(v));
    }
    line
}

/// The header of curves.csv with the closed-loop columns `extra` after the fixed ones.
fn curve_header(extra: &[String]) -> String {
    std::iter::once(CURVE_HEADER.to_string())
        .chain(extra.iter().cloned())
        .collect::<Vec<_>>()
        .join(",")
}

fn write_curves(path: &Path, header: &str, lines: &[String]) -> Result<()> {
    let tmp = path.with_extension("csv.tmp");
    let mut f = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
    writeln!(f, "{header}").map_err(io_err(&tmp))?;
    for l in lines {
        writeln!(f, "{l}").map_err(io_err(&tmp))?;
    }
    f.sync_all().map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Everything a run reads.
pub struct TrainInputs<'a> {
    /// The featurizer's transition store; its statistics become the agent's normalisation.
    pub dataset: &'a Dataset,
    /// Held-out scenario indices for the validation metrics.
    pub validation_scenarios: &'a [usize],
    /// Builds the run's sampler from scratch (called again on resume, then fast-forwarded).
    pub make_sampler: &'a dyn Fn() -> Result<Box<dyn Sampler>>,
    /// Where the agent trains.
    pub device: Device,
    /// Called after every update with the number of updates done.
    pub progress: &'a dyn Fn(u64),
    /// Set to stop after the current update; the run saves a checkpoint and returns `Interrupted`.
    pub stop: &'a AtomicBool,
    /// Closed-loop validation, run with the held-out metrics (every `validate_every`
    /// updates and at the end); `None`: the curves have no closed-loop columns.
    pub closed_loop: Option<&'a dyn ClosedLoopValidation>,
}

/// Trains (or resumes) the run in `dir`. A checkpoint left by an earlier attempt with the same
/// spec is resumed; one with a different spec is an error, never silently overwritten.
pub fn train(dir: &Path, spec: &TrainSpec, inputs: &TrainInputs<'_>) -> Result<Outcome> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let files = RunFiles {
        dir: dir.to_path_buf(),
    };
    let spec_json =
        serde_json::to_string_pretty(spec).map_err(|e| LearnError::Config(e.to_string()))?;
    let spec_path = files.spec();
    if spec_path.exists() {
        let old = std::fs::read_to_string(&spec_path).map_err(io_err(&spec_path))?;
        if old != spec_json {
            return Err(LearnError::Checkpoint {
                path: spec_path,
                message: "this run directory holds a run with another spec; use a new directory"
                    .into(),
            });
        }
    } else {
        std::fs::write(&spec_path, &spec_json).map_err(io_err(&spec_path))?;
    }

    let ds = inputs.dataset;
    let device = inputs.device;
    let mut agent = Cql::new(spec.cql.clone(), ObsShape::default(), spec.seed, device)?;
    agent.normalizer = ObsNormalizer::from_stats(&ds.normalization(), device)?;
    if files.checkpoint().exists() {
        agent.load(&files.checkpoint())?;
    }
    let start = agent.step;
    let batch_size = spec.cql.batch_size;
    let mut sampler = (inputs.make_sampler)()?;
    for _ in 0..start * batch_size as u64 {
        sampler.next_index();
    }
    let mut lines = curve_lines_before(&files.curves(), start)?;
    let closed_loop_columns = inputs.closed_loop.map_or_else(Vec::new, |v| v.columns());
    let header = curve_header(&closed_loop_columns);
    let no_closed_loop = vec![f64::NAN; closed_loop_columns.len()];
    let validation = Validation::new(
        ds,
        inputs.validation_scenarios,
        spec.validation_transitions,
        &agent.normalizer,
        device,
    )?;
    // A resumed run recomputes the validations after its checkpoint with the same values, and
    // only a strictly lower score replaces the record, so the selection equals an
    // uninterrupted run's.
    let mut best = files.read_best_validation()?;
    let mut host = FeatureBatch::new(batch_size);
    let sample_err =
        |e: features::FeaturesError| LearnError::Config(format!("sampling a batch: {e}"));

    for step in start..spec.cql.steps {
        // The curves are written before the checkpoint: a kill between the two leaves curve
        // rows past the checkpoint, which a resume drops and recomputes, never a gap.
        if inputs.stop.load(Ordering::SeqCst) {
            write_curves(&files.curves(), &header, &lines)?;
            agent.save(&files.checkpoint())?;
            return Ok(Outcome::Interrupted { at_step: step });
        }
        sampler.sample(ds, &mut host).map_err(sample_err)?;
        let batch = batch_from_features(&agent.normalizer, &host, device)?;
        let log = agent.update(&batch)?;
        let last = step + 1 == spec.cql.steps;
        if step % spec.log_every == 0 || last {
            let validate = step % spec.validate_every == 0 || last;
            let (val_q, val_mse) = if validate {
                validation.metrics(&agent)
            } else {
                (f64::NAN, f64::NAN)
            };
            let closed_loop = match inputs.closed_loop {
                Some(v) if validate => {
                    let values = closed_loop_values(v, &agent, step + 1, &closed_loop_columns)?;
                    if let Some(score) = v.selection_score(&values) {
                        if best.is_none_or(|b| score < b.score) {
                            let b = BestValidation {
                                updates: step + 1,
                                score,
                            };
                            files.write_best_validation(&agent, b)?;
                            best = Some(b);
                        }
                    }
                    values
                }
                _ => no_closed_loop.clone(),
            };
            lines.push(curve_line(
                &CurveRow {
                    log,
                    val_q,
                    val_mse,
                },
                &closed_loop,
            ));
        }
        if (step + 1) % spec.checkpoint_every == 0 && !last {
            write_curves(&files.curves(), &header, &lines)?;
            agent.save(&files.checkpoint())?;
        }
        (inputs.progress)(step + 1);
    }
    // The final weights last: their presence marks the run finished (curves, figures and
    // checkpoint all written).
    write_curves(&files.curves(), &header, &lines)?;
    plot_curves(&files)?;
    agent.save(&files.checkpoint())?;
    agent.save(&files.final_weights())?;
    Ok(Outcome::Finished)
}

/// The closed-loop values of `agent` after `updates` updates, checked to fill `columns`.
fn closed_loop_values(
    validation: &dyn ClosedLoopValidation,
    agent: &Cql,
    updates: u64,
    columns: &[String],
) -> Result<Vec<f64>> {
    let values = validation
        .validate(agent, updates)
        .map_err(|source| LearnError::ClosedLoop { updates, source })?;
    if values.len() != columns.len() {
        return Err(LearnError::ClosedLoop {
            updates,
            source: format!(
                "{} values for the {} columns {}",
                values.len(),
                columns.len(),
                columns.join(",")
            )
            .into(),
        });
    }
    Ok(values)
}

/// The (step, value) points of column `name` of a curves.csv text (read by its own header),
/// over the rows where the cell holds a number; empty when the file has no such column.
pub fn curve_column(text: &str, name: &str) -> Vec<(f64, f64)> {
    let mut rows = text.lines();
    let Some(c) = rows
        .next()
        .and_then(|h| h.split(',').position(|h| h == name))
    else {
        return Vec::new();
    };
    rows.filter_map(|l| {
        let cells: Vec<&str> = l.split(',').collect();
        Some((cells.first()?.parse().ok()?, cells.get(c)?.parse().ok()?))
    })
    .collect()
}

/// Which weights of a finished run to load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Checkpoint {
    /// The weights after the last update (the method as specified).
    #[default]
    Final,
    /// The weights of the best closed-loop validation during training.
    BestValidation,
}

impl Checkpoint {
    /// Its config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Checkpoint::Final => "final",
            Checkpoint::BestValidation => "best_validation",
        }
    }
    /// What the weights are, in words.
    pub fn describe(self) -> &'static str {
        match self {
            Checkpoint::Final => "last-update",
            Checkpoint::BestValidation => "best closed-loop validation",
        }
    }
}

/// Loads a trained agent for inference from the final weights written by `train`.
pub fn load_agent(dir: &Path, device: Device) -> Result<Cql> {
    load_checkpoint(dir, Checkpoint::Final, device)
}

/// Loads the `which` weights of a run written by `train`.
pub fn load_checkpoint(dir: &Path, which: Checkpoint, device: Device) -> Result<Cql> {
    let files = RunFiles {
        dir: dir.to_path_buf(),
    };
    let spec_path = files.spec();
    let text = std::fs::read_to_string(&spec_path).map_err(io_err(&spec_path))?;
    let spec: TrainSpec = serde_json::from_str(&text).map_err(|e| LearnError::Checkpoint {
        path: spec_path,
        message: e.to_string(),
    })?;
    let mut agent = Cql::new(spec.cql, ObsShape::default(), spec.seed, device)?;
    let weights = match which {
        Checkpoint::Final => files.final_weights(),
        Checkpoint::BestValidation => files.best_validation_weights(),
    };
    if !weights.exists() && which == Checkpoint::BestValidation {
        return Err(LearnError::Checkpoint {
            path: weights,
            message:
                "no best-validation weights: the run was trained without closed-loop validation"
                    .into(),
        });
    }
    agent.load(&weights)?;
    Ok(agent)
}

/// Draws the curves as PNGs beside the CSV.
pub fn plot_curves(files: &RunFiles) -> Result<()> {
    let path = files.curves();
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let column = |name: &str| curve_column(&text, name);
    let figure = |file: &str, title: &str, y: &str, names: &[&str]| -> Result<()> {
        let series: Vec<plot::Series> = names
            .iter()
            .map(|n| plot::Series {
                name: n.to_string(),
                points: column(n),
            })
            .collect();
        plot::lines(&files.dir.join(file), title, "update", y, &series).map_err(|e| {
            LearnError::Checkpoint {
                path: files.dir.join(file),
                message: e.to_string(),
            }
        })
    };
    figure(
        "curves_loss.png",
        "Losses",
        "loss",
        &["critic_loss", "td_loss", "cql_loss", "actor_loss"],
    )?;
    figure(
        "curves_q.png",
        "Q values",
        "Q",
        &["q_data", "q_policy", "val_q"],
    )?;
    figure(
        "curves_bc.png",
        "Behaviour cloning",
        "value",
        &["bc_lambda", "bc_mse", "val_mse"],
    )?;
    Ok(())
}
