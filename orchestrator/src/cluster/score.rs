//! `shard score` / `merge score`: the scores whose inputs split by scenario, in parts.
//!
//! A part computes the heuristic scores of its scenarios (pure per scenario, the costly
//! family) and the rarity histogram of its training transitions (integer counts). The merge
//! puts the heuristic rows together, adds the histograms (so the P99 normaliser, a function
//! of the counts, is exact), trains the scouts and scores the ensemble (the scouts learn
//! from every training scenario, so that family runs in the merge task, on a GPU when the
//! cluster has one), and writes the stage folder one `run-suite` process writes.

use std::collections::BTreeSet;
use std::path::PathBuf;

use anyhow::{bail, Context as _};
use scoring::{rarity::actions_from_dataset, ActionHistogram, ScoreKind, ScoreSet, TransitionKeys};
use womd::Partition;

use super::index::load_index;
use super::Context;
use crate::stages::featurize::{featurize_stage, store_key};
use crate::stages::is_done;
use crate::stages::score::{heuristic_of, score_stage_with, scores_dir, Precomputed, ScoreInputs};

const HISTOGRAM_FILE: &str = "rarity_histogram.json";
const DONE_FILE: &str = "PART_DONE";

/// The part's own keys: the store's keys of the scenarios in `part`.
fn part_keys(ds: &features::store::Dataset, part: Partition) -> anyhow::Result<TransitionKeys> {
    Ok(TransitionKeys::from_dataset_where(ds, |id| {
        part.contains(id)
    })?)
}

/// What the parts and the merge of the score stage share: the index, the store and the
/// stage folder they write for.
struct Inputs {
    index: crate::stages::data::Index,
    events: Option<PathBuf>,
    ds: features::store::Dataset,
    store_key: String,
    /// The stage folder and its key.
    key: String,
    dir: PathBuf,
}

fn inputs(ctx: &Context) -> anyhow::Result<Inputs> {
    let (index, events) = load_index(ctx)?;
    let (store_dir, ds) = featurize_stage(&ctx.work, &index, &ctx.cfg.featurize)?;
    let store_key = store_key(&store_dir);
    let cfg = &ctx.cfg;
    let (key, dir) = scores_dir(
        &ctx.work,
        &store_key,
        &cfg.scoring,
        &cfg.scouts,
        cfg.seed,
        &[ScoreKind::Hybrid],
    )?;
    Ok(Inputs {
        index,
        events,
        ds,
        store_key,
        key,
        dir,
    })
}

pub fn part(ctx: &Context, part: Partition) -> anyhow::Result<()> {
    let Inputs { index, ds, dir, .. } = inputs(ctx)?;
    let cfg = &ctx.cfg;
    let out = ctx.parts_dir(&dir).join(part.stem());
    if out.join(DONE_FILE).is_file() {
        println!("score part {part}: {} is finished", out.display());
        return Ok(());
    }
    let keys = part_keys(&ds, part)?;
    let ids: BTreeSet<String> = keys.iter().map(|(id, _)| id.to_string()).collect();
    let heuristic = heuristic_of(&index, &ids, &keys, &cfg.scoring)?;
    let actions: Vec<_> = actions_from_dataset(&ds)?
        .into_iter()
        .filter(|r| ids.contains(&r.scenario_id))
        .collect();
    let hist = scoring::training_histogram(&actions, &keys)?;

    let mut tmp_name = out.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = out.with_file_name(tmp_name);
    scoring::write_score_set(&heuristic, &tmp)
        .with_context(|| format!("writing heuristic scores into {}", tmp.display()))?;
    std::fs::write(tmp.join(HISTOGRAM_FILE), serde_json::to_vec(&hist)?)?;
    std::fs::write(tmp.join(DONE_FILE), part.to_string())?;
    if out.exists() && !out.join(DONE_FILE).is_file() {
        std::fs::remove_dir_all(&out)?;
    }
    match std::fs::rename(&tmp, &out) {
        Ok(()) => {}
        // Another run of this part finished first, with the same bytes.
        Err(_) if out.join(DONE_FILE).is_file() => std::fs::remove_dir_all(&tmp)?,
        Err(e) => return Err(e).with_context(|| format!("renaming into {}", out.display())),
    }
    println!(
        "score part {part}: {} scenarios in {}",
        ids.len(),
        out.display()
    );
    Ok(())
}

pub fn merge(ctx: &Context, count: usize) -> anyhow::Result<()> {
    let Inputs {
        index,
        events,
        ds,
        store_key,
        key,
        dir,
    } = inputs(ctx)?;
    if is_done(&dir, &key) {
        println!("score: {} is finished", dir.display());
        return Ok(());
    }
    let cfg = &ctx.cfg;
    let keys = TransitionKeys::from_dataset(&ds)?;
    let mut heuristic: Option<ScoreSet> = None;
    let mut hist = ActionHistogram::new();
    for part in Partition::all(count) {
        let pdir = ctx.parts_dir(&dir).join(part.stem());
        if !pdir.join(DONE_FILE).is_file() {
            bail!(
                "score part {part} is not finished ({} missing)",
                pdir.display()
            );
        }
        let set =
            scoring::read_score_set(&pdir, ScoreKind::Heuristic, Some(&part_keys(&ds, part)?))
                .with_context(|| format!("reading the heuristic scores of part {part}"))?;
        match &mut heuristic {
            None => heuristic = Some(set),
            Some(all) => {
                if all.config != set.config {
                    bail!("score part {part} was made with another heuristic config");
                }
                all.append(set)
                    .with_context(|| format!("merging score part {part}"))?;
            }
        }
        let path = pdir.join(HISTOGRAM_FILE);
        let part_hist: ActionHistogram = serde_json::from_slice(
            &std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?,
        )
        .with_context(|| format!("parsing {}", path.display()))?;
        hist.merge(&part_hist)?;
    }
    let heuristic = heuristic
        .map(|h| {
            ScoreSet {
                source_fingerprint: keys.fingerprint(),
                ..h
            }
            .finish(Some(&keys))
        })
        .transpose()
        .context("the heuristic scores of the parts do not cover the store once")?;
    let device = learn::device::select(cfg.train.device)?;
    let inputs = ScoreInputs::for_suite(
        cfg,
        &ctx.work,
        &store_key,
        &ds,
        &index,
        events.as_deref(),
        device,
    );
    let scores = score_stage_with(
        &inputs,
        &[ScoreKind::Hybrid],
        Precomputed {
            heuristic,
            histogram: Some(hist),
        },
    )?;
    println!("scores in {}", scores.dir.display());
    super::sweep_staging(&ctx.parts_dir(&dir))?;
    Ok(())
}
