//! Command-line definitions: one subcommand per stage.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "orchestrator",
    version,
    about = "Data-curated offline RL for motion planning on WOMD: data, simulator, scores, CQL, evaluation"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Summarise WOMD TFRecord files (Scenario or tf.Example): counts per scenario and CRC status.
    Inspect(InspectArgs),
    /// The native simulator's tools.
    #[command(subcommand)]
    Sim(SimCommand),
    /// Generate the synthetic WOMD-format corpus (Scenario TFRecord shards + events.csv).
    Synth(SynthArgs),
    /// Realism report: the same statistics on a synthetic corpus and on real WOMD files, side by side (table + PNG histograms).
    Realism(RealismArgs),
    /// The whole pipeline for all eight agents: data → features → scores → training → evaluation → table.
    RunSuite(RunSuiteArgs),
    /// Train agents under variants of a suite's training schedule and report where closed-loop validation plateaus and how it spreads over seeds.
    ScheduleStudy(ScheduleStudyArgs),
    /// The transition store: runs the pipeline up to featurization for a preset or config, in run-suite's cache.
    Featurize(SuiteArgs),
    /// Criticality scores (with their report): runs the pipeline up to scoring for a preset or config.
    Score(ScoreArgs),
    /// Train one agent and seed as run-suite does, in its cache (the stages before it run when not cached).
    Train(TrainArgs),
    /// Closed-loop evaluation of trained agents (and the reference rows) on held-out scenarios.
    Eval(EvalArgs),
    /// One scenario's episode as a GIF animation and a PNG filmstrip (and MCAP logs): a trained run or a reference driver, others compared side by side.
    Show(ShowArgs),
    /// The same episodes on the native simulator and the real Waymax: per-step pose and metric differences, and each backend's speed.
    Parity(ParityArgs),
    /// One part of a stage, `--shard I/N` (what a cluster task runs; see docs/cluster.md).
    #[command(subcommand)]
    Shard(crate::cluster::ShardCommand),
    /// Merge a stage's parts into the folder a one-machine run writes.
    #[command(subcommand)]
    Merge(crate::cluster::MergeCommand),
}

/// Which simulator steps the episodes, and which Python the Waymax backend embeds.
#[derive(Debug, Args)]
pub struct BackendArgs {
    /// native (the default: the project's simulator) or waymax (the real Waymax through embedded Python).
    #[arg(long, value_enum)]
    pub backend: Option<eval::backend::BackendKind>,
    /// The venv whose packages the Waymax backend's interpreter uses (default: $PY_EVAL_PYTHON, else ./.venv).
    #[arg(long, value_name = "VENV")]
    pub python: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ParityArgs {
    /// WOMD files (Scenario or tf.Example) with the scenarios to compare.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<String>,
    /// Compare this many scenarios drawn by a seeded sample of the sorted ids (default: all).
    #[arg(long)]
    pub episodes: Option<usize>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Who drives the SDC: expert_actions (the log's inverse bicycle actions through the dynamics),
    /// constant_velocity, expert_log (log replay), or a trained agent with --agent.
    #[arg(long, value_enum, default_value_t = eval::ReferenceDriver::ExpertActions)]
    pub driver: eval::ReferenceDriver,
    /// A trained agent as NAME=DIR (overrides --driver).
    #[arg(long, value_name = "NAME=DIR")]
    pub agent: Option<String>,
    /// How the other objects move on both backends: log_replay, or idm (the native `idm`
    /// agents against Waymax's own IDMRoutePolicy).
    #[arg(long, value_enum, default_value_t = eval::SimAgentsChoice::LogReplay)]
    pub sim_agents: eval::SimAgentsChoice,
    /// Episodes per batch (one Waymax compilation per batch shape).
    #[arg(long, default_value_t = 8)]
    pub batch_size: usize,
    /// Output folder: parity_steps.csv, parity_objects.csv, parity.json.
    #[arg(long)]
    pub out: PathBuf,
    /// The venv whose packages the Waymax backend's interpreter uses (default: $PY_EVAL_PYTHON, else ./.venv).
    #[arg(long, value_name = "VENV")]
    pub python: Option<PathBuf>,
    /// auto, cpu or cuda (for --agent).
    #[arg(long, value_enum, default_value_t = learn::device::DeviceChoice::Auto)]
    pub device: learn::device::DeviceChoice,
}

#[derive(Debug, Args)]
pub struct ScoreArgs {
    /// Score families: heuristic, ensemble, rarity, hybrid (the hybrid brings the other three).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        required_unless_present = "all"
    )]
    pub kind: Vec<scoring::ScoreKind>,
    /// Every family.
    #[arg(long)]
    pub all: bool,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// The agent: CQL, CQL+BC, CQL-H, CQL-HS, CQL-E, CQL-ES, CQL-AR or CQL-ARS.
    #[arg(long)]
    pub agent: scoring::Agent,
    /// The training seed (run-suite trains seeds 0..seeds-1 of its config's `seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub suite: SuiteArgs,
}

/// Which suite config and folders a pipeline command uses.
#[derive(Debug, Args)]
pub struct SuiteArgs {
    /// A preset in configs/ (smoke, quick, study-cpu, paper).
    #[arg(long, default_value = "smoke")]
    pub preset: String,
    /// A config file instead of a preset.
    #[arg(long, conflicts_with = "preset")]
    pub config: Option<PathBuf>,
    /// WOMD Scenario files (files, folders, globs, `name@N`); default: the built-in synthetic corpus.
    #[arg(long, num_args = 1..)]
    pub data: Option<Vec<String>>,
    /// Stage outputs (cache) folder; default runs/<name>.
    #[arg(long)]
    pub work_dir: Option<PathBuf>,
    /// Pass over corrupt or truncated records of --data with a located warning (file, record,
    /// byte offset, reason), listed in the report; without it the first one stops the run.
    #[arg(long)]
    pub skip_corrupt: bool,
}

#[derive(Debug, Args)]
pub struct ScheduleStudyArgs {
    #[command(flatten)]
    pub suite: SuiteArgs,
    /// The plan: agents, seeds and variants (patches of the suite's train section).
    #[arg(long)]
    pub plan: PathBuf,
    /// Output folder (default results/schedule-study).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Agent run folders written by training (each holds train.json and final.safetensors),
    /// as NAME=DIR (e.g. CQL-H=runs/smoke/agents-…/CQL-H/seed-0).
    #[arg(long = "agent", value_name = "NAME=DIR")]
    pub agents: Vec<String>,
    /// WOMD Scenario files with the evaluation scenarios.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<String>,
    /// Evaluate this many scenarios drawn by a seeded sample of the sorted ids (default: all).
    #[arg(long)]
    pub episodes: Option<usize>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How the other objects move: log_replay (the study's protocol) or idm.
    #[arg(long, value_enum, default_value_t = eval::SimAgentsChoice::LogReplay)]
    pub sim_agents: eval::SimAgentsChoice,
    /// Scenario ids whose rollouts are written as MCAP logs and PNG filmstrips.
    #[arg(long, num_args = 1..)]
    pub log_episodes: Vec<String>,
    /// Output folder: per-agent episodes, table.csv, comparison.csv, report.md.
    #[arg(long)]
    pub out: PathBuf,
    /// auto, cpu or cuda.
    #[arg(long, value_enum, default_value_t = learn::device::DeviceChoice::Auto)]
    pub device: learn::device::DeviceChoice,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Take the batch size, bootstrap resamples and analysis (baseline, primary endpoint,
    /// α, power) from this preset's `eval` and `analysis` sections (default: batch 64,
    /// 2,000 resamples, the default analysis).
    #[arg(long)]
    pub preset: Option<String>,
    /// The same from a config file.
    #[arg(long, conflicts_with = "preset")]
    pub config: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    /// WOMD Scenario files (files, folders, globs, `name@N`) holding the scenario.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<String>,
    /// The scenario id.
    #[arg(long)]
    pub scenario: String,
    /// Who drives: a trained run as NAME=DIR (a folder with train.json and weights), or
    /// expert_log, constant_velocity or expert_actions.
    #[arg(long, value_name = "NAME=DIR|REFERENCE")]
    pub agent: String,
    /// More drivers of the same scenario, each in a panel of its own beside the first.
    #[arg(long, value_name = "NAME=DIR|REFERENCE")]
    pub compare: Vec<String>,
    /// How the other objects move: log_replay (the study's protocol) or idm.
    #[arg(long, value_enum, default_value_t = eval::SimAgentsChoice::LogReplay)]
    pub sim_agents: eval::SimAgentsChoice,
    /// The synthetic corpus' event labels (default: an events.csv beside the data); an event
    /// scenario's actor is ringed.
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// The GIF to write; the filmstrip goes beside it as <stem>-filmstrip.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Steps in the filmstrip.
    #[arg(long, default_value_t = 6)]
    pub frames: usize,
    /// Side of each panel's map view (pixels).
    #[arg(long, default_value_t = 400)]
    pub size: usize,
    /// Also write each driver's episode as an MCAP log (Foxglove) beside the GIF.
    #[arg(long)]
    pub mcap: bool,
    /// Rows of each policy call: a trained run's episode is the evaluated one when this is the
    /// evaluation's `eval.batch_size` (smoke 32, quick 64).
    #[arg(long, default_value_t = 64)]
    pub batch_size: usize,
    /// A trained run's best closed-loop validation weights instead of its final ones.
    #[arg(long)]
    pub best_validation: bool,
    /// auto, cpu or cuda.
    #[arg(long, value_enum, default_value_t = learn::device::DeviceChoice::Auto)]
    pub device: learn::device::DeviceChoice,
    #[command(flatten)]
    pub backend: BackendArgs,
}

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Files, directories, globs or `name@N` shard specs.
    #[arg(required = true)]
    pub files: Vec<String>,
    /// Print JSON (one document for all files) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Count and report corrupt records and go on, instead of stopping at the first.
    #[arg(long)]
    pub skip_corrupt: bool,
}

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Recompute every expected field of Waymax golden files and compare (exit 1 beyond tolerance).
    CheckGolden(CheckGoldenArgs),
}

#[derive(Debug, Args)]
pub struct CheckGoldenArgs {
    /// Golden JSON files in the documented schema (e.g. ../shared/golden/*.json).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Output folder (created).
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1000)]
    pub scenarios: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A YAML synth config (event mix, families, shard size); --scenarios and --seed override it.
    #[arg(long)]
    pub events: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RealismArgs {
    /// Real WOMD files (Scenario or tf.Example; files, folders, globs, `name@N`).
    #[arg(long, required = true, num_args = 1..)]
    pub real: Vec<String>,
    /// Synthetic corpus files to measure; default: generate --scenarios in memory.
    #[arg(long, num_args = 1..)]
    pub synth: Option<Vec<String>>,
    /// Size of the in-memory synthetic corpus.
    #[arg(long, default_value_t = 500, conflicts_with = "synth")]
    pub scenarios: usize,
    #[arg(long, default_value_t = 0, conflicts_with = "synth")]
    pub seed: u64,
    /// A YAML synth config for the in-memory corpus (default: the built-in defaults).
    #[arg(long, conflicts_with = "synth")]
    pub config: Option<PathBuf>,
    /// Output folder: report.md, realism.csv, one PNG per histogram.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct RunSuiteArgs {
    #[command(flatten)]
    pub suite: SuiteArgs,
    /// Training seeds per agent (overrides the preset).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Results folder; default results/<name>.
    #[arg(long)]
    pub results_dir: Option<PathBuf>,
    /// An extra evaluation set, NAME=FILES (comma-separated files, folders, globs): every run
    /// and the reference rows are evaluated on it too, results in <results>/NAME/ (repeatable;
    /// added to the config's eval_sets).
    #[arg(long = "eval-set", value_name = "NAME=FILES")]
    pub eval_sets: Vec<String>,
    /// `--backend` overrides the config's eval.backend.
    #[command(flatten)]
    pub backend: BackendArgs,
}
