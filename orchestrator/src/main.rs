//! `orchestrator`: the command-line front end of the pipeline. It parses arguments, runs
//! one stage, prints the error chain and sets the exit code; the work is in the library crates.

mod cli;
mod config;
mod inspect;
mod policy;
mod progress;
mod simcmd;
mod stages;
mod suite;

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

fn main() -> ExitCode {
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
        cli::Command::RunSuite(args) => run_suite(&args),
    }
}

fn synth_cmd(args: &cli::SynthArgs) -> anyhow::Result<ExitCode> {
    let mut cfg = match &args.events {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            synth::SynthConfig::from_yaml_str(&text, path)?
        }
        None => synth::SynthConfig::default(),
    };
    cfg.scenarios = args.scenarios;
    cfg.seed = args.seed;
    cfg.validate()?;
    let summary = stages::data::generate(&cfg, &args.out)?;
    println!("{}", synth::report(&summary));
    std::fs::write(args.out.join("config.yaml"), serde_yaml::to_string(&cfg)?)?;
    Ok(ExitCode::SUCCESS)
}

fn run_suite(args: &cli::RunSuiteArgs) -> anyhow::Result<ExitCode> {
    let mut cfg = match &args.config {
        Some(path) => config::SuiteConfig::from_file(path)?,
        None => config::preset(&args.preset)?,
    };
    if let Some(seeds) = args.seeds {
        cfg.seeds = seeds;
        cfg.validate()?;
    }
    let paths = suite::default_paths(
        &cfg.name,
        args.data.clone(),
        args.work_dir.clone(),
        args.results_dir.clone(),
    );
    suite::run(&cfg, &paths)?;
    Ok(ExitCode::SUCCESS)
}
