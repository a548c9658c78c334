//! `shard evaluate` / `merge evaluate`: every driver on one part of the evaluation set, and
//! the merge of the parts' records into the stage folder `run-suite` evaluates into.
//!
//! A part's episodes equal those of one run because an episode depends only on its own
//! scenario (the policy always infers on the same number of rows, see eval's `ObservationAdapter`)
//! and records are kept in one order: drivers in table order, then scenario id.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use eval::EpisodeRecord;
use womd::Partition;

use super::index::load_index;
use super::train::store_and_scores;
use super::Context;
use crate::stages::data::load_scenarios;
use crate::stages::evaluate::{
    eval_stage, evaluate_all, logged_ids, read_records, references, run_folder, write_records,
    TrainedRun, RECORDS,
};
use crate::stages::train::train_all;
use crate::stages::{is_done, mark_done};

/// The suite's trained runs (finished by the train tasks; a missing one trains here) and the
/// evaluation stage's key and folder.
fn runs_and_stage(
    ctx: &Context,
    device: tch::Device,
    backend: &str,
) -> anyhow::Result<(Vec<TrainedRun>, String, PathBuf)> {
    let sources = store_and_scores(ctx, device)?;
    let cfg = &ctx.cfg;
    let seeds = cfg.seed_list();
    let runs = train_all(&ctx.work, &sources.data(), &cfg.train, &seeds, device)?;
    let (key, root) = eval_stage(&ctx.work, &sources.store_key, cfg, &runs, backend)?;
    Ok((runs, key, root))
}

fn part_dir(parts: &Path, part: Partition) -> PathBuf {
    parts.join(part.stem())
}

pub fn part(ctx: &Context, part: Partition) -> anyhow::Result<()> {
    let cfg = &ctx.cfg;
    let device = learn::device::select(cfg.train.device)?;
    let mut backend = crate::backend::make(cfg.eval.backend, None)?;
    let (runs, _, root) = runs_and_stage(ctx, device, backend.name())?;
    let out = part_dir(&ctx.parts_dir(&root), part);
    if out.join(RECORDS).exists() {
        println!("evaluate part {part}: {} is finished", out.display());
        return Ok(());
    }
    let (index, _) = load_index(ctx)?;
    let ids: std::collections::BTreeSet<String> = index
        .eval
        .iter()
        .filter(|id| part.contains(id))
        .cloned()
        .collect();
    let keep: Vec<String> = logged_ids(&index.eval, cfg.eval.log_episodes)
        .into_iter()
        .filter(|id| part.contains(id))
        .collect();
    let scenarios = load_scenarios(&index.files, &ids, index.read_options())?;
    // Written under a private name and renamed, so a retried part leaves one complete copy.
    let tmp = out.with_extension(format!("tmp-{}", std::process::id()));
    let records = evaluate_all(
        &tmp,
        &scenarios,
        &runs,
        &cfg.eval,
        &keep,
        device,
        backend.as_mut(),
    )?;
    write_records(&tmp.join(RECORDS), &records)?;
    match std::fs::rename(&tmp, &out) {
        Ok(()) => {}
        // Another attempt of this part finished first: its copy is the same.
        Err(_) if out.join(RECORDS).exists() => std::fs::remove_dir_all(&tmp)?,
        Err(e) => return Err(e).with_context(|| format!("renaming into {}", out.display())),
    }
    println!(
        "evaluate part {part}: {} scenarios, {} records in {}",
        scenarios.len(),
        records.len(),
        out.display()
    );
    Ok(())
}

pub fn merge(ctx: &Context, count: usize) -> anyhow::Result<()> {
    let cfg = &ctx.cfg;
    let device = learn::device::select(cfg.train.device)?;
    let backend = crate::backend::make(cfg.eval.backend, None)?;
    let (runs, key, root) = runs_and_stage(ctx, device, backend.name())?;
    if is_done(&root, &key) {
        println!("evaluate: {} is finished", root.display());
        return Ok(());
    }
    let parts = ctx.parts_dir(&root);
    let mut part_records = Vec::with_capacity(count);
    for i in 0..count {
        let part = Partition::new(i, count).map_err(anyhow::Error::msg)?;
        let dir = part_dir(&parts, part);
        if !dir.join(RECORDS).exists() {
            bail!(
                "evaluate part {part} is not finished ({} missing)",
                dir.join(RECORDS).display()
            );
        }
        let records = read_records(&dir.join(RECORDS))?;
        part_records.push((dir, records));
    }
    let mut folders: Vec<PathBuf> = references().iter().map(|(_, f)| PathBuf::from(f)).collect();
    let mut drivers: Vec<(String, u64)> = references()
        .iter()
        .map(|(d, _)| (d.name().to_string(), 0))
        .collect();
    for (name, seed, _) in &runs {
        drivers.push((name.to_string(), *seed));
        folders.push(run_folder(Path::new(""), name, *seed));
    }
    let mut merged: Vec<EpisodeRecord> = Vec::new();
    for ((agent, seed), folder) in drivers.iter().zip(&folders) {
        let mut of_driver: Vec<EpisodeRecord> = part_records
            .iter()
            .flat_map(|(_, r)| r.iter())
            .filter(|r| &r.agent == agent && r.seed == *seed)
            .cloned()
            .collect();
        of_driver.sort_by(|a, b| a.scenario_id.cmp(&b.scenario_id));
        let out = root.join(folder);
        std::fs::create_dir_all(&out)?;
        eval::table::write_episodes(
            &out.join("episodes.csv"),
            &of_driver,
            &eval::Strata::single(),
        )?;
        // The rollout logs each part wrote for its own scenarios.
        for (dir, _) in &part_records {
            let from = dir.join(folder);
            for entry in
                std::fs::read_dir(&from).with_context(|| format!("reading {}", from.display()))?
            {
                let path = entry?.path();
                if path.file_name().is_some_and(|n| n != "episodes.csv") {
                    std::fs::copy(&path, out.join(path.file_name().unwrap_or_default()))?;
                }
            }
        }
        merged.extend(of_driver);
    }
    let total: usize = part_records.iter().map(|(_, r)| r.len()).sum();
    if merged.len() != total {
        bail!(
            "the parts hold {total} records but only {} belong to the suite's drivers",
            merged.len()
        );
    }
    write_records(&root.join(RECORDS), &merged)?;
    mark_done(&root, &key, &cfg.eval)?;
    super::sweep_staging(&parts)?;
    println!(
        "evaluate: {count} parts, {} records in {}",
        merged.len(),
        root.display()
    );
    Ok(())
}
