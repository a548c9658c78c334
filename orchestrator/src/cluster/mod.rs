//! Stages run in parts on many machines (`orchestrator shard …`) and their merges
//! (`orchestrator merge …`): what the Ray launcher in `cluster/` runs as tasks.
//!
//! A part `i/N` takes the scenarios whose id hashes to `i` ([`womd::Partition`]); its outputs
//! go under `<work>/parts/<stage folder>/`, each written under a private temporary name and
//! renamed into place, so a part that runs twice (its worker died, or it was retried while the
//! first run was still going) leaves one complete copy. A merge writes the stage folder the
//! one-machine run writes, with the same `DONE.json`, so `run-suite` on the same work folder
//! finds the stage finished.

mod evaluate;
mod featurize;
mod index;
mod score;
mod synth;
mod train;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};
use womd::Partition;

use crate::cli::SuiteArgs;
use crate::config::SuiteConfig;

#[derive(Debug, Subcommand)]
pub enum ShardCommand {
    /// Generate the scenarios of one part of the synthetic corpus.
    Synth(PartArgs),
    /// Featurize the training and validation scenarios of one part into a partial store.
    Featurize(PartArgs),
    /// Heuristic scores and the rarity histogram of one part.
    Score(PartArgs),
    /// Train one agent for one seed (the scores must be there).
    Train(TrainArgs),
    /// Evaluate the references and every trained run on one part of the evaluation set.
    Evaluate(EvalArgs),
    /// Print what the launcher needs to plan a run (JSON): stages, agents, seeds.
    Plan(PlanArgs),
    /// List the input scenarios and the split once, for the parts to share.
    Index(SuiteOnly),
}

#[derive(Debug, Subcommand)]
pub enum MergeCommand {
    /// Merge the synth parts into the corpus folder.
    Synth(MergeArgs),
    /// Merge the partial stores into the store folder.
    Featurize(MergeArgs),
    /// Merge the score parts and score the rest (every family; the scouts train here).
    Score(MergeArgs),
    /// Merge the evaluation parts' records into the folder run-suite reads them from.
    Evaluate(EvalMergeArgs),
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The part, INDEX/COUNT (0-based): evaluation scenarios with fnv1a64(id) mod COUNT = INDEX.
    #[arg(long, value_name = "I/N")]
    pub shard: Partition,
    /// Training seeds per agent (overrides the preset, as in run-suite).
    #[arg(long)]
    pub seeds: Option<usize>,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct EvalMergeArgs {
    /// How many parts there are (all of them must be finished).
    #[arg(long, value_name = "N")]
    pub shards: usize,
    /// Training seeds per agent (overrides the preset, as in run-suite).
    #[arg(long)]
    pub seeds: Option<usize>,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct PartArgs {
    /// The part, INDEX/COUNT (0-based): scenarios with fnv1a64(id) mod COUNT = INDEX.
    #[arg(long, value_name = "I/N")]
    pub shard: Partition,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// How many parts there are (all of them must be finished).
    #[arg(long, value_name = "N")]
    pub shards: usize,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct SuiteOnly {
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Agent name (CQL, CQL+BC, CQL-H, …).
    #[arg(long)]
    pub agent: String,
    /// Training seed.
    #[arg(long)]
    pub seed: u64,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Training seeds per agent (overrides the preset, as in run-suite).
    #[arg(long)]
    pub seeds: Option<usize>,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

/// A pipeline command's config and folders.
pub(crate) struct Context {
    pub cfg: SuiteConfig,
    pub work: PathBuf,
    pub data: Option<Vec<String>>,
}

impl Context {
    /// The context with `--seeds` applied.
    fn with_seeds(suite: &SuiteArgs, seeds: Option<usize>) -> anyhow::Result<Self> {
        let mut ctx = Self::new(suite)?;
        if let Some(n) = seeds {
            ctx.cfg.seeds = n;
        }
        Ok(ctx)
    }

    fn new(suite: &SuiteArgs) -> anyhow::Result<Self> {
        let cfg = crate::load_config(suite)?;
        let paths = crate::suite::default_paths(
            &cfg.name,
            suite.data.clone(),
            suite.work_dir.clone(),
            None,
        );
        Ok(Self {
            cfg,
            work: paths.work,
            data: paths.data,
        })
    }
    /// `<work>/parts/<name>`: where the parts of the stage folder `name` go.
    pub fn parts_dir(&self, stage_dir: &std::path::Path) -> PathBuf {
        self.work
            .join("parts")
            .join(stage_dir.file_name().unwrap_or_default())
    }
}

pub fn shard(cmd: &ShardCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ShardCommand::Synth(a) => synth::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Featurize(a) => featurize::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Score(a) => score::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Train(a) => train::one(&Context::new(&a.suite)?, &a.agent, a.seed),
        ShardCommand::Evaluate(a) => {
            evaluate::part(&Context::with_seeds(&a.suite, a.seeds)?, a.shard)
        }
        ShardCommand::Plan(a) => train::plan(&Context::new(&a.suite)?, a.seeds),
        ShardCommand::Index(a) => index::load_index(&Context::new(&a.suite)?).map(|(i, _)| {
            println!(
                "index: {} scenarios ({} train, {} validation, {} evaluation)",
                i.ids.len(),
                i.train.len(),
                i.validation.len(),
                i.eval.len()
            );
        }),
    }?;
    Ok(ExitCode::SUCCESS)
}

pub fn merge(cmd: &MergeCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        MergeCommand::Synth(a) => synth::merge(&Context::new(&a.suite)?, a.shards),
        MergeCommand::Featurize(a) => featurize::merge(&Context::new(&a.suite)?, a.shards),
        MergeCommand::Score(a) => score::merge(&Context::new(&a.suite)?, a.shards),
        MergeCommand::Evaluate(a) => {
            evaluate::merge(&Context::with_seeds(&a.suite, a.seeds)?, a.shards)
        }
    }?;
    Ok(ExitCode::SUCCESS)
}
