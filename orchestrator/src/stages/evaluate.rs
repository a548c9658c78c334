//! Closed-loop evaluation of the reference rows and every trained agent on the same held-out
//! scenarios, and the results: table, comparison with the published table, figures, report,
//! rollout logs.

use std::path::{Path, PathBuf};

use anyhow::Context;
use eval::{EpisodeRecord, EvalConfig, Protocol, SdcDriver, StepBackend};
use womd::Scenario;

use crate::config::{EvalSection, SuiteConfig};
use crate::policy::CqlPolicy;
use crate::progress;
use crate::stages::train::folder_name;
use crate::stages::{json, stable_hash};

/// A trained run to evaluate: agent name, training seed, run folder.
pub type TrainedRun = (&'static str, u64, PathBuf);

/// Every episode record of a finished evaluation stage, lossless (`records.json`).
pub const RECORDS: &str = "records.json";

/// What the records hold; a change makes every cached evaluation run again (2: each record
/// names its failure's cause; 3: by the protocol's own contact test).
const RECORDS_VERSION: &str = "records 3: failure causes by each protocol's contact test";

/// The evaluation stage's key and folder: the store, the eval and train configs, the runs and
/// the backend. The folder is `<work>/eval-<hash>`; `DONE.json` there holds the key.
pub fn eval_stage(
    work: &Path,
    store_key: &str,
    cfg: &SuiteConfig,
    runs: &[TrainedRun],
    backend: &str,
) -> anyhow::Result<(String, PathBuf)> {
    // The sensitivity run is a stage of its own; naming it does not change this one's key.
    let section = EvalSection {
        sensitivity_sim_agents: None,
        sensitivity_checkpoint: None,
        ..cfg.eval.clone()
    };
    let (eval, train) = (json(&section)?, json(&cfg.train)?);
    let root = work.join(format!(
        "eval-{}",
        &stable_hash(&[store_key, &eval, &train])[..12]
    ));
    let run_list: Vec<String> = runs.iter().map(|(a, s, _)| format!("{a}/{s}")).collect();
    let key = stable_hash(&[
        "evaluate",
        RECORDS_VERSION,
        store_key,
        &eval,
        &train,
        &run_list.join(","),
        backend,
    ]);
    Ok((key, root))
}

/// The ids whose rollouts are logged (MCAP, filmstrips): the first `log_episodes` of the
/// evaluation set.
pub fn logged_ids(eval_ids: &std::collections::BTreeSet<String>, n: usize) -> Vec<String> {
    eval_ids.iter().take(n).cloned().collect()
}

/// The reference drivers, in table order, with their folder names.
pub fn references() -> [(SdcDriver<'static>, &'static str); 2] {
    [
        (SdcDriver::ExpertLog, "expert_log"),
        (SdcDriver::ConstantVelocity, "constant_velocity"),
    ]
}

/// The folder of a run's evaluation under the stage folder.
pub fn run_folder(root: &Path, agent: &str, seed: u64) -> PathBuf {
    root.join(folder_name(agent)).join(format!("seed-{seed}"))
}

/// Evaluates the references and every run on `scenarios`, each driver's outputs in its
/// folder under `root`; returns the records in table order (drivers, then scenario id).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_all(
    root: &Path,
    scenarios: &[Scenario],
    runs: &[TrainedRun],
    section: &EvalSection,
    keep: &[String],
    device: tch::Device,
    backend: &mut dyn StepBackend,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let mut records = Vec::new();
    let pb = progress::bar("evaluate", (2 + runs.len()) as u64);
    for (driver, folder) in references() {
        pb.set_message(folder);
        records.extend(run_driver(
            &root.join(folder),
            scenarios,
            driver,
            &eval_config(section, 0, keep),
            backend,
        )?);
        pb.inc(1);
    }
    for (name, seed, dir) in runs {
        pb.set_message(format!("{name} seed {seed}"));
        records.extend(run_agent(
            &run_folder(root, name, *seed),
            scenarios,
            name,
            dir,
            section.checkpoint,
            &eval_config(section, *seed, keep),
            device,
            backend,
        )?);
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(records)
}

pub fn write_records(path: &Path, records: &[EpisodeRecord]) -> anyhow::Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_vec(records)?)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

pub fn read_records(path: &Path) -> anyhow::Result<Vec<EpisodeRecord>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("parsing {}", path.display()))
}

pub fn eval_config(section: &EvalSection, seed: u64, keep: &[String]) -> EvalConfig {
    EvalConfig {
        sim_agents: section.sim_agents,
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
    let mut result = eval::evaluate_with(scenarios, driver, cfg, backend)
        .with_context(|| format!("evaluating {name} on the {} backend", backend.name()))?;
    // One canonical order (by scenario, protocols as evaluated), whatever the batches were.
    result
        .records
        .sort_by(|a, b| a.scenario_id.cmp(&b.scenario_id));
    std::fs::create_dir_all(out)?;
    eval::table::write_episodes(
        &out.join("episodes.csv"),
        &result.records,
        &eval::Strata::single(),
    )?;
    for r in &result.rollouts {
        let stem = &r.scenario_id;
        eval::mcap_log::write_rollout_mcap(&out.join(format!("{stem}.mcap")), r)?;
        let panel = render::Panel {
            rollout: r,
            label: &name,
        };
        let mut episode = render::Episode::new(&[panel], None, render::Options::default())?;
        let steps = render::default_steps(r.sim.num_steps, 6);
        render::write_filmstrip(
            &out.join(format!("{stem}-filmstrip.png")),
            &mut episode,
            &steps,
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

/// Evaluates the `checkpoint` weights of a trained agent loaded from its run folder.
#[allow(clippy::too_many_arguments)]
pub fn run_agent(
    out: &Path,
    scenarios: &[Scenario],
    agent_name: &str,
    run_dir: &Path,
    checkpoint: learn::train::Checkpoint,
    cfg: &EvalConfig,
    device: tch::Device,
    backend: &mut dyn StepBackend,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let agent = learn::train::load_checkpoint(run_dir, checkpoint, device)
        .with_context(|| format!("loading {}", run_dir.display()))?;
    let mut policy = CqlPolicy::new(agent, agent_name);
    run_driver(out, scenarios, SdcDriver::Policy(&mut policy), cfg, backend)
}

/// What the report says about the run besides the numbers.
pub struct RunFacts {
    pub header: String,
    /// Every agent's training runs, drawn one figure per agent (one line per seed).
    pub curves: Vec<crate::curves::AgentRuns>,
    /// Sections (title, markdown) after the paired effects.
    pub sections: Vec<(String, String)>,
}

/// Analyses all records and writes episodes.csv, table.csv, summary.csv, effects.csv,
/// comparison.csv, figures and report.md in `out`; returns the analysis.
pub fn write_results(
    out: &Path,
    records: &[EpisodeRecord],
    strata: &eval::Strata,
    analysis: &eval::AnalysisConfig,
    published: &Path,
    facts: &RunFacts,
) -> anyhow::Result<eval::Analysis> {
    std::fs::create_dir_all(out)?;
    let pb = progress::bar("report", 1);
    let an = eval::Analysis::run(records, strata, analysis);
    let rows = eval::aggregate::rows(&an);
    eval::table::write_episodes(&out.join("episodes.csv"), records, strata)?;
    eval::table::write_table(&out.join("table.csv"), &rows)?;
    eval::effects::write_summary(&out.join("summary.csv"), &an)?;
    let published_rows = eval::table::read_published(published)
        .with_context(|| format!("reading the published table {}", published.display()))?;
    eval::effects::write_effects(&out.join("effects.csv"), &an, &published_rows)?;
    let comparison = eval::table::compare(&rows, &published_rows);
    eval::table::write_comparison(&out.join("comparison.csv"), &comparison)?;
    let whole = strata.slot_name(0).to_string();
    let whole_rows: Vec<eval::AggregateRow> = rows
        .iter()
        .filter(|r| r.stratum == whole)
        .cloned()
        .collect();
    let mut figures = Vec::new();
    for protocol in [Protocol::Study, Protocol::Waymax] {
        let p = protocol.name();
        let bars = format!("safety_bars_{p}.png");
        eval::figures::safety_bars(&out.join(&bars), &whole_rows, protocol)?;
        figures.push((format!("Safety ({p} protocol; points: seeds)"), bars));
        let scatter = format!("safety_vs_planning_{p}.png");
        eval::figures::safety_vs_planning(&out.join(&scatter), &whole_rows, protocol)?;
        figures.push((format!("Safety versus planning ({p} protocol)"), scatter));
        let radar = format!("radar_{p}.png");
        eval::figures::radar(&out.join(&radar), &whole_rows, protocol)?;
        figures.push((format!("Radar ({p} protocol)"), radar));
    }
    figures.extend(evidence_figures(out, &an)?);
    for runs in &facts.curves {
        let name = crate::curves::draw(out, runs)?;
        figures.push((
            format!(
                "Training curves: {} (losses and closed-loop validation; one line per seed)",
                runs.agent
            ),
            name,
        ));
    }
    let strata_slots = (0..strata.slots())
        .map(|k| strata.slot_name(k).to_string())
        .collect();
    let parts = eval::report::ReportParts {
        strata: strata_slots,
        sections: vec![
            (
                format!("Paired effects against {}", analysis.baseline),
                eval::effects::effects_markdown(&an, &published_rows),
            ),
            (
                "Agreement with the published ordering".to_string(),
                eval::effects::rank_markdown(&an, &published_rows),
            ),
            (
                "Why episodes fail (`waymax` protocol)".to_string(),
                eval::cause::breakdown_markdown(records, Protocol::Waymax),
            ),
            (
                "Which off-road clause fires".to_string(),
                eval::offroad_clauses::clause_markdown(&eval::offroad_clauses::clause_rows(
                    records,
                )),
            ),
        ]
        .into_iter()
        .chain(facts.sections.iter().cloned())
        .collect(),
        findings: eval::effects::findings_markdown(&an),
        figures,
    };
    let report = out.join("report.md");
    eval::report::write_report(&report, &facts.header, &rows, &comparison, &parts)?;
    let page = out.join("report.html");
    report_page::write_page(&report, &page)
        .with_context(|| format!("writing {}", page.display()))?;
    pb.finish_and_clear();
    Ok(an)
}

/// The forest plot of the primary endpoint's paired effects (every stratum) and its
/// performance profile over seeds (the whole evaluation).
fn evidence_figures(out: &Path, an: &eval::Analysis) -> anyhow::Result<Vec<(String, String)>> {
    let cfg = &an.config;
    let Some(pa) = an.protocol(cfg.primary_protocol) else {
        return Ok(Vec::new());
    };
    let o = cfg.primary;
    let unit = if o.is_rate() { " (pp)" } else { "" };
    let rows: Vec<eval::figures::ForestRow> = pa
        .effects
        .iter()
        .filter(|e| e.outcome == o)
        .filter_map(|e| {
            let (d, iv) = (e.delta.value?, e.delta.interval?);
            Some(eval::figures::ForestRow {
                label: e.agent.clone(),
                group: format!("stratum {}", an.strata.slot_name(e.slot)),
                delta: d,
                lo: iv.lo,
                hi: iv.hi,
            })
        })
        .collect();
    let mut figures = Vec::new();
    if !rows.is_empty() {
        let forest = "effects_forest.png".to_string();
        eval::figures::forest_plot(
            &out.join(&forest),
            &format!(
                "{} − {}, {} protocol",
                o.label(),
                cfg.baseline,
                cfg.primary_protocol.name()
            ),
            &format!("Δ {}{unit}, 95 % hierarchical bootstrap", o.label()),
            &rows,
        )?;
        figures.push((
            format!("Paired effects against {} (forest plot)", cfg.baseline),
            forest,
        ));
    }
    let curves: Vec<eval::figures::ProfileCurve> = eval::effects::per_seed_primary(pa, o)
        .into_iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(agent, values)| eval::figures::ProfileCurve { agent, values })
        .collect();
    if !curves.is_empty() {
        let profile = "performance_profile.png".to_string();
        eval::figures::performance_profile(
            &out.join(&profile),
            &format!(
                "Fraction of runs with {} ≤ x ({} protocol)",
                o.label(),
                cfg.primary_protocol.name()
            ),
            o.label(),
            &curves,
            Some(eval::figures::BandConfig {
                resamples: cfg.resamples,
                seed: cfg.seed,
                level: cfg.level,
            }),
        )?;
        figures.push(("Performance profile over seeds".to_string(), profile));
    }
    Ok(figures)
}
