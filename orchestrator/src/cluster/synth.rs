//! `shard synth` / `merge synth`: the built-in corpus in parts.

use anyhow::Context as _;
use womd::Partition;

use super::Context;
use crate::progress;
use crate::stages::data::{synth_dir, write_corpus_report};
use crate::stages::{is_done, mark_done};

pub fn part(ctx: &Context, part: Partition) -> anyhow::Result<()> {
    let (_, dir) = synth_dir(&ctx.work, &ctx.cfg.synth)?;
    let parts = ctx.parts_dir(&dir);
    let pb = progress::bar("synth", 0);
    let n = synth::generate_part(&ctx.cfg.synth, part, &parts, |p| {
        pb.set_length(p.total as u64);
        pb.set_position(p.done as u64);
    })
    .with_context(|| format!("generating synth part {part} in {}", parts.display()))?;
    pb.finish_and_clear();
    println!("synth part {part}: {n} scenarios in {}", parts.display());
    Ok(())
}

pub fn merge(ctx: &Context, count: usize) -> anyhow::Result<()> {
    let cfg = &ctx.cfg.synth;
    let (key, dir) = synth_dir(&ctx.work, cfg)?;
    if is_done(&dir, &key) {
        println!("synth: {} is finished", dir.display());
        return Ok(());
    }
    let parts = ctx.parts_dir(&dir);
    let summary = synth::merge_parts(cfg, &parts, count, &dir)
        .with_context(|| format!("merging the synth parts in {}", parts.display()))?;
    write_corpus_report(&summary, &dir)?;
    println!("{}", synth::report(&summary));
    mark_done(&dir, &key, cfg)?;
    super::sweep_staging(&parts)?;
    Ok(())
}
