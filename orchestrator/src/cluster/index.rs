//! The inputs every part needs: the corpus files and the split, listed once per work folder.
//! Building the index reads every scenario; a part reads the cached copy instead, so N parts
//! do not each read the whole corpus to learn the split.

use std::path::PathBuf;

use anyhow::{bail, Context as _};

use super::Context;
use crate::stages::data::{synth_dir, synth_shards, Index};
use crate::stages::{is_done, json, stable_hash};

/// The input files: `--data`, or the synthetic corpus, which must be finished.
pub fn input_files(ctx: &Context) -> anyhow::Result<(Vec<PathBuf>, Option<PathBuf>)> {
    match &ctx.data {
        Some(specs) => Ok((womd::expand_paths(specs)?, None)),
        None => {
            let (key, dir) = synth_dir(&ctx.work, &ctx.cfg.synth)?;
            if !is_done(&dir, &key) {
                bail!(
                    "the synthetic corpus {} is not finished: run `shard synth` and `merge synth` first",
                    dir.display()
                );
            }
            Ok((synth_shards(&dir)?, Some(dir.join("events.csv"))))
        }
    }
}

/// The index of the input files and split, built once and cached under `<work>/parts/`.
pub fn load_index(ctx: &Context) -> anyhow::Result<(Index, Option<PathBuf>)> {
    if ctx.cfg.eval_corpus.is_some() {
        bail!("config: eval_corpus (a separate evaluation corpus) is not supported by the sharded stages yet; run it with `run-suite`");
    }
    let (files, events) = input_files(ctx)?;
    let mut sizes = Vec::with_capacity(files.len());
    for f in &files {
        sizes.push(
            std::fs::metadata(f)
                .with_context(|| format!("reading {}", f.display()))?
                .len(),
        );
    }
    let key = stable_hash(&[
        "index",
        &json(&files)?,
        &json(&sizes)?,
        &json(&ctx.cfg.split)?,
        &ctx.cfg.seed.to_string(),
    ]);
    let dir = ctx.work.join("parts");
    let path = dir.join(format!("index-{}.json", &key[..12]));
    if let Ok(text) = std::fs::read_to_string(&path) {
        let index: Index = serde_json::from_str(&text)
            .with_context(|| format!("parsing the cached index {}", path.display()))?;
        return Ok((index, events));
    }
    let index = Index::build(&files, &ctx.cfg.split, ctx.cfg.seed, ctx.skip_corrupt)?;
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let tmp = dir.join(format!(
        "index-{}.json.tmp-{}",
        &key[..12],
        std::process::id()
    ));
    std::fs::write(&tmp, serde_json::to_vec(&index)?)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    Ok((index, events))
}
