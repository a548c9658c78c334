//! `orchestrator run-suite`: synth (when no data is given) → parse → featurize → score → train
//! the eight agents → evaluate → report. Every stage caches its output under the run folder,
//! keyed by its inputs and config, so a re-run skips finished work and a killed run resumes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;

use crate::config::SuiteConfig;
use crate::stages::data::{load_scenarios, synth_shards, synth_stage, Index};
use crate::stages::evaluate::{
    eval_stage, evaluate_all, logged_ids, read_records, write_records, write_results, RunFacts,
    RECORDS,
};
use crate::stages::featurize::{featurize_stage, store_key};
use crate::stages::score::{score_stage, ScoreInputs, Scores};
use crate::stages::train::{train_all, Agent, TrainSources};
use crate::stages::{is_done, mark_done};

/// Where a suite reads and writes.
pub struct SuitePaths {
    /// Input files (`None`: the built-in synthetic corpus).
    pub data: Option<Vec<String>>,
    /// Stage outputs (the cache).
    pub work: PathBuf,
    /// Where `table.csv`, `comparison.csv` and `report.md` go.
    pub results: PathBuf,
    /// The published table to compare with.
    pub published: PathBuf,
    /// The venv of the Waymax backend's interpreter (`--python`), when eval.backend is waymax.
    pub python: Option<PathBuf>,
    /// Pass over corrupt or truncated input records (`--skip-corrupt`) instead of refusing.
    pub skip_corrupt: bool,
}

/// The commit this binary was built from (`build.rs`), not the checkout it runs in.
fn git_revision() -> &'static str {
    env!("ORCHESTRATOR_GIT_REVISION")
}

/// The stages every command shares: data, index and split, store.
struct Prepared {
    index: Index,
    events_csv: Option<PathBuf>,
    /// The strata of the evaluation scenarios from the corpus' labels; `None` on data
    /// without labels (they come from the scores, [`score_strata`]).
    strata: Option<eval::Strata>,
    store_dir: PathBuf,
    ds: features::store::Dataset,
}

/// Generates the separate evaluation corpus and points the index's evaluation set at it;
/// returns its `events.csv`.
fn attach_eval_corpus(
    cfg: &SuiteConfig,
    paths: &SuitePaths,
    index: &mut Index,
) -> anyhow::Result<Option<PathBuf>> {
    let Some(ec) = &cfg.eval_corpus else {
        return Ok(None);
    };
    if paths.data.is_some() {
        anyhow::bail!(
            "config: eval_corpus generates a synthetic evaluation corpus and applies to the built-in \
             corpus only; remove it to evaluate on the split of --data"
        );
    }
    let dir = synth_stage(&paths.work, &ec.synth_config(&cfg.synth))?;
    let events_csv = dir.join("events.csv");
    let table = scoring::events::EventTable::read(&events_csv)?;
    let events = table.iter().filter(|(_, l)| l.is_event()).count();
    if events < ec.min_event_scenarios {
        anyhow::bail!(
            "the evaluation corpus holds {events} event scenarios, fewer than eval_corpus.min_event_scenarios = {}: \
             raise eval_corpus.scenarios or event_share",
            ec.min_event_scenarios
        );
    }
    let ids = table.iter().map(|(id, _)| id.to_string()).collect();
    index.use_eval_corpus(synth_shards(&dir)?, ids)?;
    Ok(Some(events_csv))
}

/// The strata of the evaluation: event / mundane from the generator's labels (weighted by the
/// training corpus' event share); `None` on data without labels.
fn evaluation_strata(
    train_events: Option<&Path>,
    eval_events: Option<&Path>,
) -> anyhow::Result<Option<eval::Strata>> {
    let Some(train_path) = train_events else {
        return Ok(None);
    };
    let train = scoring::events::EventTable::read(train_path)?;
    let labelled = match eval_events {
        Some(p) => scoring::events::EventTable::read(p)?,
        None => train.clone(),
    };
    let source = format!(
        "the generator's event labels; totals weighted by the training corpus' event share ({:.1} %)",
        100.0 * train.event_share()
    );
    Ok(Some(eval::Strata::from_events(
        labelled
            .iter()
            .map(|(id, l)| (id, l.event.as_str(), l.map_family.as_str())),
        train.event_share(),
        &source,
    )))
}

/// Share of the training scenarios above the cut that makes an evaluation scenario "critical".
const CRITICAL_TOP_SHARE: f64 = 0.1;

/// The strata of an evaluation on data without labels: an evaluation scenario is critical
/// when its heuristic scenario score (CQL-HS, a pure function of its log) reaches the top
/// decile of the training scenarios' scores; the scorer's cut is fitted on training
/// scenarios only, and the prevalence is the training share above it.
fn score_strata(cfg: &SuiteConfig, scores: &Scores, index: &Index) -> anyhow::Result<eval::Strata> {
    let scenarios = load_scenarios(index.eval_files(), &index.eval, index.read_options())?;
    score_strata_of(cfg, scores, &scenarios)
}

/// [`score_strata`] of any evaluation scenarios (an evaluation set's).
pub fn score_strata_of(
    cfg: &SuiteConfig,
    scores: &Scores,
    scenarios: &[womd::Scenario],
) -> anyhow::Result<eval::Strata> {
    let path = scores.path(scoring::ScoreKind::Heuristic, scoring::Level::Scenario);
    let (_, train) = scoring::read_scenario_scores(&path, None).with_context(|| {
        format!(
            "reading the training scenarios' heuristic scores {}",
            path.display()
        )
    })?;
    let train: Vec<f64> = train.values().map(|&v| v as f64).collect();
    let mut eval_scores = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        let h = scoring::heuristic::score_scenario(s, &cfg.scoring.heuristic)
            .with_context(|| format!("scoring evaluation scenario {}", s.id))?;
        eval_scores.push((s.id.clone(), h.scenario_score));
    }
    Ok(eval::Strata::from_training_cut(
        &train,
        eval_scores.iter().map(|(id, v)| (id.as_str(), *v)),
        CRITICAL_TOP_SHARE,
        "the heuristic scenario score (CQL-HS)",
    ))
}

fn prepare(cfg: &SuiteConfig, paths: &SuitePaths) -> anyhow::Result<Prepared> {
    std::fs::create_dir_all(&paths.work)
        .with_context(|| format!("creating {}", paths.work.display()))?;
    let work = &paths.work;
    let (files, events_csv) = match &paths.data {
        Some(specs) => (womd::expand_paths(specs)?, None),
        None => {
            let dir = synth_stage(work, &cfg.synth)?;
            (synth_shards(&dir)?, Some(dir.join("events.csv")))
        }
    };
    let mut index = Index::build(&files, &cfg.split, cfg.seed, paths.skip_corrupt)?;
    if !index.skipped.is_empty() {
        println!(
            "input: {} corrupt record(s) skipped (--skip-corrupt); every later stage reads past them",
            index.skipped.len()
        );
    }
    let eval_events = attach_eval_corpus(cfg, paths, &mut index)?;
    let strata = evaluation_strata(events_csv.as_deref(), eval_events.as_deref())?;
    println!(
        "scenarios: {} ({} train, {} validation, {} evaluation)",
        index.ids.len(),
        index.train.len(),
        index.validation.len(),
        index.eval.len()
    );
    let (store_dir, ds) = featurize_stage(work, &index, &cfg.featurize)?;
    Ok(Prepared {
        index,
        events_csv,
        strata,
        store_dir,
        ds,
    })
}

/// The pipeline up to the transition store (`orchestrator featurize`); returns its folder.
pub fn featurize_only(cfg: &SuiteConfig, paths: &SuitePaths) -> anyhow::Result<PathBuf> {
    Ok(prepare(cfg, paths)?.store_dir)
}

/// One agent and seed, trained as `run-suite` trains it and into the same cache folder
/// (`orchestrator train`); returns the run folder.
pub fn train_one(
    cfg: &SuiteConfig,
    paths: &SuitePaths,
    agent: Agent,
    seed: u64,
) -> anyhow::Result<PathBuf> {
    let device = learn::device::select(cfg.train.device)?;
    let setup = prepare_training(cfg, paths, device)?;
    let data = setup.sources.data();
    crate::stages::train::train_one(&paths.work, &data, &cfg.train, agent, seed, device)
}

/// The pipeline up to the scores of `kinds` (`orchestrator score`).
pub fn score_only(
    cfg: &SuiteConfig,
    paths: &SuitePaths,
    kinds: &[scoring::ScoreKind],
) -> anyhow::Result<Scores> {
    let device = learn::device::select(cfg.train.device)?;
    let p = prepare(cfg, paths)?;
    let store_key = store_key(&p.store_dir);
    let inputs = ScoreInputs::for_suite(
        cfg,
        &paths.work,
        &store_key,
        &p.ds,
        &p.index,
        p.events_csv.as_deref(),
        device,
    );
    score_stage(&inputs, kinds)
}

/// Everything training needs, from the cached stages up to the scores: the data, its split,
/// the store, the scores, and the closed-loop validator.
pub struct TrainingSetup {
    pub index: Index,
    /// The strata of the evaluation from the corpus' labels (`None` on data without them).
    pub strata: Option<eval::Strata>,
    pub sources: TrainSources,
    /// How the closed-loop validation runs, in words, for reports.
    pub closed_loop_line: String,
}

/// Runs (or finds cached) the stages up to the scores and builds the validator.
pub fn prepare_training(
    cfg: &SuiteConfig,
    paths: &SuitePaths,
    device: tch::Device,
) -> anyhow::Result<TrainingSetup> {
    let Prepared {
        index,
        events_csv,
        strata,
        store_dir,
        ds,
    } = prepare(cfg, paths)?;
    let sources = TrainSources::build(
        cfg,
        &paths.work,
        &store_dir,
        ds,
        &index,
        events_csv.as_deref(),
        device,
    )?;
    let closed_loop_line = match &sources.closed_loop {
        Some(v) => format!(
            "{} validation scenarios every {} updates",
            v.rollouts(),
            cfg.train.validate_every
        ),
        None => "off".to_string(),
    };
    println!("closed-loop validation: {closed_loop_line}");
    Ok(TrainingSetup {
        index,
        strata,
        sources,
        closed_loop_line,
    })
}

pub fn run(cfg: &SuiteConfig, paths: &SuitePaths) -> anyhow::Result<()> {
    let started = Instant::now();
    let device = learn::device::select(cfg.train.device)?;
    // Before any stage: a missing Waymax should not surface after hours of training.
    let mut backend = crate::backend::make(cfg.eval.backend, paths.python.as_deref())?;
    let work = &paths.work;
    let setup = prepare_training(cfg, paths, device)?;
    let TrainingSetup {
        index,
        sources,
        closed_loop_line,
        ..
    } = &setup;
    let (store_key, scores) = (&sources.store_key, &sources.scores);
    let strata = match setup.strata.clone() {
        Some(s) => s,
        None => score_strata(cfg, scores, index)?,
    };
    let seeds = cfg.seed_list();
    let data = sources.data();
    let runs = train_all(work, &data, &cfg.train, &seeds, device)?;

    let keep = logged_ids(&index.eval, cfg.eval.log_episodes);
    let mut evaluate = |cfg: &SuiteConfig| -> anyhow::Result<Vec<eval::EpisodeRecord>> {
        let (eval_key, eval_root) = eval_stage(work, store_key, cfg, &runs, backend.name())?;
        if is_done(&eval_root, &eval_key) {
            // Evaluated before, or in parts on a cluster and merged (`merge evaluate`).
            return read_records(&eval_root.join(RECORDS));
        }
        let eval_scenarios = load_scenarios(index.eval_files(), &index.eval, index.read_options())?;
        let records = evaluate_all(
            &eval_root,
            &eval_scenarios,
            &runs,
            &cfg.eval,
            &keep,
            device,
            backend.as_mut(),
        )?;
        write_records(&eval_root.join(RECORDS), &records)?;
        mark_done(&eval_root, &eval_key, &cfg.eval)?;
        Ok(records)
    };
    let records = evaluate(cfg)?;
    let analysis = cfg
        .analysis
        .to_config(cfg.eval.bootstrap_resamples, cfg.seed)?;
    // The same agents evaluated otherwise (other sim agents, other checkpoint): each its own
    // results folder, and its primary effects in the main report.
    let mut sections = Vec::new();
    for (folder, what, other) in sensitivity_configs(cfg) {
        let recs = evaluate(&other)?;
        let an = write_results(
            &paths.results.join(&folder),
            &recs,
            &strata,
            &analysis,
            &paths.published,
            &RunFacts {
                header: format!(
                    "# Results: run `{}`, sensitivity: {what}\n\n- the agents, scenarios and strata of `../report.md`",
                    cfg.name
                ),
                curves: Vec::new(),
                sections: Vec::new(),
            },
        )?;
        let published_rows = eval::table::read_published(&paths.published)?;
        sections.push((
            format!("Sensitivity: {what}"),
            format!(
                "The same trained agents on the same scenarios, {what}; full results in \
                 [`{folder}/report.md`]({folder}/report.md).\n\n{}",
                eval::effects::effects_markdown(&an, &published_rows)
            ),
        ));
    }

    let eval_ids: Vec<String> = index.eval.iter().cloned().collect();
    let gallery_runs = crate::gallery::GalleryRun::of_runs(&runs);
    let gallery = crate::gallery::draw(
        &paths.results.join("gallery"),
        &crate::gallery::Evaluated {
            records: &records,
            evaluated: &records,
            strata: &strata,
            eval_ids: &eval_ids,
            runs: &gallery_runs,
            section: &cfg.eval,
            seed: 0,
        },
        &mut |ids| load_scenarios(index.eval_files(), ids, index.read_options()),
        &analysis,
        &cfg.gallery,
        device,
        backend.as_mut(),
    );
    println!(
        "gallery: {} entries, {:.1} MB in {}",
        gallery.entries,
        gallery.bytes as f64 / 1e6,
        paths.results.join("gallery").display()
    );

    let mut set_lines = Vec::new();
    for set in &cfg.eval_sets {
        let files = match crate::eval_sets::resolve(set)? {
            crate::eval_sets::Resolved::Files(f) => f,
            crate::eval_sets::Resolved::Skipped(line) => {
                println!("{line}");
                set_lines.push(format!("- {line}"));
                continue;
            }
        };
        let inputs = SetInputs {
            cfg,
            paths,
            index,
            store_key,
            scores,
            analysis: &analysis,
            runs: &runs,
            device,
        };
        let opening = match evaluate_set(set, &files, &inputs, backend.as_mut()) {
            Ok(o) => o,
            Err(e) => {
                eprintln!("warning: evaluation set {} failed: {e:#}", set.name);
                set_lines.push(format!(
                    "- **evaluation set `{}` could not be evaluated**: {e:#}",
                    set.name
                ));
                continue;
            }
        };
        set_lines.push(format!(
            "\n### Evaluation set `{0}` ([`{0}/report.md`]({0}/report.md))\n\n{opening}",
            set.name
        ));
    }

    let curves = crate::curves::by_agent(&runs);
    if let Some(v) = &sources.closed_loop {
        let rows = crate::convergence::of_agents(&curves, cfg.train.cql.steps, v.rollouts())?;
        sections.push((
            "Convergence and seed stability (closed-loop validation)".to_string(),
            crate::convergence::section(&rows, v.rollouts()),
        ));
    }
    sections.push(("Failure gallery".to_string(), gallery.markdown));
    let strata_line = if strata.is_stratified() {
        let counts: Vec<String> = strata
            .names
            .iter()
            .enumerate()
            .map(|(h, n)| {
                let k = index
                    .eval
                    .iter()
                    .filter(|id| strata.stratum_of(id) == h)
                    .count();
                format!("{k} {n}")
            })
            .collect();
        format!(
            "\n- evaluation strata: {} scenarios ({}); source: {}{}",
            index.eval.len(),
            counts.join(", "),
            strata.source,
            if index.eval_files.is_empty() {
                ""
            } else {
                "; a separate evaluation corpus (`eval_corpus` in the config)"
            }
        )
    } else {
        String::new()
    };
    let header = format!(
        "# Results: run `{}`\n\n- preset `{}`, seed {}, {} seed(s) per agent; data: {}\n- scenarios: {} train, {} validation, {} evaluation episodes; sim agents: {}; backend: {}; closed-loop validation during training: {}\n- device: {}; built from git revision {}; wall time {:.1} min on this machine ({} CPU threads)\n- stage outputs: `{}`; resolved config: `config.yaml` beside this report",
        cfg.name,
        cfg.name,
        cfg.seed,
        cfg.seeds,
        paths.data.as_ref().map_or("built-in synthetic corpus".to_string(), |d| d.join(" ")),
        index.train.len(),
        index.validation.len(),
        index.eval.len(),
        cfg.eval.sim_agents,
        backend.name(),
        closed_loop_line,
        learn::device::describe(device),
        git_revision(),
        started.elapsed().as_secs_f64() / 60.0,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        work.display(),
    ) + &strata_line
        + &skipped_line(&index.skipped)
        + &if set_lines.is_empty() {
            String::new()
        } else {
            format!(
                "\n\n## Evaluation sets: against constant velocity and the logged driver\n\n{}",
                set_lines.join("\n")
            )
        };
    write_results(
        &paths.results,
        &records,
        &strata,
        &analysis,
        &paths.published,
        &RunFacts {
            header,
            curves,
            sections,
        },
    )?;
    std::fs::write(
        paths.results.join("config.yaml"),
        yaml_serde::to_string(cfg)?,
    )?;
    crate::backend::record(&paths.results, backend.as_ref())?;
    write_skipped(&paths.results, &index.skipped)?;
    println!(
        "results in {0}; look first at {0}/report.html (open it in a browser) and the failure \
         gallery {0}/gallery/README.md",
        paths.results.display()
    );
    Ok(())
}

/// What an evaluation set's stage reads from the run.
struct SetInputs<'a> {
    cfg: &'a SuiteConfig,
    paths: &'a SuitePaths,
    index: &'a Index,
    store_key: &'a str,
    scores: &'a Scores,
    analysis: &'a eval::AnalysisConfig,
    runs: &'a [crate::stages::evaluate::TrainedRun],
    device: tch::Device,
}

/// Evaluates the references and every run on one evaluation set (cached like the main
/// evaluation), applies the data checks, and writes its results, report and gallery under
/// `<results>/<set>/`; returns its report's opening section.
fn evaluate_set(
    set: &crate::eval_sets::EvalSetConfig,
    files: &[PathBuf],
    inputs: &SetInputs,
    backend: &mut dyn eval::StepBackend,
) -> anyhow::Result<String> {
    use crate::eval_sets as sets;
    let SetInputs {
        cfg,
        paths,
        index,
        store_key,
        scores,
        analysis,
        runs,
        device,
    } = *inputs;
    let opts = index.read_options();
    let ids: BTreeSet<String> = crate::stages::data::scenario_ids(files, opts)
        .with_context(|| format!("evaluation set {}", set.name))?
        .0
        .into_keys()
        .collect();
    if ids.is_empty() {
        anyhow::bail!(
            "evaluation set {}: {} holds no scenario",
            set.name,
            set.data.join(" ")
        );
    }
    let scenarios = load_scenarios(files, &ids, opts)?;
    // Path and size of each file: records of files replaced in place are not reused.
    let file_list: Vec<String> = files
        .iter()
        .map(|f| {
            format!(
                "{}:{}",
                f.display(),
                std::fs::metadata(f).map_or(0, |m| m.len())
            )
        })
        .collect();
    let id_list: Vec<&str> = ids.iter().map(String::as_str).collect();
    let (main_key, main_root) = eval_stage(&paths.work, store_key, cfg, runs, backend.name())?;
    let key = crate::stages::stable_hash(&[
        "evaluation set",
        &main_key,
        &set.name,
        &file_list.join(","),
        &id_list.join(","),
    ]);
    let root = main_root.with_file_name(format!(
        "{}-set-{}-{}",
        main_root
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        set.name,
        &key[..8]
    ));
    let mut records: Vec<eval::EpisodeRecord> = if is_done(&root, &key) {
        read_records(&root.join(RECORDS))?
    } else {
        println!("evaluation set {}: {} scenes", set.name, scenarios.len());
        let records = evaluate_all(&root, &scenarios, runs, &cfg.eval, &[], device, backend)?;
        write_records(&root.join(RECORDS), &records)?;
        mark_done(&root, &key, &set)?;
        records
    };
    let mut checks = sets::DataChecks {
        no_road_edges: scenarios
            .iter()
            .filter(|s| !sets::has_road_edges(s))
            .map(|s| s.id.clone())
            .collect(),
        in_training: ids
            .iter()
            .filter(|id| index.train.contains(*id) || index.validation.contains(*id))
            .count(),
        ..Default::default()
    };
    // The gallery re-steps episodes and compares them with the records as evaluated.
    let evaluated = records.clone();
    sets::undefine_offroad(
        &mut records,
        &checks.no_road_edges.iter().cloned().collect(),
    );
    sets::logged_driver_notes(&records, &mut checks);
    let strata = sets::own_shares(score_strata_of(cfg, scores, &scenarios)?, &ids);
    let opening = sets::against_references_markdown(&records, &strata, analysis);
    let out = paths.results.join(&set.name);

    let eval_ids: Vec<String> = ids.iter().cloned().collect();
    let gallery_runs = crate::gallery::GalleryRun::of_runs(runs);
    let gallery_dir = out.join("gallery");
    let gallery = crate::gallery::draw(
        &gallery_dir,
        &crate::gallery::Evaluated {
            records: &records,
            evaluated: &evaluated,
            strata: &strata,
            eval_ids: &eval_ids,
            runs: &gallery_runs,
            section: &cfg.eval,
            seed: 0,
        },
        &mut |want| {
            Ok(scenarios
                .iter()
                .filter(|s| want.contains(&s.id))
                .cloned()
                .collect())
        },
        analysis,
        &cfg.gallery,
        device,
        backend,
    );
    // An evaluation set is the user's data (real WOMD scenes are licensed): its pictures are
    // never committed by accident.
    std::fs::create_dir_all(&gallery_dir)
        .with_context(|| format!("creating {}", gallery_dir.display()))?;
    std::fs::write(
        gallery_dir.join(".gitignore"),
        "# pictures of an evaluation set's scenes: not for the repository\n*\n",
    )
    .with_context(|| format!("writing {}/.gitignore", gallery_dir.display()))?;

    let header = format!(
        "# Results: run `{}`, evaluation set `{}`\n\n- {} scenes from {}; the trained runs and reference rows of \
         `../report.md`, evaluated as the main evaluation (sim agents {}, backend {})\n- strata: {}\n{}\n\
         ## Against constant velocity and the logged driver\n\n{opening}",
        cfg.name,
        set.name,
        scenarios.len(),
        set.data.join(" "),
        cfg.eval.sim_agents,
        backend.name(),
        strata.source,
        sets::checks_markdown(&checks, scenarios.len()),
    );
    write_results(
        &out,
        &records,
        &strata,
        analysis,
        &paths.published,
        &RunFacts {
            header,
            curves: Vec::new(),
            sections: vec![("Failure gallery".to_string(), gallery.markdown)],
        },
    )?;
    Ok(format!(
        "{}\n{opening}",
        sets::checks_markdown(&checks, scenarios.len())
    ))
}

/// The report header's line on input records `--skip-corrupt` passed over (none: no line).
fn skipped_line(skipped: &[crate::stages::data::SkippedRecord]) -> String {
    if skipped.is_empty() {
        return String::new();
    }
    let files: BTreeSet<&Path> = skipped.iter().map(|s| s.file.as_path()).collect();
    let truncated = skipped.iter().filter(|s| s.ends_file).count();
    format!(
        "\n- input: **{} corrupt record(s) skipped** in {} file(s) (`--skip-corrupt`; {} of them ended their file's reading), each in `skipped_records.csv`: {}",
        skipped.len(),
        files.len(),
        truncated,
        skipped
            .iter()
            .take(5)
            .map(|s| s.error.as_str())
            .collect::<Vec<_>>()
            .join("; ")
            + if skipped.len() > 5 { "; …" } else { "" }
    )
}

/// `skipped_records.csv` beside the results: one row per skipped record (file, whether it
/// ended the file's reading, the located error). Written empty of rows on a clean input.
fn write_skipped(dir: &Path, skipped: &[crate::stages::data::SkippedRecord]) -> anyhow::Result<()> {
    use eval::table::csv_field;
    let path = dir.join("skipped_records.csv");
    let mut text = String::from("file,ends_file,error\n");
    for s in skipped {
        text += &format!(
            "{},{},{}\n",
            csv_field(&s.file.display().to_string()),
            s.ends_file,
            csv_field(&s.error)
        );
    }
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
}

/// The sensitivity evaluations a config asks for: (results folder, what differs, the config
/// evaluated), each with no sensitivity of its own.
fn sensitivity_configs(cfg: &SuiteConfig) -> Vec<(String, String, SuiteConfig)> {
    let mut base = cfg.clone();
    base.eval.sensitivity_sim_agents = None;
    base.eval.sensitivity_checkpoint = None;
    let mut out = Vec::new();
    if let Some(sim_agents) = &cfg.eval.sensitivity_sim_agents {
        let mut other = base.clone();
        other.eval.sim_agents = *sim_agents;
        out.push((
            format!("sensitivity-{sim_agents}"),
            format!(
                "sim agents `{sim_agents}` (the other objects driven by `{sim_agents}` instead of `{}`)",
                cfg.eval.sim_agents
            ),
            other,
        ));
    }
    if let Some(checkpoint) = cfg.eval.sensitivity_checkpoint {
        let mut other = base;
        other.eval.checkpoint = checkpoint;
        let name = checkpoint.name();
        out.push((
            format!("checkpoint-{name}"),
            format!(
                "checkpoint `{name}` (each run's {} weights instead of its `{}` ones)",
                checkpoint.describe(),
                cfg.eval.checkpoint.name()
            ),
            other,
        ));
    }
    out
}

/// The default folders of a preset's run: `runs/<name>` for stage outputs, `results/<name>` for the table.
pub fn default_paths(
    name: &str,
    data: Option<Vec<String>>,
    work: Option<PathBuf>,
    results: Option<PathBuf>,
) -> SuitePaths {
    let published = if Path::new("results/paper_table.csv").exists() {
        PathBuf::from("results/paper_table.csv")
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../results/paper_table.csv")
    };
    SuitePaths {
        data,
        work: work.unwrap_or_else(|| PathBuf::from("runs").join(name)),
        results: results.unwrap_or_else(|| PathBuf::from("results").join(name)),
        published,
        python: None,
        skip_corrupt: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::data::SkippedRecord;

    #[test]
    fn skipped_records_are_counted_in_the_header_and_listed_in_a_csv() {
        assert_eq!(skipped_line(&[]), "");
        let skipped = vec![
            SkippedRecord {
                file: PathBuf::from("a.tfrecord"),
                error: "a.tfrecord: record 5 at byte 9000: payload CRC mismatch".into(),
                ends_file: false,
            },
            SkippedRecord {
                file: PathBuf::from("b.tfrecord"),
                error: "b.tfrecord: record 8 at byte 7000: truncated, rest of file not read".into(),
                ends_file: true,
            },
        ];
        let line = skipped_line(&skipped);
        assert!(
            line.contains("2 corrupt record(s) skipped** in 2 file(s)"),
            "{line}"
        );
        assert!(line.contains("1 of them ended") && line.contains("record 5 at byte 9000"));
        let dir = tempfile::tempdir().unwrap();
        write_skipped(dir.path(), &skipped).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("skipped_records.csv")).unwrap();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows.len(), 3, "{csv}");
        assert_eq!(rows[0], "file,ends_file,error");
        assert!(
            rows[1].starts_with("a.tfrecord,false,a.tfrecord: record 5"),
            "{}",
            rows[1]
        );
        assert!(
            rows[2].starts_with("b.tfrecord,true,\"b.tfrecord: record 8 at byte 7000: truncated,")
        );
    }
}
