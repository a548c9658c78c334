//! `orchestrator inspect`: what is in a set of WOMD files, and whether their records are intact.

use std::process::ExitCode;

use anyhow::Context;
use womd::{expand_paths, summarize_files, ReadMode, ReadOptions};

use crate::cli::InspectArgs;

pub fn run(args: &InspectArgs) -> anyhow::Result<ExitCode> {
    let paths = expand_paths(&args.files).context("resolving the input files")?;
    let mode = if args.skip_corrupt {
        ReadMode::SkipCorrupt
    } else {
        ReadMode::Strict
    };
    let summaries = summarize_files(
        &paths,
        ReadOptions {
            mode,
            ..ReadOptions::default()
        },
    );
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
    } else {
        for s in &summaries {
            print!("{s}");
        }
    }
    let bad: u64 = summaries.iter().map(|s| s.records_bad).sum();
    let errors = summaries.iter().any(|s| !s.errors.is_empty());
    Ok(if bad > 0 || errors {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
