//! `orchestrator realism`: the realism report of a synthetic corpus against real WOMD
//! records (issue 19): `report.md` (and its `report.html`) and `realism.csv` (the same statistics side by side)
//! and one PNG histogram per distribution. Only corpus-level aggregates are written, never
//! per-scenario values of the real records (the WOMD licence).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use synth::realism::{self, ScenarioStats, SideBySide};

use crate::cli::RealismArgs;

/// Measures every scenario of `files` (files, folders, globs, `name@N`).
fn measure_files(
    files: &[String],
    what: &str,
) -> anyhow::Result<(Vec<PathBuf>, Vec<ScenarioStats>)> {
    let paths = womd::expand_paths(files).with_context(|| format!("resolving the {what} files"))?;
    let mut stats = Vec::new();
    for item in womd::read_scenarios(&paths, womd::ReadOptions::default()) {
        let (_, s) = item.with_context(|| format!("reading the {what} files"))?;
        stats.push(ScenarioStats::of(&s));
    }
    if stats.is_empty() {
        anyhow::bail!("the {what} files {} hold no scenario", files.join(", "));
    }
    Ok((paths, stats))
}

/// The synthetic side: the files of `--synth`, or a corpus generated in memory.
fn synthetic(args: &RealismArgs) -> anyhow::Result<(String, Vec<ScenarioStats>)> {
    if let Some(files) = &args.synth {
        let (paths, stats) = measure_files(files, "synthetic")?;
        return Ok((format!("{} file(s): {}", paths.len(), list(&paths)), stats));
    }
    let cfg = crate::stages::data::synth_config(args.config.as_deref(), args.scenarios, args.seed)?;
    let what = format!(
        "{} scenarios generated in memory, seed {}, config {}",
        cfg.scenarios,
        cfg.seed,
        args.config
            .as_ref()
            .map_or("default".to_string(), |p| p.display().to_string())
    );
    Ok((what, realism::synthetic_stats(&cfg)?))
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Side-by-side bars of one histogram: one group per bin, synthetic and real shares.
fn plot(dir: &Path, h: &SideBySide) -> anyhow::Result<()> {
    let path = dir.join(format!("{}.png", h.name));
    let groups: Vec<(String, Vec<plot::Bar>)> = h
        .edges
        .windows(2)
        .zip(h.synthetic.iter().zip(&h.real))
        .map(|(e, (&s, &r))| {
            let bar = |label: &str, value| plot::Bar {
                label: label.into(),
                value,
                ..plot::Bar::default()
            };
            (
                format!("{}–{}", e[0], e[1]),
                vec![bar("synthetic", s), bar("real WOMD", r)],
            )
        })
        .collect();
    plot::grouped_bars(
        &path,
        &format!("{} [{}]", h.title, h.x_label),
        "share",
        &groups,
        &plot::BarMarks {
            points: "",
            interval: "",
        },
    )?;
    Ok(())
}

pub fn run(args: &RealismArgs) -> anyhow::Result<ExitCode> {
    let (real_paths, real) = measure_files(&args.real, "real")?;
    let (synth_what, synth) = synthetic(args)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let rows = realism::table(&synth, &real);
    let mut figures = Vec::new();
    for h in realism::histograms(&synth, &real) {
        plot(&args.out, &h)?;
        figures.push(format!("![{}]({}.png)\n", h.title, h.name));
    }
    let report = format!(
        "# Realism report\n\n\
         - synthetic: {synth_what}\n\
         - real: {} scenario(s) in {}\n\
         - definitions: docs/synth.md, section \"Realism report\"\n\n\
         {}\n## Figures (share of each corpus per bin)\n\n{}\n",
        real.len(),
        list(&real_paths),
        realism::markdown(&rows),
        figures.join("\n")
    );
    let write = |name: &str, text: &str| {
        let p = args.out.join(name);
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
    };
    write("report.md", &report)?;
    let page = args.out.join("report.html");
    report_page::write_page(&args.out.join("report.md"), &page)
        .with_context(|| format!("writing {}", page.display()))?;
    write("realism.csv", &realism::csv(&rows))?;
    println!("{}", realism::markdown(&rows));
    println!("realism report in {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}
