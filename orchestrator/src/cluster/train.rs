//! `shard train` (one agent, one seed: a GPU task on a cluster) and `shard plan`.

use super::index::load_index;
use super::Context;
use crate::stages::featurize::featurize_stage;
use crate::stages::train::{train_one, Agent, TrainSources, AGENTS};

/// The finished store, the scores of the suite (scoring runs here if it has not yet) and
/// the validation scenarios.
pub(super) fn store_and_scores(ctx: &Context, device: tch::Device) -> anyhow::Result<TrainSources> {
    let (index, events) = load_index(ctx)?;
    let (store_dir, ds) = featurize_stage(&ctx.work, &index, &ctx.cfg.featurize)?;
    TrainSources::build(
        &ctx.cfg,
        &ctx.work,
        &store_dir,
        ds,
        &index,
        events.as_deref(),
        device,
    )
}

pub fn one(ctx: &Context, agent: Agent, seed: u64) -> anyhow::Result<()> {
    let device = learn::device::select(ctx.cfg.train.device)?;
    let sources = store_and_scores(ctx, device)?;
    let dir = train_one(
        &ctx.work,
        &sources.data(),
        &ctx.cfg.train,
        agent,
        seed,
        device,
    )?;
    println!("trained {agent} seed {seed}: {}", dir.display());
    Ok(())
}

pub fn plan(ctx: &Context) -> anyhow::Result<()> {
    let plan = serde_json::json!({
        "name": ctx.cfg.name,
        "work_dir": ctx.work,
        "synth": ctx.data.is_none(),
        "agents": AGENTS.map(|a| a.name),
        "seeds": ctx.cfg.seed_list(),
        "device": ctx.cfg.train.device,
    });
    println!("{}", serde_json::to_string_pretty(&plan)?);
    Ok(())
}
