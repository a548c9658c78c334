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

use anyhow::Context as _;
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
    pub agent: scoring::Agent,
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
    /// `--skip-corrupt`: the index passes over corrupt input records.
    pub skip_corrupt: bool,
}

impl Context {
    /// The context with `--seeds` applied.
    fn with_seeds(suite: &SuiteArgs, seeds: Option<usize>) -> anyhow::Result<Self> {
        let mut ctx = Self::new(suite)?;
        if let Some(n) = seeds {
            ctx.cfg.seeds = n;
        }
        ctx.cfg.validate()?;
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
            skip_corrupt: suite.skip_corrupt,
        })
    }
    /// `<work>/parts/<name>`: where the parts of the stage folder `name` go.
    pub fn parts_dir(&self, stage_dir: &std::path::Path) -> PathBuf {
        self.work
            .join("parts")
            .join(stage_dir.file_name().unwrap_or_default())
    }
}

/// Whether `name` is a part's private staging name, `<name>.tmp-<pid>`.
fn is_staging_name(name: &str) -> bool {
    name.rsplit_once(".tmp-")
        .is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes what killed part attempts left under `parts` (`<name>.tmp-<pid>` files and
/// folders); returns how many. Called once a merge has succeeded: every part is complete
/// then, so only an attempt still running after its part was finished by another could
/// lose its staging copy, and it would have been discarded anyway.
pub fn sweep_staging(parts: &std::path::Path) -> anyhow::Result<usize> {
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(parts) else {
        return Ok(0);
    };
    for entry in entries {
        let entry = entry?;
        if !is_staging_name(&entry.file_name().to_string_lossy()) {
            continue;
        }
        let path = entry.path();
        if entry.file_type()?.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        }
        .with_context(|| format!("removing the leftover {}", path.display()))?;
        removed += 1;
    }
    if removed > 0 {
        println!(
            "removed {removed} leftover staging copies of killed attempts in {}",
            parts.display()
        );
    }
    Ok(removed)
}

pub fn shard(cmd: &ShardCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ShardCommand::Synth(a) => synth::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Featurize(a) => featurize::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Score(a) => score::part(&Context::new(&a.suite)?, a.shard),
        ShardCommand::Train(a) => train::one(&Context::new(&a.suite)?, a.agent, a.seed),
        ShardCommand::Evaluate(a) => {
            evaluate::part(&Context::with_seeds(&a.suite, a.seeds)?, a.shard)
        }
        ShardCommand::Plan(a) => train::plan(&Context::with_seeds(&a.suite, a.seeds)?),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_staging_names_are_swept() {
        let dir = tempfile::tempdir().unwrap();
        let keep = [
            "part-00000-of-00002",
            "part-00001-of-00002.json",
            "a.tmp-",
            "a.tmp-12x",
        ];
        let sweep = [
            "part-00000-of-00002.tmp-4242",
            "part-00001-of-00002.json.tmp-7",
        ];
        for name in keep.iter().chain(&sweep) {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        std::fs::create_dir(dir.path().join("store-part.tmp-99")).unwrap();
        std::fs::write(dir.path().join("store-part.tmp-99/inner"), b"x").unwrap();
        assert_eq!(sweep_staging(dir.path()).unwrap(), 3);
        let mut left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut want: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
        want.sort();
        assert_eq!(left, want);
        assert_eq!(sweep_staging(&dir.path().join("absent")).unwrap(), 0);
    }
}
