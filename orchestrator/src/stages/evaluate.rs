//! Closed-loop evaluation of the reference rows and every trained agent on the same held-out
//! scenarios, and the results: table, comparison with the published table, figures, report,
//! rollout logs.

use std::path::{Path, PathBuf};

use anyhow::Context;
use eval::{
    aggregate, BootstrapConfig, EpisodeRecord, EvalConfig, Protocol, SdcDriver, SimAgentsChoice,
    StepBackend,
};
use womd::Scenario;

use crate::config::EvalSection;
use crate::policy::CqlPolicy;
use crate::progress;

pub fn eval_config(section: &EvalSection, seed: u64, keep: &[String]) -> EvalConfig {
    EvalConfig {
        sim_agents: if section.sim_agents == "idm" {
            SimAgentsChoice::Idm
        } else {
            SimAgentsChoice::LogReplay
        },
        seed,
        batch_size: section.batch_size,
        keep_rollouts: keep.to_vec(),
        ..EvalConfig::default()
    }
}

/// Evaluates one driver on `backend`; writes its episodes and rollout logs under `out`.
pub fn run_driver(
    out: &Path,
    scenarios: &[Scenario],
    driver: SdcDriver<'_>,
    cfg: &EvalConfig,
    backend: &mut dyn StepBackend,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let name = driver.name();
    let result = eval::evaluate_with(scenarios, driver, cfg, backend)
        .with_context(|| format!("evaluating {name} on the {} backend", backend.name()))?;
    std::fs::create_dir_all(out)?;
    eval::table::write_episodes(&out.join("episodes.csv"), &result.records)?;
    for r in &result.rollouts {
        let stem = &r.scenario_id;
        eval::mcap_log::write_rollout_mcap(&out.join(format!("{stem}.mcap")), r)?;
        let steps = eval::filmstrip::default_steps(r.sim.num_steps, 6);
        eval::filmstrip::write_filmstrip(
            &out.join(format!("{stem}-filmstrip.png")),
            r,
            &steps,
            60.0,
        )?;
    }
    if result.failures() > 0 {
        eprintln!(
            "{name}: {} of {} episodes failed (counted, not dropped)",
            result.failures(),
            scenarios.len()
        );
    }
    Ok(result.records)
}

/// Evaluates a trained agent loaded from its run folder.
pub fn run_agent(
    out: &Path,
    scenarios: &[Scenario],
    agent_name: &str,
    run_dir: &Path,
    cfg: &EvalConfig,
    device: tch::Device,
    backend: &mut dyn StepBackend,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let agent = learn::train::load_agent(run_dir, device)
        .with_context(|| format!("loading {}", run_dir.display()))?;
    let mut policy = CqlPolicy {
        agent,
        name: agent_name.to_string(),
    };
    run_driver(out, scenarios, SdcDriver::Policy(&mut policy), cfg, backend)
}

/// What the report says about the run besides the numbers.
pub struct RunFacts {
    pub header: String,
    /// (agent, training-curves PNG) per agent, first seed.
    pub curves: Vec<(String, PathBuf)>,
}

/// Aggregates all records and writes table.csv, comparison.csv, figures and report.md in `out`.
pub fn write_results(
    out: &Path,
    records: &[EpisodeRecord],
    section: &EvalSection,
    seed: u64,
    published: &Path,
    facts: &RunFacts,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out)?;
    let pb = progress::bar("report", 1);
    let cfg = BootstrapConfig {
        resamples: section.bootstrap_resamples,
        seed,
        ..BootstrapConfig::default()
    };
    let rows = aggregate(records, &cfg);
    eval::table::write_episodes(&out.join("episodes.csv"), records)?;
    eval::table::write_table(&out.join("table.csv"), &rows)?;
    let published_rows = eval::table::read_published(published)
        .with_context(|| format!("reading the published table {}", published.display()))?;
    let comparison = eval::table::compare(&rows, &published_rows);
    eval::table::write_comparison(&out.join("comparison.csv"), &comparison)?;
    let mut figures = Vec::new();
    for protocol in [Protocol::Study, Protocol::Waymax] {
        let p = protocol.name();
        let bars = format!("safety_bars_{p}.png");
        eval::figures::safety_bars(&out.join(&bars), &rows, protocol)?;
        figures.push((format!("Safety ({p} protocol)"), bars));
        let scatter = format!("safety_vs_planning_{p}.png");
        eval::figures::safety_vs_planning(&out.join(&scatter), &rows, protocol)?;
        figures.push((format!("Safety versus planning ({p} protocol)"), scatter));
        let radar = format!("radar_{p}.png");
        eval::figures::radar(&out.join(&radar), &rows, protocol)?;
        figures.push((format!("Radar ({p} protocol)"), radar));
    }
    for (agent, png) in &facts.curves {
        let name = format!("curves_{}.png", crate::stages::train::folder_name(agent));
        std::fs::copy(png, out.join(&name))
            .with_context(|| format!("copying {}", png.display()))?;
        figures.push((format!("Training losses: {agent}"), name));
    }
    eval::report::write_report(
        &out.join("report.md"),
        &facts.header,
        &rows,
        &comparison,
        &figures,
    )?;
    pb.finish_and_clear();
    Ok(())
}
