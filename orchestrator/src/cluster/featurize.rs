//! `shard featurize` / `merge featurize`: the transition store in parts.

use std::collections::BTreeSet;

use anyhow::{bail, Context as _};
use features::store::{build_part, merge_parts, Dataset, FileSource};
use womd::Partition;

use super::index::load_index;
use super::Context;
use crate::progress;
use crate::stages::featurize::store_stage;
use crate::stages::{is_done, mark_done};

pub fn part(ctx: &Context, part: Partition) -> anyhow::Result<()> {
    let (index, _) = load_index(ctx)?;
    let (_, dir, cfg) = store_stage(&ctx.work, &index, &ctx.cfg.featurize)?;
    let part_dir = ctx.parts_dir(&dir).join(part.stem());
    let keep: std::sync::Arc<BTreeSet<String>> = std::sync::Arc::new(
        index
            .train
            .union(&index.validation)
            .filter(|id| part.contains(id))
            .cloned()
            .collect(),
    );
    // Other parts' scenarios are passed over by id before they are decoded.
    let wanted = keep.clone();
    let source = FileSource::new(index.files.clone(), index.read_options())
        .with_id_filter(std::sync::Arc::new(move |id: &str| wanted.contains(id)));
    let pb = progress::bar("featurize", index.files.len() as u64);
    let done = build_part(
        &part_dir,
        &part.to_string(),
        &source,
        &|id| keep.contains(id),
        &cfg,
        &|p| {
            pb.set_position(p.units_done as u64);
            pb.set_message(format!("{} transitions", p.transitions_done));
        },
        &progress::STOP,
    )
    .with_context(|| format!("featurizing part {part} into {}", part_dir.display()))?;
    pb.finish_and_clear();
    if !done {
        bail!("interrupted during featurization of part {part}; run again to resume");
    }
    println!(
        "featurize part {part}: {} scenarios in {}",
        keep.len(),
        part_dir.display()
    );
    Ok(())
}

pub fn merge(ctx: &Context, count: usize) -> anyhow::Result<()> {
    let (index, _) = load_index(ctx)?;
    let (key, dir, cfg) = store_stage(&ctx.work, &index, &ctx.cfg.featurize)?;
    if is_done(&dir, &key) {
        println!("featurize: {} is finished", dir.display());
        return Ok(());
    }
    let parts: Vec<_> = Partition::all(count)
        .map(|p| ctx.parts_dir(&dir).join(p.stem()))
        .collect();
    let report = merge_parts(&parts, &dir)
        .with_context(|| format!("merging {count} partial stores into {}", dir.display()))?;
    // Nothing lost, nothing added: the merged store holds exactly the split's scenarios.
    let ds = Dataset::open(&dir).with_context(|| format!("opening {}", dir.display()))?;
    let got: BTreeSet<&str> = ds.scenarios().iter().map(|e| e.id.as_str()).collect();
    let want: BTreeSet<&str> = index
        .train
        .union(&index.validation)
        .map(String::as_str)
        .collect();
    if got != want || ds.num_scenarios() != want.len() {
        bail!(
            "the merged store {} holds {} scenarios, the split {} ({} missing, {} unexpected)",
            dir.display(),
            ds.num_scenarios(),
            want.len(),
            want.difference(&got).count(),
            got.difference(&want).count()
        );
    }
    println!("featurize: merged {report} into {}", dir.display());
    mark_done(&dir, &key, &cfg)?;
    super::sweep_staging(&ctx.parts_dir(&dir))?;
    Ok(())
}
