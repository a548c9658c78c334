//! Corpus generation: per-scenario seeded attempts (stage → simulate → record → check,
//! regenerate on rejection), parallel over scenarios with rayon yet byte-identical for a
//! seed, written as Scenario TFRecord shards plus `events.csv` and `summary.json`.

use crate::checks::{check, sdc_actions};
use crate::config::{Event, Family, SynthConfig};
use crate::error::{Result, SynthError};
use crate::record::{record, Recorded};
use crate::scene::stage;
use crate::stats::{ActionSample, ActionStats, SynthSummary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use womd::{Scenario, TfRecordWriter};

/// Earliest and latest log step at which an event may fire (after the current step 10, with
/// time left to react before the end).
pub const EVENT_STEP_RANGE: std::ops::RangeInclusive<i64> = 12..=80;

/// Progress of a running `generate`, passed to the callback after every scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Scenarios finished.
    pub done: usize,
    /// Scenarios to make.
    pub total: usize,
}

/// One generated scenario and its labels.
#[derive(Debug, Clone)]
pub struct GeneratedScenario {
    /// The recorded log.
    pub scenario: Scenario,
    /// Its map family.
    pub family: Family,
    /// Its event ([`Event::None`] for a mundane scenario).
    pub event: Event,
    /// Log step at which the event fired (None for mundane scenarios).
    pub event_step: Option<i64>,
    /// Scenario object index of the event agent.
    pub event_object: Option<usize>,
    /// Attempts used (1 = accepted at once).
    pub attempts: usize,
    /// Reasons of the rejected attempts.
    pub rejections: Vec<String>,
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed of scenario `index`'s attempt `attempt` (`u64::MAX` draws its event and family).
pub fn scenario_seed(seed: u64, index: usize, attempt: u64) -> u64 {
    splitmix64(
        splitmix64(seed)
            ^ splitmix64(index as u64).rotate_left(17)
            ^ attempt.wrapping_mul(0xC2B2_AE3D_27D4_EB4F),
    )
}

/// A WOMD-style 16-hex-digit scenario id, unique per (seed, index).
pub fn scenario_id(seed: u64, index: usize) -> String {
    format!("{:016x}", splitmix64(splitmix64(index as u64) ^ seed))
}

fn draw_event_and_family(cfg: &SynthConfig, index: usize) -> Result<(Event, Family)> {
    let mut rng = ChaCha8Rng::seed_from_u64(scenario_seed(cfg.seed, index, u64::MAX));
    let u: f64 = rng.gen();
    let mut acc = 0.0;
    let mut event = Event::None;
    for e in Event::ALL {
        acc += cfg.events.probability(e);
        if u < acc {
            event = e;
            break;
        }
    }
    let fams = event.families();
    let total: f64 = fams.iter().map(|f| cfg.families.weight(*f)).sum();
    if total <= 0.0 {
        return Err(SynthError::NoFamilyForEvent {
            event: event.name(),
        });
    }
    let mut v = rng.gen::<f64>() * total;
    let mut family = fams[0];
    for f in fams {
        let w = cfg.families.weight(*f);
        if w > 0.0 {
            family = *f;
            if v < w {
                break;
            }
            v -= w;
        }
    }
    Ok((event, family))
}

/// Generates scenario `index` of the corpus `cfg` describes (independent of every other index).
pub fn generate_scenario(cfg: &SynthConfig, index: usize) -> Result<GeneratedScenario> {
    let (event, family) = draw_event_and_family(cfg, index)?;
    let mut rejections = Vec::new();
    for attempt in 0..cfg.max_attempts {
        match try_attempt(cfg, index, family, event, attempt) {
            Attempt::Rejected(r) => rejections.push(r.label),
            Attempt::Accepted(rec) => {
                return Ok(GeneratedScenario {
                    scenario: rec.scenario,
                    family,
                    event,
                    event_step: rec.event_step,
                    event_object: rec.event_object,
                    attempts: attempt + 1,
                    rejections,
                })
            }
        }
    }
    Err(SynthError::Exhausted {
        scenario_index: index,
        family: family.name(),
        event: event.name(),
        attempts: cfg.max_attempts,
        last_reason: rejections.last().cloned().unwrap_or_default(),
    })
}

/// One rejected attempt at a scenario, described for a person.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// The attempt (0 = the first).
    pub attempt: usize,
    /// The reason label counted in the summary.
    pub label: String,
    /// What went wrong where: the step and the objects involved (empty when staging
    /// failed, which the label says in full).
    pub detail: String,
}

/// The rejected attempts of scenario `index`, in order, up to the accepted one (or all
/// `cfg.max_attempts`), each with the objects involved.
pub fn rejections(cfg: &SynthConfig, index: usize) -> Result<Vec<Rejection>> {
    let (event, family) = draw_event_and_family(cfg, index)?;
    let mut out = Vec::new();
    for attempt in 0..cfg.max_attempts {
        match try_attempt(cfg, index, family, event, attempt) {
            Attempt::Rejected(r) => out.push(r),
            Attempt::Accepted(_) => break,
        }
    }
    Ok(out)
}

enum Attempt {
    Accepted(Box<Recorded>),
    Rejected(Rejection),
}

fn try_attempt(
    cfg: &SynthConfig,
    index: usize,
    family: Family,
    event: Event,
    attempt: usize,
) -> Attempt {
    let rejected = |label: String, detail: String| {
        Attempt::Rejected(Rejection {
            attempt,
            label,
            detail,
        })
    };
    let mut rng = ChaCha8Rng::seed_from_u64(scenario_seed(cfg.seed, index, attempt as u64));
    let staged = match stage(family, event, &cfg.sdc, &cfg.background, &mut rng) {
        Ok(s) => s,
        Err(reason) => return rejected(format!("staging: {reason}"), String::new()),
    };
    let rec = record(staged, scenario_id(cfg.seed, index), &mut rng);
    if event != Event::None
        && !rec
            .event_step
            .is_some_and(|s| EVENT_STEP_RANGE.contains(&s))
    {
        let detail = format!(
            "event step {:?}, allowed {EVENT_STEP_RANGE:?}",
            rec.event_step
        );
        return rejected("event_not_triggered".into(), detail);
    }
    if let Some(v) = check(&rec.scenario, &rec.checked, event == Event::None) {
        let label = v.label(rec.scenario.sdc_index).to_string();
        return rejected(label, v.describe(&rec.scenario));
    }
    Attempt::Accepted(Box::new(rec))
}

/// Shard file name, `synth.tfrecord-00000-of-00004` style.
pub fn shard_name(k: usize, n: usize) -> String {
    format!("synth.tfrecord-{k:05}-of-{n:05}")
}

/// Per-scenario result kept after encoding (the scenario itself is dropped): what the corpus
/// files and the summary need, in a form a part file can carry between machines.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Encoded {
    pub index: usize,
    #[serde(skip)]
    pub bytes: Vec<u8>,
    pub id: String,
    pub family: Family,
    pub event: Event,
    pub event_step: Option<i64>,
    pub attempts: usize,
    pub rejections: Vec<String>,
    pub actions: Vec<ActionSample>,
}

pub(crate) fn encode(cfg: &SynthConfig, index: usize) -> Result<Encoded> {
    let g = generate_scenario(cfg, index)?;
    let bytes = womd::encode_scenario(&g.scenario).map_err(|e| SynthError::Write {
        path: PathBuf::new(),
        scenario_id: g.scenario.id.clone(),
        reason: e.to_string(),
    })?;
    let is_event = g.event != Event::None;
    let actions = sdc_actions(&g.scenario)
        .into_iter()
        .flatten()
        .map(|a| {
            let c = a.clipped();
            ActionSample {
                accel: c.accel,
                curvature: c.curvature,
                unclipped_out_of_box: c != a,
                event_scenario: is_event,
            }
        })
        .collect();
    Ok(Encoded {
        index,
        bytes,
        id: g.scenario.id,
        family: g.family,
        event: g.event,
        event_step: g.event_step,
        attempts: g.attempts,
        rejections: g.rejections,
        actions,
    })
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SynthError + '_ {
    move |source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the corpus to `out_dir`: shards, `events.csv` (scenario_id, map_family, event,
/// event_step) and `summary.json`. `progress` is called (from worker threads) after each scenario.
pub fn generate<F>(cfg: &SynthConfig, out_dir: &Path, progress: F) -> Result<SynthSummary>
where
    F: Fn(Progress) + Sync,
{
    cfg.validate()?;
    let done = AtomicUsize::new(0);
    let mut corpus = CorpusWriter::new(cfg, out_dir)?;
    for k in 0..cfg.num_shards() {
        let lo = k * cfg.shard_size;
        let hi = ((k + 1) * cfg.shard_size).min(cfg.scenarios);
        let batch: Vec<Result<Encoded>> = (lo..hi)
            .into_par_iter()
            .map(|i| {
                let r = encode(cfg, i);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(Progress {
                    done: d,
                    total: cfg.scenarios,
                });
                r
            })
            .collect();
        for item in batch {
            corpus.push(item?)?;
        }
    }
    corpus.finish()
}

/// Writes encoded scenarios, pushed in index order, as the corpus files, and gathers the summary.
pub(crate) struct CorpusWriter<'a> {
    cfg: &'a SynthConfig,
    out_dir: &'a Path,
    next_index: usize,
    writer: Option<(PathBuf, TfRecordWriter<std::io::BufWriter<std::fs::File>>)>,
    shards: Vec<PathBuf>,
    families: BTreeMap<String, usize>,
    events: BTreeMap<String, usize>,
    rejections: BTreeMap<String, usize>,
    attempts: usize,
    samples: Vec<ActionSample>,
    csv: String,
}

pub(crate) fn write_err(path: &Path, id: &str) -> impl FnOnce(womd::WomdError) -> SynthError {
    let (path, id) = (path.to_path_buf(), id.to_string());
    move |e| SynthError::Write {
        path,
        scenario_id: id,
        reason: e.to_string(),
    }
}

impl<'a> CorpusWriter<'a> {
    pub fn new(cfg: &'a SynthConfig, out_dir: &'a Path) -> Result<Self> {
        std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
        Ok(Self {
            cfg,
            out_dir,
            next_index: 0,
            writer: None,
            shards: Vec::new(),
            families: BTreeMap::new(),
            events: BTreeMap::new(),
            rejections: BTreeMap::new(),
            attempts: 0,
            samples: Vec::new(),
            csv: String::from("scenario_id,map_family,event,event_step\n"),
        })
    }

    fn close_shard(&mut self) -> Result<()> {
        if let Some((path, w)) = self.writer.take() {
            w.finish().map_err(write_err(&path, ""))?;
            self.shards.push(path);
        }
        Ok(())
    }

    /// Appends scenario `e.index`, which must be the next index of the corpus.
    pub fn push(&mut self, e: Encoded) -> Result<()> {
        if e.index != self.next_index {
            return Err(SynthError::Config {
                field: "scenarios",
                reason: format!(
                    "scenario {} ({}) arrived where scenario {} was due",
                    e.index, e.id, self.next_index
                ),
            });
        }
        if e.index.is_multiple_of(self.cfg.shard_size) {
            self.close_shard()?;
            let k = e.index / self.cfg.shard_size;
            let path = self.out_dir.join(shard_name(k, self.cfg.num_shards()));
            let w = TfRecordWriter::create(&path).map_err(write_err(&path, ""))?;
            self.writer = Some((path, w));
        }
        if let Some((path, w)) = self.writer.as_mut() {
            w.write_record(&e.bytes).map_err(write_err(path, &e.id))?;
        }
        *self.families.entry(e.family.name().into()).or_default() += 1;
        *self.events.entry(e.event.name().into()).or_default() += 1;
        self.attempts += e.attempts;
        for r in &e.rejections {
            let key = r.split(':').next().unwrap_or(r).to_string();
            *self.rejections.entry(key).or_default() += 1;
        }
        self.csv.push_str(&format!(
            "{},{},{},{}\n",
            e.id,
            e.family.name(),
            e.event.name(),
            e.event_step.map_or(String::new(), |s| s.to_string())
        ));
        self.samples.extend(e.actions);
        self.next_index += 1;
        Ok(())
    }

    /// Closes the last shard and writes `events.csv` and `summary.json`.
    pub fn finish(mut self) -> Result<SynthSummary> {
        if self.next_index != self.cfg.scenarios {
            return Err(SynthError::Config {
                field: "scenarios",
                reason: format!(
                    "{} of {} scenarios were written",
                    self.next_index, self.cfg.scenarios
                ),
            });
        }
        self.close_shard()?;
        let csv_path = self.out_dir.join("events.csv");
        std::fs::File::create(&csv_path)
            .and_then(|mut f| f.write_all(self.csv.as_bytes()))
            .map_err(io_err(&csv_path))?;
        let summary = SynthSummary {
            scenarios: self.cfg.scenarios,
            seed: self.cfg.seed,
            shards: self.shards,
            events_csv: csv_path,
            families: self.families,
            events: self.events,
            attempts: self.attempts,
            rejections: self.rejections,
            actions: ActionStats::from_samples(&self.samples),
        };
        let summary_path = self.out_dir.join("summary.json");
        let json = serde_json::to_string_pretty(&summary).map_err(|e| SynthError::Summary {
            path: summary_path.clone(),
            reason: e.to_string(),
        })?;
        std::fs::write(&summary_path, json).map_err(io_err(&summary_path))?;
        Ok(summary)
    }
}
