//! Scoring: the heuristic, rarity, ensemble (scouts trained K-fold by scenario) and hybrid
//! scores of every transition and scenario in the store, with the score report.

use std::path::{Path, PathBuf};

use anyhow::Context;
use features::store::Dataset;
use scoring::{
    keys::dataset_row_keys, rarity::actions_from_dataset, ScoreKind, ScoreSet, ScoringConfig,
};
use scoring::{ScoutMembership, ScoutPredictions, TransitionKeys};

use super::data::{Index, ScenarioStream};
use super::{is_done, json, mark_done, stable_hash, stage_dir};
use crate::progress;

/// Where the score files are, and what made them.
pub struct Scores {
    pub dir: PathBuf,
}

impl Scores {
    pub fn path(&self, kind: ScoreKind, level: scoring::Level) -> PathBuf {
        scoring::io::score_path(&self.dir, kind, level)
    }
}

fn indices_of(ds: &Dataset, ids: &[String]) -> anyhow::Result<Vec<usize>> {
    ids.iter()
        .map(|id| {
            ds.scenario_index(id)
                .with_context(|| format!("scenario {id} is not in the store"))
        })
        .collect()
}

/// Trains the K scouts of the configured split and returns their predictions on every transition.
fn scout_predictions(
    ds: &Dataset,
    keys: &TransitionKeys,
    cfg: &ScoringConfig,
    scouts: &learn::ScoutConfig,
    seed: u64,
    device: tch::Device,
) -> anyhow::Result<(ScoutPredictions, ScoutMembership)> {
    let splits = cfg.ensemble.scout_splits(&keys.train_ids())?;
    let rows = dataset_row_keys(ds)?;
    let all: Vec<usize> = (0..ds.num_transitions()).collect();
    let mut actions = Vec::with_capacity(splits.len() * all.len() * 2);
    let pb = progress::bar("scouts", (splits.len() * scouts.epochs) as u64);
    for (k, split) in splits.iter().enumerate() {
        let train = indices_of(ds, &split.train)?;
        let val = indices_of(ds, &split.validation)?;
        let done = (k * scouts.epochs) as u64;
        let (scout, log) =
            learn::scout::train_scout(ds, &train, &val, scouts, seed + k as u64, device, &|e| {
                pb.set_position(done + e as u64)
            })
            .with_context(|| format!("training scout {k}"))?;
        if let Some(last) = log.last() {
            pb.set_message(format!("scout {k} val MSE {:.4}", last.val_mse));
        }
        for p in learn::scout::predict_transitions(&scout, ds, &all, device)? {
            actions.extend_from_slice(&p);
        }
    }
    pb.finish_and_clear();
    let membership = ScoutMembership::from_splits(&splits);
    Ok((
        ScoutPredictions {
            rows,
            num_scouts: splits.len(),
            actions,
        },
        membership,
    ))
}

/// The heuristic scores of the scenarios `ids` (their keys in `keys`), read from the inputs.
pub fn heuristic_of(
    index: &Index,
    ids: &std::collections::BTreeSet<String>,
    keys: &TransitionKeys,
    cfg: &ScoringConfig,
) -> anyhow::Result<ScoreSet> {
    // Streamed: the scorer holds one chunk of scenarios at a time, not the corpus.
    let mut stream = ScenarioStream::new(&index.files, ids, index.read_options());
    let set = scoring::score_heuristic(
        stream
            .by_ref()
            .map(|s| s.map_err(scoring::ScoringError::from)),
        keys,
        &cfg.heuristic,
    )?;
    stream.check_complete()?;
    Ok(set)
}

/// The families to compute: the hybrid needs the other three.
pub fn with_prerequisites(kinds: &[ScoreKind]) -> Vec<ScoreKind> {
    let all = [
        ScoreKind::Heuristic,
        ScoreKind::Ensemble,
        ScoreKind::Rarity,
        ScoreKind::Hybrid,
    ];
    if kinds.contains(&ScoreKind::Hybrid) {
        return all.to_vec();
    }
    all.into_iter().filter(|k| kinds.contains(k)).collect()
}

/// Parts of the scores computed elsewhere (by the `shard score` parts, merged).
#[derive(Default)]
pub struct Precomputed {
    /// The heuristic scores of every key.
    pub heuristic: Option<ScoreSet>,
    /// The rarity histogram of every training transition.
    pub histogram: Option<scoring::ActionHistogram>,
}

/// The folder and key of the scores of `kinds` (with their prerequisites).
pub fn scores_dir(
    root: &Path,
    store_key: &str,
    cfg: &ScoringConfig,
    scouts: &learn::ScoutConfig,
    seed: u64,
    kinds: &[ScoreKind],
) -> anyhow::Result<(String, PathBuf)> {
    let kinds = with_prerequisites(kinds);
    let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
    let names = names.join("+");
    let (cfg_json, scouts_json, seed_s) = (json(cfg)?, json(scouts)?, seed.to_string());
    let mut key_parts = vec!["score", store_key, &cfg_json, &scouts_json, &seed_s];
    // All four families keep the key they had before families could be chosen.
    if kinds.len() < 4 {
        key_parts.push(&names);
    }
    let key = stable_hash(&key_parts);
    Ok((key.clone(), stage_dir(root, "scores", &key)))
}

/// Computes the asked score families (skipped when already there) and writes the score report.
pub fn score_stage(inputs: &ScoreInputs, kinds: &[ScoreKind]) -> anyhow::Result<Scores> {
    score_stage_with(inputs, kinds, Precomputed::default())
}

/// What scoring reads.
pub struct ScoreInputs<'a> {
    pub root: &'a Path,
    pub store_key: &'a str,
    pub ds: &'a Dataset,
    pub index: &'a Index,
    pub cfg: &'a ScoringConfig,
    pub scouts: &'a learn::ScoutConfig,
    pub seed: u64,
    pub events_csv: Option<&'a Path>,
    pub device: tch::Device,
}

impl<'a> ScoreInputs<'a> {
    /// The scoring inputs of a suite: its scoring and scout configs and seed, over the store
    /// `ds` (key `store_key`) of the split `index`, writing under `root`.
    pub fn for_suite(
        cfg: &'a crate::config::SuiteConfig,
        root: &'a Path,
        store_key: &'a str,
        ds: &'a Dataset,
        index: &'a Index,
        events_csv: Option<&'a Path>,
        device: tch::Device,
    ) -> Self {
        Self {
            root,
            store_key,
            ds,
            index,
            cfg: &cfg.scoring,
            scouts: &cfg.scouts,
            seed: cfg.seed,
            events_csv,
            device,
        }
    }
}

/// [`score_stage`] with some families' inputs already computed.
pub fn score_stage_with(
    inputs: &ScoreInputs,
    kinds: &[ScoreKind],
    pre: Precomputed,
) -> anyhow::Result<Scores> {
    let ScoreInputs {
        root,
        store_key,
        ds,
        index,
        cfg,
        scouts,
        seed,
        events_csv,
        device,
    } = *inputs;
    let kinds = with_prerequisites(kinds);
    let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
    let names = names.join("+");
    let (key, dir) = scores_dir(root, store_key, cfg, scouts, seed, &kinds)?;
    if is_done(&dir, &key) {
        return Ok(Scores { dir });
    }
    let keys = TransitionKeys::from_dataset(ds)?;
    let mut sets: Vec<ScoreSet> = Vec::new();
    if kinds.contains(&ScoreKind::Heuristic) {
        match pre.heuristic {
            Some(set) => sets.push(set),
            None => {
                let scored_ids: std::collections::BTreeSet<String> =
                    ds.scenarios().iter().map(|e| e.id.clone()).collect();
                sets.push(heuristic_of(index, &scored_ids, &keys, cfg)?);
            }
        }
    }
    if kinds.contains(&ScoreKind::Ensemble) {
        let (preds, membership) = scout_predictions(ds, &keys, cfg, scouts, seed, device)?;
        sets.push(scoring::score_ensemble(
            &preds,
            &keys,
            Some(&membership),
            &cfg.ensemble,
        )?);
    }
    if kinds.contains(&ScoreKind::Rarity) {
        let actions = actions_from_dataset(ds)?;
        let hist = match pre.histogram {
            Some(h) => h,
            None => scoring::training_histogram(&actions, &keys)?,
        };
        sets.push(scoring::score_rarity_with(
            &actions,
            &keys,
            &cfg.rarity,
            &hist,
        )?);
    }
    if kinds.contains(&ScoreKind::Hybrid) {
        let parts: Vec<&ScoreSet> = sets.iter().collect();
        let hybrid = scoring::score_hybrid(&parts, &keys, &cfg.hybrid)?;
        sets.push(hybrid);
    }
    let sets: Vec<&ScoreSet> = sets.iter().collect();
    for s in sets.iter() {
        scoring::write_score_set(s, &dir)
            .with_context(|| format!("writing {} scores", s.kind.name()))?;
    }
    let events = events_csv
        .map(scoring::events::EventTable::read)
        .transpose()?;
    let report = scoring::build_report(
        &sets,
        events.as_ref(),
        &scoring::report::ReportConfig::default(),
    )?;
    scoring::report::write_report(&report, &dir.join("report"), true)?;
    mark_done(&dir, &key, &(cfg, scouts, seed, names))?;
    Ok(Scores { dir })
}
