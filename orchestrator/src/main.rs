//! `orchestrator`: the command-line front end of the pipeline. It parses arguments, runs
//! one stage, prints the error chain and sets the exit code; the work is in the library crates.

mod backend;
mod cli;
mod cluster;
mod config;
mod convergence;
mod curves;
mod eval_sets;
mod gallery;
mod inspect;
mod parity;
mod policy;
mod progress;
mod realism;
mod schedule;
mod show;
mod simcmd;
mod stages;
mod suite;
mod validation;

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

fn main() -> ExitCode {
    learn::device::reproducible_math();
    learn::device::keep_batch_buffers();
    // Best effort: without it a store of more shards than the soft limit fails to open,
    // with an error that says so.
    let _ = features::store::dataset::raise_open_file_limit();
    let cli = cli::Cli::parse();
    progress::install_interrupt_handler();
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}

fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        cli::Command::Inspect(args) => inspect::run(&args),
        cli::Command::Sim(cli::SimCommand::CheckGolden(args)) => simcmd::check_golden(&args),
        cli::Command::Synth(args) => synth_cmd(&args),
        cli::Command::Realism(args) => realism::run(&args),
        cli::Command::RunSuite(args) => run_suite(&args),
        cli::Command::Eval(args) => eval_cmd(&args),
        cli::Command::Featurize(args) => featurize_cmd(&args),
        cli::Command::Score(args) => score_cmd(&args),
        cli::Command::Train(args) => train_cmd(&args),
        cli::Command::ScheduleStudy(args) => schedule_cmd(&args),
        cli::Command::Parity(args) => parity::run(&args),
        cli::Command::Show(args) => show::run(&args),
        cli::Command::Shard(cmd) => cluster::shard(&cmd),
        cli::Command::Merge(cmd) => cluster::merge(&cmd),
    }
}

/// The suite config a pipeline command names: a file, or a preset in configs/.
fn load_config(args: &cli::SuiteArgs) -> anyhow::Result<config::SuiteConfig> {
    match &args.config {
        Some(path) => config::SuiteConfig::from_file(path),
        None => config::preset(&args.preset),
    }
}

fn schedule_cmd(args: &cli::ScheduleStudyArgs) -> anyhow::Result<ExitCode> {
    let (cfg, paths) = suite_of(&args.suite)?;
    let plan = schedule::StudyPlan::from_file(&args.plan)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from("results/schedule-study"));
    schedule::run(&cfg, &paths, &plan, &out)?;
    Ok(ExitCode::SUCCESS)
}

/// The config and run-suite's folders of a pipeline command.
fn suite_of(args: &cli::SuiteArgs) -> anyhow::Result<(config::SuiteConfig, suite::SuitePaths)> {
    let cfg = load_config(args)?;
    let paths = suite_paths(&cfg.name, args, None);
    Ok((cfg, paths))
}

/// run-suite's folders for suite `name` from the pipeline flags (`--data`, `--work-dir`,
/// `--skip-corrupt`), results in `results` (default results/<name>).
fn suite_paths(
    name: &str,
    args: &cli::SuiteArgs,
    results: Option<std::path::PathBuf>,
) -> suite::SuitePaths {
    let mut paths = suite::default_paths(name, args.data.clone(), args.work_dir.clone(), results);
    paths.skip_corrupt = args.skip_corrupt;
    paths
}

fn featurize_cmd(args: &cli::SuiteArgs) -> anyhow::Result<ExitCode> {
    let (cfg, paths) = suite_of(args)?;
    let store = suite::featurize_only(&cfg, &paths)?;
    println!("transition store in {}", store.display());
    Ok(ExitCode::SUCCESS)
}

fn train_cmd(args: &cli::TrainArgs) -> anyhow::Result<ExitCode> {
    let (cfg, paths) = suite_of(&args.suite)?;
    let dir = suite::train_one(&cfg, &paths, args.agent, args.seed)?;
    println!(
        "trained {} seed {}: {}",
        args.agent,
        args.seed,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn score_cmd(args: &cli::ScoreArgs) -> anyhow::Result<ExitCode> {
    let (cfg, paths) = suite_of(&args.suite)?;
    let kinds: Vec<scoring::ScoreKind> = if args.all {
        vec![scoring::ScoreKind::Hybrid]
    } else {
        args.kind.clone()
    };
    let scores = suite::score_only(&cfg, &paths, &kinds)?;
    println!("scores and report in {}", scores.dir.display());
    Ok(ExitCode::SUCCESS)
}

/// `orchestrator eval`'s episodes per batch and bootstrap resamples without `--preset`.
const DEFAULT_EVAL_BATCH: usize = 64;
const DEFAULT_RESAMPLES: usize = 2000;

fn eval_cmd(args: &cli::EvalArgs) -> anyhow::Result<ExitCode> {
    use stages::evaluate::{eval_config, run_agent, run_driver, write_results, RunFacts};
    let backend_kind = args.backend.backend.unwrap_or_default();
    // First, so a missing Waymax is reported before any data is read.
    let mut backend = backend::make(backend_kind, args.backend.python.as_deref())?;
    let device = learn::device::select(args.device)?;
    let files = womd::expand_paths(&args.data)?;
    let scenarios = stages::data::sample_scenarios(&files, args.episodes, args.seed)?;
    let settings = match (&args.preset, &args.config) {
        (Some(name), _) => Some(config::preset(name)?),
        (None, Some(path)) => Some(config::SuiteConfig::from_file(path)?),
        (None, None) => None,
    };
    let section = config::EvalSection {
        sim_agents: args.sim_agents,
        batch_size: settings
            .as_ref()
            .map_or(DEFAULT_EVAL_BATCH, |c| c.eval.batch_size),
        bootstrap_resamples: settings
            .as_ref()
            .map_or(DEFAULT_RESAMPLES, |c| c.eval.bootstrap_resamples),
        log_episodes: 0,
        sensitivity_sim_agents: None,
        sensitivity_checkpoint: None,
        checkpoint: Default::default(),
        backend: backend_kind,
    };
    backend::record(&args.out, backend.as_ref())?;
    let cfg = eval_config(&section, args.seed, &args.log_episodes);
    let mut records = Vec::new();
    for (driver, folder) in [
        (eval::SdcDriver::ExpertLog, "expert_log"),
        (eval::SdcDriver::ConstantVelocity, "constant_velocity"),
    ] {
        records.extend(run_driver(
            &args.out.join(folder),
            &scenarios,
            driver,
            &cfg,
            backend.as_mut(),
        )?);
    }
    let mut names = std::collections::BTreeSet::new();
    for spec in &args.agents {
        let (name, dir) = spec
            .split_once('=')
            .with_context(|| format!("--agent {spec}: expected NAME=DIR"))?;
        if !names.insert(name) {
            anyhow::bail!("--agent {name} given twice: each evaluated run needs its own name");
        }
        let out = args.out.join(stages::train::folder_name(name));
        records.extend(run_agent(
            &out,
            &scenarios,
            name,
            std::path::Path::new(dir),
            section.checkpoint,
            &cfg,
            device,
            backend.as_mut(),
        )?);
    }
    let analysis = analysis_of(&settings, &section, args.seed)?;
    let eval_ids: Vec<String> = scenarios.iter().map(|s| s.id.clone()).collect();
    let runs: Vec<gallery::GalleryRun> = args
        .agents
        .iter()
        .filter_map(|spec| spec.split_once('='))
        .map(|(agent, dir)| gallery::GalleryRun {
            agent,
            seed: args.seed,
            dir: std::path::Path::new(dir),
        })
        .collect();
    let gallery = gallery::draw(
        &args.out.join("gallery"),
        &gallery::Evaluated {
            records: &records,
            evaluated: &records,
            strata: &eval::Strata::single(),
            eval_ids: &eval_ids,
            runs: &runs,
            section: &section,
            seed: args.seed,
        },
        &mut |ids| {
            Ok(scenarios
                .iter()
                .filter(|s| ids.contains(&s.id))
                .cloned()
                .collect())
        },
        &analysis,
        &settings
            .as_ref()
            .map(|c| c.gallery.clone())
            .unwrap_or_default(),
        device,
        backend.as_mut(),
    );
    let published = suite::default_paths("eval", None, None, None).published;
    let header = format!(
        "# Evaluation\n\n- {} episodes, sim agents {}, seed {}, backend {}; batches of {}, {} bootstrap resamples{}",
        scenarios.len(),
        args.sim_agents,
        args.seed,
        backend.name(),
        section.batch_size,
        section.bootstrap_resamples,
        settings
            .as_ref()
            .map_or(String::new(), |c| format!(" (from config `{}`)", c.name))
    );
    write_results(
        &args.out,
        &records,
        &eval::Strata::single(),
        &analysis,
        &published,
        &RunFacts {
            header,
            curves: Vec::new(),
            sections: vec![("Failure gallery".to_string(), gallery.markdown)],
        },
    )?;
    println!("results in {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// `orchestrator eval`'s analysis: the config's section, else the default one.
fn analysis_of(
    settings: &Option<config::SuiteConfig>,
    section: &config::EvalSection,
    seed: u64,
) -> anyhow::Result<eval::AnalysisConfig> {
    settings
        .as_ref()
        .map_or_else(config::AnalysisSection::default, |c| c.analysis.clone())
        .to_config(section.bootstrap_resamples, seed)
}

fn synth_cmd(args: &cli::SynthArgs) -> anyhow::Result<ExitCode> {
    let cfg = stages::data::synth_config(args.events.as_deref(), args.scenarios, args.seed)?;
    let summary = stages::data::generate(&cfg, &args.out)?;
    println!("{}", synth::report(&summary));
    std::fs::write(args.out.join("config.yaml"), yaml_serde::to_string(&cfg)?)?;
    Ok(ExitCode::SUCCESS)
}

fn run_suite(args: &cli::RunSuiteArgs) -> anyhow::Result<ExitCode> {
    let mut cfg = load_config(&args.suite)?;
    if let Some(seeds) = args.seeds {
        cfg.seeds = seeds;
    }
    if let Some(b) = args.backend.backend {
        cfg.eval.backend = b;
    }
    for spec in &args.eval_sets {
        cfg.eval_sets
            .push(eval_sets::EvalSetConfig::from_flag(spec)?);
    }
    cfg.validate()?;
    let mut paths = suite_paths(&cfg.name, &args.suite, args.results_dir.clone());
    paths.python = args.backend.python.clone();
    suite::run(&cfg, &paths)?;
    Ok(ExitCode::SUCCESS)
}
