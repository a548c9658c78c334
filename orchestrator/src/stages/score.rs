//! Scoring: the heuristic, rarity, ensemble (scouts trained K-fold by scenario) and hybrid
//! scores of every transition and scenario in the store, with the score report.

use std::path::{Path, PathBuf};

use anyhow::Context;
use features::store::Dataset;
use scoring::{
    keys::dataset_row_keys, rarity::actions_from_dataset, ScoreKind, ScoreSet, ScoringConfig,
};
use scoring::{ScoutMembership, ScoutPredictions, TransitionKeys};

use super::data::{load_scenarios, Index};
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

/// Computes the asked score families (skipped when already there) and writes the score report.
#[allow(clippy::too_many_arguments)]
pub fn score_stage(
    root: &Path,
    store_key: &str,
    ds: &Dataset,
    index: &Index,
    cfg: &ScoringConfig,
    scouts: &learn::ScoutConfig,
    seed: u64,
    events_csv: Option<&Path>,
    device: tch::Device,
    kinds: &[ScoreKind],
) -> anyhow::Result<Scores> {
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
    let dir = stage_dir(root, "scores", &key);
    if is_done(&dir, &key) {
        return Ok(Scores { dir });
    }
    let keys = TransitionKeys::from_dataset(ds)?;
    let mut sets: Vec<ScoreSet> = Vec::new();
    if kinds.contains(&ScoreKind::Heuristic) {
        let scored_ids: std::collections::BTreeSet<String> =
            ds.scenarios().iter().map(|e| e.id.clone()).collect();
        let scenarios = load_scenarios(&index.files, &scored_ids)?;
        sets.push(scoring::score_heuristic(
            scenarios.into_iter().map(Ok),
            &keys,
            &cfg.heuristic,
        )?);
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
        sets.push(scoring::score_rarity(&actions_from_dataset(ds)?, &keys, &cfg.rarity)?.0);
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
