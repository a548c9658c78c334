//! Featurization: the training and validation scenarios into the transition store
//! (evaluation scenarios stay out of it: they are never trained or scored on).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::Context;
use features::store::{build_store, Dataset, FileSource, StoreConfig};

use super::data::Index;
use super::{is_done, json, mark_done, stable_hash, stage_dir};
use crate::progress;

/// The store stage's key, folder and resolved config (training ids from the split).
pub fn store_stage(
    root: &Path,
    index: &Index,
    cfg: &StoreConfig,
) -> anyhow::Result<(String, PathBuf, StoreConfig)> {
    let mut cfg = cfg.clone();
    cfg.train_scenarios = Some(index.train.clone());
    // The store's format version is part of the key: a cache in an older format is rebuilt
    // in a new folder rather than refused when opened.
    let format = features::store::manifest::FORMAT_VERSION.to_string();
    let key = stable_hash(&["featurize", &index.key()?, &json(&cfg)?, &format]);
    let dir = stage_dir(root, "store", &key);
    Ok((key, dir, cfg))
}

/// The key later stages cache under: the store folder (itself named by the store's key).
pub fn store_key(store_dir: &Path) -> String {
    stable_hash(&["store", &store_dir.display().to_string()])
}

/// The store rows of the index's validation scenarios (held out from training, for curves).
pub fn validation_rows(index: &Index, ds: &Dataset) -> Vec<usize> {
    index
        .validation
        .iter()
        .filter_map(|id| ds.scenario_index(id))
        .collect()
}

/// Builds (or resumes) the store of the index's training and validation scenarios.
pub fn featurize_stage(
    root: &Path,
    index: &Index,
    cfg: &StoreConfig,
) -> anyhow::Result<(PathBuf, Dataset)> {
    let (key, dir, cfg) = store_stage(root, index, cfg)?;
    if !is_done(&dir, &key) {
        let keep: BTreeSet<String> = index.train.union(&index.validation).cloned().collect();
        let source = FileSource::new(index.files.clone(), index.read_options())
            .with_id_filter(std::sync::Arc::new(move |id: &str| keep.contains(id)));
        let pb = progress::bar("featurize", index.files.len() as u64);
        let report = build_store(
            &dir,
            &source,
            &cfg,
            &|p| {
                pb.set_position(p.units_done as u64);
                pb.set_message(format!("{} transitions", p.transitions_done));
            },
            &progress::STOP,
        )
        .with_context(|| format!("featurizing into {}", dir.display()))?;
        pb.finish_and_clear();
        if progress::stopped() {
            anyhow::bail!("interrupted during featurization; run again to resume");
        }
        println!("featurize: {report}");
        mark_done(&dir, &key, &cfg)?;
    }
    let ds = Dataset::open(&dir).with_context(|| format!("opening the store {}", dir.display()))?;
    Ok((dir, ds))
}
