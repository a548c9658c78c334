//! Data in: the synthetic corpus (when no data is given), the scenario index and the split.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use womd::{read_scenarios, ReadOptions, Scenario};

use super::{is_done, json, mark_done, stable_hash, stage_dir};
use crate::config::SplitConfig;
use crate::progress;

/// The synth stage's key and folder `<root>/synth-<key>`.
pub fn synth_dir(root: &Path, cfg: &synth::SynthConfig) -> anyhow::Result<(String, PathBuf)> {
    let key = stable_hash(&["synth", &json(cfg)?]);
    let dir = stage_dir(root, "synth", &key);
    Ok((key, dir))
}

/// Generates the synthetic corpus into `<root>/synth-<key>` (skipped when already there).
pub fn synth_stage(root: &Path, cfg: &synth::SynthConfig) -> anyhow::Result<PathBuf> {
    let (key, dir) = synth_dir(root, cfg)?;
    if is_done(&dir, &key) {
        return Ok(dir);
    }
    let summary = generate(cfg, &dir)?;
    println!("{}", synth::report(&summary));
    mark_done(&dir, &key, cfg)?;
    Ok(dir)
}

/// A generator config: the YAML at `path` (the defaults without one) for `scenarios`
/// scenarios from `seed`.
pub fn synth_config(
    path: Option<&Path>,
    scenarios: usize,
    seed: u64,
) -> anyhow::Result<synth::SynthConfig> {
    let mut cfg = match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            synth::SynthConfig::from_yaml_str(&text, path)?
        }
        None => synth::SynthConfig::default(),
    };
    cfg.scenarios = scenarios;
    cfg.seed = seed;
    cfg.validate()?;
    Ok(cfg)
}

/// Runs the generator with a progress bar.
pub fn generate(cfg: &synth::SynthConfig, dir: &Path) -> anyhow::Result<synth::SynthSummary> {
    let pb = progress::bar("synth", cfg.scenarios as u64);
    let summary = synth::generate(cfg, dir, |p| pb.set_position(p.done as u64))
        .with_context(|| format!("generating the synthetic corpus in {}", dir.display()))?;
    pb.finish();
    write_corpus_report(&summary, dir)?;
    Ok(summary)
}

/// The figures and report beside a generated corpus.
pub fn write_corpus_report(summary: &synth::SynthSummary, dir: &Path) -> anyhow::Result<()> {
    write_action_histograms(summary, dir)?;
    std::fs::write(dir.join("report.txt"), synth::report(summary))?;
    Ok(())
}

/// PNG histograms (log counts) of the expert SDC actions, on the rarity score's bin edges.
fn write_action_histograms(summary: &synth::SynthSummary, dir: &Path) -> anyhow::Result<()> {
    let stats = &summary.actions;
    for (hist, file, label) in [
        (
            &stats.accel_histogram,
            "expert_accel_hist.png",
            "acceleration (m/s²)",
        ),
        (
            &stats.curvature_histogram,
            "expert_curvature_hist.png",
            "curvature (1/m)",
        ),
    ] {
        let bins: Vec<plot::Bin> = hist
            .edges
            .windows(2)
            .zip(&hist.counts)
            .map(|(e, &c)| plot::Bin {
                lo: e[0],
                hi: e[1],
                count: c as f64,
            })
            .collect();
        let title = format!("Expert SDC {label}, {} transitions", stats.transitions);
        plot::histogram(&dir.join(file), &title, label, &bins, true)?;
    }
    Ok(())
}

/// The shard files of a synth folder (its `*.tfrecord-*` files).
pub fn synth_shards(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let pattern = format!("{}/synth.tfrecord-*", dir.display());
    Ok(womd::expand_paths(&[pattern])?)
}

/// An input record the reader passed over (`--skip-corrupt`): the file, and the located
/// error (file, record, byte offset, reason). A file whose framing is lost (a bad length or
/// a truncation) is read no further: its one entry stands for the rest of the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedRecord {
    pub file: PathBuf,
    pub error: String,
    /// Reading of the file stopped at this record.
    pub ends_file: bool,
}

/// Skip-corrupt reading, or the strict default.
fn read_options(skip_corrupt: bool) -> ReadOptions {
    if skip_corrupt {
        ReadOptions::skip_corrupt()
    } else {
        ReadOptions::default()
    }
}

/// Scenario ids in the input files, and the split.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Index {
    pub files: Vec<PathBuf>,
    /// Sorted scenario ids.
    pub ids: Vec<String>,
    pub train: BTreeSet<String>,
    pub validation: BTreeSet<String>,
    pub eval: BTreeSet<String>,
    /// The files the evaluation scenarios are read from, when not `files` (a separate
    /// evaluation corpus).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub eval_files: Vec<PathBuf>,
    /// Corrupt records skipped while listing the ids (`--skip-corrupt` only; empty on a
    /// clean corpus, so the index key of a clean corpus is the same in both modes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<SkippedRecord>,
}

impl Index {
    /// Lists the ids of every scenario in `files` (duplicates are an error) and splits them.
    /// With `skip_corrupt` a corrupt or truncated record is passed over with a located
    /// warning and listed in [`Index::skipped`]; without it the first one is an error.
    pub fn build(
        files: &[PathBuf],
        split: &SplitConfig,
        seed: u64,
        skip_corrupt: bool,
    ) -> anyhow::Result<Self> {
        let (ids, skipped) = scenario_ids(files, read_options(skip_corrupt))?;
        let mut index = Self::from_ids(files, ids.into_keys().collect(), split, seed)?;
        index.skipped = skipped;
        Ok(index)
    }

    /// How every later stage reads the index's files: past the records the index skipped,
    /// strictly when it skipped none.
    pub fn read_options(&self) -> ReadOptions {
        read_options(!self.skipped.is_empty())
    }

    /// The split of sorted, distinct `ids`: round(eval_fraction · n) evaluation ids (at least
    /// one, at most `max_eval`) drawn with `seed`, then round(validation_fraction · n)
    /// validation ids of the rest drawn with `seed + 1` (at least one id is left to train
    /// on), and the rest for training.
    pub fn from_ids(
        files: &[PathBuf],
        ids: Vec<String>,
        split: &SplitConfig,
        seed: u64,
    ) -> anyhow::Result<Self> {
        if ids.len() < 3 {
            bail!(
                "{} scenarios are too few to split into train, validation and evaluation",
                ids.len()
            );
        }
        let n = ids.len() as f64;
        let n_eval = ((split.eval_fraction * n).round() as usize).clamp(1, split.max_eval.max(1));
        let eval: BTreeSet<String> = eval::sample_ids(&ids, n_eval, seed).into_iter().collect();
        let rest: Vec<String> = ids.iter().filter(|i| !eval.contains(*i)).cloned().collect();
        let n_val = ((split.validation_fraction * n).round() as usize).min(rest.len() - 1);
        let validation: BTreeSet<String> = eval::sample_ids(&rest, n_val, seed.wrapping_add(1))
            .into_iter()
            .collect();
        let train = rest
            .into_iter()
            .filter(|i| !validation.contains(i))
            .collect();
        Ok(Self {
            files: files.to_vec(),
            ids,
            train,
            validation,
            eval,
            eval_files: Vec::new(),
            skipped: Vec::new(),
        })
    }

    /// Evaluates on a separate corpus instead: the split's evaluation scenarios go back to
    /// training, and the evaluation set becomes every scenario of `files` (ids `ids`).
    pub fn use_eval_corpus(
        &mut self,
        files: Vec<PathBuf>,
        ids: BTreeSet<String>,
    ) -> anyhow::Result<()> {
        if let Some(dup) = ids.iter().find(|id| {
            self.train.contains(*id) || self.validation.contains(*id) || self.eval.contains(*id)
        }) {
            bail!("evaluation corpus scenario {dup} is also in the training corpus");
        }
        let moved = std::mem::take(&mut self.eval);
        self.train.extend(moved);
        self.eval = ids;
        self.eval_files = files;
        Ok(())
    }

    /// The files the evaluation scenarios live in.
    pub fn eval_files(&self) -> &[PathBuf] {
        if self.eval_files.is_empty() {
            &self.files
        } else {
            &self.eval_files
        }
    }

    pub fn key(&self) -> anyhow::Result<String> {
        Ok(stable_hash(&["index", &json(self)?]))
    }
}

/// The scenario ids of `files`, sorted, each with the record it is in; an id found twice is an
/// error naming both records. Ids are read without decoding the scenarios. In skip-corrupt
/// mode the records passed over come back too, each also printed as a warning.
pub fn scenario_ids(
    files: &[PathBuf],
    opts: ReadOptions,
) -> anyhow::Result<(BTreeMap<String, String>, Vec<SkippedRecord>)> {
    let mut seen = BTreeMap::new();
    let pb = progress::bar("ids", files.len() as u64);
    let mut reader = read_scenarios(files, opts).ids();
    for item in reader.by_ref() {
        let (loc, id) = item
            .context("reading the input scenarios' ids (--skip-corrupt passes over bad records)")?;
        pb.set_message(id.clone());
        if let Some(first) = seen.insert(id.clone(), loc.to_string()) {
            bail!("scenario id {id} appears twice: {first} and {loc}");
        }
    }
    pb.finish_and_clear();
    let mut skipped = Vec::new();
    for report in reader.into_reports() {
        let last = report.errors.len().saturating_sub(1);
        for (i, e) in report.errors.iter().enumerate() {
            let ends_file = report.stopped_early && i == last;
            eprintln!(
                "warning: skipped a corrupt record{}: {e}",
                if ends_file {
                    " (the rest of the file is unreadable)"
                } else {
                    ""
                }
            );
            skipped.push(SkippedRecord {
                file: report.path.clone(),
                error: e.to_string(),
                ends_file,
            });
        }
    }
    Ok((seen, skipped))
}

/// `count` scenarios of `files` (all when `None`), drawn by a seeded sample of their sorted
/// ids ([`eval::sample_ids`]), decoded and in id order.
pub fn sample_scenarios(
    files: &[PathBuf],
    count: Option<usize>,
    seed: u64,
) -> anyhow::Result<Vec<Scenario>> {
    let opts = ReadOptions::default();
    let all: Vec<String> = scenario_ids(files, opts)?.0.into_keys().collect();
    let chosen = eval::sample_ids(&all, count.unwrap_or(all.len()), seed);
    load_scenarios(files, &chosen.into_iter().collect(), opts)
}

/// The scenarios `ids` of `files`, one at a time in file order (records of other
/// scenarios are passed over by id, before they are decoded), so a caller that scores them
/// one by one holds one chunk, not the corpus; finish with [`ScenarioStream::check_complete`].
pub struct ScenarioStream {
    reader: womd::ScenarioReader,
    asked: usize,
    found: usize,
}

impl ScenarioStream {
    /// Streams the scenarios `ids` of `files`.
    pub fn new(files: &[PathBuf], ids: &BTreeSet<String>, opts: ReadOptions) -> Self {
        let wanted = ids.clone();
        let keep = move |id: &str| wanted.contains(id);
        Self {
            reader: read_scenarios(files, opts).with_id_filter(std::sync::Arc::new(keep)),
            asked: ids.len(),
            found: 0,
        }
    }

    /// An error unless every asked-for scenario was read.
    pub fn check_complete(&self) -> anyhow::Result<()> {
        if self.found != self.asked {
            bail!(
                "found {} of the {} scenarios asked for",
                self.found,
                self.asked
            );
        }
        Ok(())
    }
}

impl Iterator for ScenarioStream {
    type Item = Result<Scenario, womd::WomdError>;

    /// The reader's id filter yields only asked-for scenarios.
    fn next(&mut self) -> Option<Self::Item> {
        let item = self.reader.next()?.map(|(_, s)| s);
        self.found += usize::from(item.is_ok());
        Some(item)
    }
}

/// The scenarios `ids` of `files`, sorted by id; an error unless all are found.
pub fn load_scenarios(
    files: &[PathBuf],
    ids: &BTreeSet<String>,
    opts: ReadOptions,
) -> anyhow::Result<Vec<Scenario>> {
    let mut stream = ScenarioStream::new(files, ids, opts);
    let mut out = Vec::with_capacity(ids.len());
    for s in stream.by_ref() {
        out.push(s.context("reading scenarios")?);
    }
    stream.check_complete()?;
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("{i:06x}")).collect()
    }

    fn split(eval_fraction: f64, max_eval: usize, validation_fraction: f64) -> SplitConfig {
        SplitConfig {
            eval_fraction,
            max_eval,
            validation_fraction,
        }
    }

    #[test]
    fn the_split_is_disjoint_complete_sized_and_seeded() {
        let all = ids(1000);
        let cfg = split(0.1, 200, 0.05);
        let a = Index::from_ids(&[], all.clone(), &cfg, 7).unwrap();
        assert_eq!(
            (a.eval.len(), a.validation.len(), a.train.len()),
            (100, 50, 850)
        );
        assert!(a.eval.is_disjoint(&a.train) && a.eval.is_disjoint(&a.validation));
        assert!(a.validation.is_disjoint(&a.train));
        let mut union: Vec<&String> = a.train.iter().chain(&a.eval).chain(&a.validation).collect();
        union.sort();
        assert_eq!(union, all.iter().collect::<Vec<_>>());
        // The same seed gives the same split; another seed another one.
        let b = Index::from_ids(&[], all.clone(), &cfg, 7).unwrap();
        assert_eq!((&a.eval, &a.validation), (&b.eval, &b.validation));
        let c = Index::from_ids(&[], all.clone(), &cfg, 8).unwrap();
        assert_ne!(a.eval, c.eval);
        // max_eval caps the evaluation set; a tiny corpus still keeps one of each.
        let capped = Index::from_ids(&[], all, &split(0.5, 30, 0.0), 7).unwrap();
        assert_eq!((capped.eval.len(), capped.validation.len()), (30, 0));
        let tiny = Index::from_ids(&[], ids(3), &split(0.01, 10, 0.9), 7).unwrap();
        assert_eq!(
            (tiny.eval.len(), tiny.validation.len(), tiny.train.len()),
            (1, 1, 1)
        );
        let err = Index::from_ids(&[], ids(2), &cfg, 7).unwrap_err();
        assert!(err.to_string().contains("too few"), "{err}");
    }

    #[test]
    fn a_separate_evaluation_corpus_returns_the_split_evaluation_ids_to_training() {
        let mut index = Index::from_ids(&[], ids(100), &split(0.1, 200, 0.05), 1).unwrap();
        let held = index.eval.clone();
        let corpus: BTreeSet<String> = ["e1".to_string(), "e2".to_string()].into();
        index
            .use_eval_corpus(vec![PathBuf::from("eval.tfrecord")], corpus.clone())
            .unwrap();
        assert_eq!(index.eval, corpus);
        assert!(held.is_subset(&index.train));
        assert_eq!(index.train.len() + index.validation.len(), 100);
        // An evaluation scenario that is also a training one is refused.
        let overlap: BTreeSet<String> = [index.train.iter().next().unwrap().clone()].into();
        let err = index.use_eval_corpus(Vec::new(), overlap).unwrap_err();
        assert!(
            err.to_string().contains("also in the training corpus"),
            "{err}"
        );
    }
}
