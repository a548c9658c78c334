//! The failure gallery of a run (`results/<name>/gallery/`): the episodes a researcher
//! looks at first, drawn as `orchestrator show` draws them, with the logged driver beside.
//!
//! - **Disagreements**: for each curated agent against the baseline (CQL+BC), the scenarios
//!   of the long-tail stratum (event, or critical by score; every scenario when the run has
//!   one stratum) where the share of seeds that collide differs most between the two.
//! - **Frequent failures**: for each learned agent, the scenarios where most of its seeds
//!   collide or leave the road.
//!
//! Collision and off-road are read under the analysis' primary protocol. Each episode is
//! stepped again in the same batch of scenarios the evaluation stepped it in, so it is the
//! evaluated episode; the gallery checks its metrics against the evaluation's records and
//! says so in its README if any differ.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use eval::{EpisodeRecord, Metric, Outcome, Protocol, ReferenceDriver, Rollout, Strata};
use serde::{Deserialize, Serialize};
use womd::Scenario;

use crate::show::{write_episode, Driver, RolloutSettings};
use crate::stages::train::folder_name;

/// How large the gallery is (config `gallery`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GallerySection {
    /// Scenarios per curated agent where it and the baseline disagree most (0: none).
    pub disagreements: usize,
    /// Most frequent failures per learned agent (0: none).
    pub failures: usize,
    /// The first this many entries also get MCAP logs of their episodes (~1 MB each).
    pub mcap_entries: usize,
    /// Side of each panel's map view (pixels).
    pub panel_px: usize,
    /// Steps in each filmstrip.
    pub filmstrip_frames: usize,
}

impl Default for GallerySection {
    fn default() -> Self {
        Self {
            disagreements: 1,
            failures: 1,
            mcap_entries: 1,
            panel_px: 320,
            filmstrip_frames: 4,
        }
    }
}

impl GallerySection {
    /// Sizes a picture can be drawn at.
    pub fn validate(&self) -> anyhow::Result<()> {
        if !(64..=1600).contains(&self.panel_px) {
            anyhow::bail!(
                "config: gallery.panel_px is {}, expected 64 to 1600",
                self.panel_px
            );
        }
        if !(1..=24).contains(&self.filmstrip_frames) {
            anyhow::bail!(
                "config: gallery.filmstrip_frames is {}, expected 1 to 24",
                self.filmstrip_frames
            );
        }
        Ok(())
    }
}

/// Why an episode is in the gallery.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EntryKind {
    /// `agent` and `baseline` disagree on whether the scenario ends in a collision.
    Disagreement { agent: String, baseline: String },
    /// One of the most frequent failures of each of `agents`.
    Failure { agents: Vec<String> },
}

/// One gallery entry: a scenario and the drivers drawn side by side (agent, seed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    pub kind: EntryKind,
    pub scenario_id: String,
    pub drivers: Vec<(String, u64)>,
    pub title: String,
}

impl Entry {
    /// The file stem of the entry's pictures.
    pub fn stem(&self) -> String {
        let (kind, agent) = match &self.kind {
            EntryKind::Disagreement { agent, .. } => ("disagree", agent),
            EntryKind::Failure { agents } => ("fails", &agents[0]),
        };
        format!(
            "{kind}-{}-{}",
            folder_name(agent),
            folder_name(&self.scenario_id)
        )
    }
}

/// Agents drawn beside the logged driver in one failure entry.
const MAX_FAILING_PANELS: usize = 3;

/// An agent in a failure entry: its name, the seed drawn and its line of the title.
type FailingAgent = (String, u64, String);

/// One agent's episodes of one scenario: (seed, collided, left the road), seeds ascending.
type SeedOutcomes = Vec<(u64, bool, bool)>;

/// Per agent (in record order), per scenario, the outcome of each seed under `protocol`.
fn outcomes(
    records: &[EpisodeRecord],
    protocol: Protocol,
) -> Vec<(String, BTreeMap<String, SeedOutcomes>)> {
    let mut out: Vec<(String, BTreeMap<String, SeedOutcomes>)> = Vec::new();
    let flag = |r: &EpisodeRecord, m: Metric| Outcome::Metric(m).value(r, protocol) == Some(1.0);
    for r in records.iter().filter(|r| r.protocol == protocol) {
        let k = match out.iter().position(|(a, _)| *a == r.agent) {
            Some(k) => k,
            None => {
                out.push((r.agent.clone(), BTreeMap::new()));
                out.len() - 1
            }
        };
        let seeds = out[k].1.entry(r.scenario_id.clone()).or_default();
        seeds.push((
            r.seed,
            flag(r, Metric::CollisionRate),
            flag(r, Metric::OffroadRate),
        ));
        seeds.sort_unstable();
    }
    out
}

fn is_reference(agent: &str) -> bool {
    ReferenceDriver::of_record_name(agent).is_some()
}

fn event_note(strata: &Strata, id: &str) -> String {
    match strata.label(id) {
        Some(l) if !l.event.is_empty() && l.event != scoring::events::NO_EVENT => {
            format!(" ({})", l.event)
        }
        _ => String::new(),
    }
}

/// The gallery's entries from a run's records: `cfg.disagreements` per curated agent, then
/// `cfg.failures` per learned agent; ties go to the smaller scenario id.
pub fn select(
    records: &[EpisodeRecord],
    strata: &Strata,
    analysis: &eval::AnalysisConfig,
    cfg: &GallerySection,
) -> Vec<Entry> {
    let protocol = analysis.primary_protocol;
    let by_agent = outcomes(records, protocol);
    let cause_of = |agent: &str, seed: u64, id: &str| {
        records
            .iter()
            .find(|r| {
                r.protocol == protocol && r.agent == agent && r.seed == seed && r.scenario_id == id
            })
            .and_then(|r| r.failure_cause.clone())
    };
    let find = |agent: &str| by_agent.iter().find(|(a, _)| a == agent).map(|(_, m)| m);
    let logged = ReferenceDriver::ExpertLog.driver().name();
    // The logged driver's records carry the evaluation's seed label (0 in a suite).
    let logged_seed = |id: &str| find(&logged).and_then(|m| m.get(id)).map_or(0, |s| s[0].0);
    let long_tail = |id: &str| !strata.is_stratified() || strata.stratum_of(id) == 0;
    let mut entries = Vec::new();
    let share = |s: &SeedOutcomes| s.iter().filter(|o| o.1).count() as f64 / s.len().max(1) as f64;
    if let Some(base) = find(&analysis.baseline) {
        for agent in &analysis.compared {
            let Some(own) = find(agent) else { continue };
            let mut ranked: Vec<(f64, &String, &SeedOutcomes, &SeedOutcomes)> = own
                .iter()
                .filter(|(id, _)| long_tail(id))
                .filter_map(|(id, a)| {
                    base.get(id)
                        .map(|b| ((share(a) - share(b)).abs(), id, a, b))
                })
                .filter(|(d, ..)| *d > 0.0)
                .collect();
            ranked.sort_by(|x, y| y.0.total_cmp(&x.0).then_with(|| x.1.cmp(y.1)));
            for (_, id, a, b) in ranked.into_iter().take(cfg.disagreements) {
                // The seed of each side that shows the difference.
                let agent_safer = share(a) < share(b);
                let pick = |s: &SeedOutcomes, collided: bool| {
                    s.iter().find(|o| o.1 == collided).map_or(s[0].0, |o| o.0)
                };
                let (sa, sb) = (pick(a, !agent_safer), pick(b, agent_safer));
                let count = |s: &SeedOutcomes| s.iter().filter(|o| o.1).count();
                entries.push(Entry {
                    kind: EntryKind::Disagreement {
                        agent: agent.clone(),
                        baseline: analysis.baseline.clone(),
                    },
                    scenario_id: id.clone(),
                    drivers: vec![
                        (agent.clone(), sa),
                        (analysis.baseline.clone(), sb),
                        (logged.clone(), logged_seed(id)),
                    ],
                    title: format!(
                        "{agent} against {}, scenario {id}{}: {agent} collides in {} of {} seeds, {} in {} of {}",
                        analysis.baseline,
                        event_note(strata, id),
                        count(a),
                        a.len(),
                        analysis.baseline,
                        count(b),
                        b.len()
                    ),
                });
            }
        }
    }
    // Each learned agent's most frequent failures; a scenario several agents share is one
    // entry with (up to MAX_FAILING_PANELS of) them side by side.
    // Per scenario (first-chosen order): the agents (name, seed drawn, their line).
    let mut failing: Vec<(String, Vec<FailingAgent>)> = Vec::new();
    for (agent, scenarios) in by_agent.iter().filter(|(a, _)| !is_reference(a)) {
        let failed = |o: &(u64, bool, bool)| o.1 || o.2;
        let mut ranked: Vec<(usize, usize, &String, &SeedOutcomes)> = scenarios
            .iter()
            .map(|(id, s)| {
                (
                    s.iter().filter(|o| failed(o)).count(),
                    s.iter().filter(|o| o.1).count(),
                    id,
                    s,
                )
            })
            .filter(|(k, ..)| *k > 0)
            .collect();
        ranked.sort_by(|x, y| {
            let fx = x.0 as f64 / x.3.len() as f64;
            let fy = y.0 as f64 / y.3.len() as f64;
            fy.total_cmp(&fx)
                .then(y.1.cmp(&x.1))
                .then_with(|| x.2.cmp(y.2))
        });
        for (k, collided, id, s) in ranked.into_iter().take(cfg.failures) {
            let seed = s.iter().find(|o| failed(o)).map_or(s[0].0, |o| o.0);
            let offroad = s.iter().filter(|o| o.2).count();
            let cause =
                cause_of(agent, seed, id).map_or(String::new(), |c| format!("; seed {seed}: {c}"));
            let what = format!(
                "{agent} fails in {k} of {} seeds (collision in {collided}, off-road in {offroad}{cause})",
                s.len()
            );
            match failing.iter_mut().find(|(sid, _)| sid == id) {
                Some((_, agents)) => agents.push((agent.clone(), seed, what)),
                None => failing.push((id.clone(), vec![(agent.clone(), seed, what)])),
            }
        }
    }
    for (id, agents) in failing {
        let mut drivers: Vec<(String, u64)> = agents
            .iter()
            .take(MAX_FAILING_PANELS)
            .map(|(a, seed, _)| (a.clone(), *seed))
            .collect();
        drivers.push((logged.clone(), logged_seed(&id)));
        let lines: Vec<&str> = agents.iter().map(|(.., w)| w.as_str()).collect();
        entries.push(Entry {
            kind: EntryKind::Failure {
                agents: agents.iter().map(|(a, ..)| a.clone()).collect(),
            },
            title: format!(
                "Scenario {id}{}, a most frequent failure: {}{}",
                event_note(strata, &id),
                lines.join("; "),
                if agents.len() > MAX_FAILING_PANELS {
                    format!(" (the first {MAX_FAILING_PANELS} drawn)")
                } else {
                    String::new()
                }
            ),
            scenario_id: id,
            drivers,
        });
    }
    entries
}

/// A trained run the gallery may draw: agent name, seed, run folder.
pub struct GalleryRun<'a> {
    pub agent: &'a str,
    pub seed: u64,
    pub dir: &'a Path,
}

impl<'a> GalleryRun<'a> {
    /// The gallery's view of a suite's trained runs.
    pub fn of_runs(runs: &'a [crate::stages::evaluate::TrainedRun]) -> Vec<Self> {
        runs.iter()
            .map(|(agent, seed, dir)| Self {
                agent,
                seed: *seed,
                dir,
            })
            .collect()
    }
}

/// An evaluation a gallery is drawn from.
pub struct Evaluated<'a> {
    /// The records entries are chosen from (after the data checks).
    pub records: &'a [EpisodeRecord],
    /// The records as evaluated, which every re-stepped episode must match.
    pub evaluated: &'a [EpisodeRecord],
    pub strata: &'a Strata,
    /// The scenario ids in the order the evaluation stepped them.
    pub eval_ids: &'a [String],
    pub runs: &'a [GalleryRun<'a>],
    /// How the episodes were stepped (sim agents, batch size, checkpoint).
    pub section: &'a crate::config::EvalSection,
    /// The seed label of the evaluation's records (0 in a suite; `orchestrator eval`'s `--seed`).
    pub seed: u64,
}

/// Chooses and draws the gallery of `ev` into `dir`; `load` reads scenarios of its ids. A
/// gallery that cannot be drawn is a warning and a line in the report.
pub fn draw(
    dir: &Path,
    ev: &Evaluated,
    load: &mut dyn FnMut(&BTreeSet<String>) -> anyhow::Result<Vec<Scenario>>,
    analysis: &eval::AnalysisConfig,
    cfg: &GallerySection,
    device: tch::Device,
    backend: &mut dyn eval::StepBackend,
) -> Gallery {
    let entries = select(ev.records, ev.strata, analysis, cfg);
    let mut sources = GallerySources {
        eval_ids: ev.eval_ids,
        load,
        runs: ev.runs,
        records: ev.evaluated,
        strata: ev.strata,
        protocol: analysis.primary_protocol,
    };
    let mut settings = RolloutSettings {
        eval: crate::stages::evaluate::eval_config(ev.section, ev.seed, &[]),
        checkpoint: ev.section.checkpoint,
        device,
        backend,
    };
    write(dir, &entries, cfg, &mut sources, &mut settings)
        .unwrap_or_else(|e| Gallery::unavailable(&e))
}

/// What the gallery needs besides its entries.
pub struct GallerySources<'a> {
    /// The evaluation's scenario ids in the order it stepped them (sorted).
    pub eval_ids: &'a [String],
    /// Reads the scenarios of some of those ids (sorted by id).
    pub load: &'a mut dyn FnMut(&BTreeSet<String>) -> anyhow::Result<Vec<Scenario>>,
    pub runs: &'a [GalleryRun<'a>],
    pub records: &'a [EpisodeRecord],
    pub strata: &'a Strata,
    pub protocol: Protocol,
}

/// What [`write`] made.
pub struct Gallery {
    /// The report's section (links relative to the results folder).
    pub markdown: String,
    pub entries: usize,
    pub bytes: u64,
}

impl Gallery {
    /// The report's section when the gallery could not be drawn: the results stand without it.
    pub fn unavailable(err: &anyhow::Error) -> Self {
        eprintln!("warning: the failure gallery could not be drawn: {err:#}");
        Self {
            markdown: format!("**The gallery could not be drawn**: {err:#}.\n"),
            entries: 0,
            bytes: 0,
        }
    }
}

/// The evaluation's batches (chunks of `batch` of the sorted ids) that hold any of `ids`.
fn chunks_of(eval_ids: &[String], ids: &BTreeSet<String>, batch: usize) -> BTreeSet<usize> {
    eval_ids
        .iter()
        .enumerate()
        .filter(|(_, id)| ids.contains(*id))
        .map(|(k, _)| k / batch)
        .collect()
}

/// The scenarios of the evaluation's batches `chunks`, read once for every driver.
fn load_chunks(
    chunks: &BTreeSet<usize>,
    batch: usize,
    sources: &mut GallerySources,
) -> anyhow::Result<BTreeMap<usize, Vec<Scenario>>> {
    let ids = sources.eval_ids;
    let wanted: BTreeSet<String> = chunks
        .iter()
        .flat_map(|&c| {
            ids[c * batch..((c + 1) * batch).min(ids.len())]
                .iter()
                .cloned()
        })
        .collect();
    let mut by_id: HashMap<String, Scenario> = (sources.load)(&wanted)?
        .into_iter()
        .map(|s| (s.id.clone(), s))
        .collect();
    let mut out = BTreeMap::new();
    for &c in chunks {
        let chunk: Vec<Scenario> = ids[c * batch..((c + 1) * batch).min(ids.len())]
            .iter()
            .filter_map(|id| by_id.remove(id))
            .collect();
        out.insert(c, chunk);
    }
    Ok(out)
}

/// A driver's episodes of `ids` (records labelled `seed`), each stepped in its evaluation
/// batch: the whole batches are stepped again, in order, in one call, and each batch but the
/// evaluation's last is exactly `batch` scenarios long, so the call's own batching is the
/// evaluation's.
fn replay(
    driver: &Driver,
    seed: u64,
    ids: &BTreeSet<String>,
    chunks: &BTreeMap<usize, Vec<Scenario>>,
    sources: &GallerySources,
    settings: &mut RolloutSettings,
) -> anyhow::Result<Vec<Rollout>> {
    let batch = settings.eval.batch_size.max(1);
    let scenarios: Vec<Scenario> = chunks_of(sources.eval_ids, ids, batch)
        .iter()
        .filter_map(|c| chunks.get(c))
        .flatten()
        .cloned()
        .collect();
    let keep: Vec<String> = ids.iter().cloned().collect();
    Ok(crate::show::rollouts(driver, seed, &scenarios, &keep, settings)?.rollouts)
}

/// Whether a re-run episode has exactly the evaluated record's metrics.
fn matches_record(
    r: &Rollout,
    records: &HashMap<(&str, u64, &str, Protocol), &EpisodeRecord>,
) -> bool {
    let same = |a: &eval::metrics::MetricValues, b: &eval::metrics::MetricValues| {
        a.iter()
            .zip(b)
            .all(|(x, y)| x.map(f64::to_bits) == y.map(f64::to_bits))
    };
    [(Protocol::Waymax, &r.waymax), (Protocol::Study, &r.study)]
        .iter()
        .all(|(p, res)| {
            records
                .get(&(r.agent.as_str(), r.seed, r.scenario_id.as_str(), *p))
                .is_some_and(|rec| same(&rec.values, &res.values))
        })
}

/// Draws `entries` into `dir` (emptied first) and returns the report's section.
pub fn write(
    dir: &Path,
    entries: &[Entry],
    cfg: &GallerySection,
    sources: &mut GallerySources,
    settings: &mut RolloutSettings,
) -> anyhow::Result<Gallery> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("clearing {}", dir.display()))?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut wanted: BTreeMap<(String, u64), BTreeSet<String>> = BTreeMap::new();
    for e in entries {
        for d in &e.drivers {
            wanted
                .entry(d.clone())
                .or_default()
                .insert(e.scenario_id.clone());
        }
    }
    let record_index: HashMap<(&str, u64, &str, Protocol), &EpisodeRecord> = sources
        .records
        .iter()
        .map(|r| {
            (
                (r.agent.as_str(), r.seed, r.scenario_id.as_str(), r.protocol),
                r,
            )
        })
        .collect();
    let mut kept: HashMap<(String, u64, String), Rollout> = HashMap::new();
    let mut differing = Vec::new();
    let pb = crate::progress::bar("gallery", (wanted.len() + entries.len()) as u64);
    let batch = settings.eval.batch_size.max(1);
    let all_ids: BTreeSet<String> = entries.iter().map(|e| e.scenario_id.clone()).collect();
    let chunks = load_chunks(
        &chunks_of(sources.eval_ids, &all_ids, batch),
        batch,
        sources,
    )?;
    for ((agent, seed), ids) in &wanted {
        pb.set_message(format!("{agent} seed {seed}"));
        let driver = driver_of(agent, *seed, sources.runs)?;
        for r in replay(&driver, *seed, ids, &chunks, sources, settings)? {
            if !matches_record(&r, &record_index) {
                differing.push(format!("{} seed {} on {}", r.agent, r.seed, r.scenario_id));
            }
            kept.insert((r.agent.clone(), r.seed, r.scenario_id.clone()), r);
        }
        pb.inc(1);
    }
    let mut md = String::new();
    let mut bytes = 0;
    let mut items = Vec::new();
    for (k, e) in entries.iter().enumerate() {
        pb.set_message(e.stem());
        let mut panels: Vec<(String, &Rollout)> = Vec::new();
        for (agent, seed) in &e.drivers {
            let r = kept
                .get(&(agent.clone(), *seed, e.scenario_id.clone()))
                .with_context(|| {
                    format!("no episode of {agent} seed {seed} on {}", e.scenario_id)
                })?;
            let label = if is_reference(agent) {
                agent.clone()
            } else {
                format!("{agent} seed {seed}")
            };
            panels.push((label, r));
        }
        let is_event = sources
            .strata
            .label(&e.scenario_id)
            .is_some_and(|l| !l.event.is_empty() && l.event != scoring::events::NO_EVENT);
        let event_actor = if is_event {
            chunks
                .values()
                .flatten()
                .find(|s| s.id == e.scenario_id)
                .and_then(|s| render::event_actor(s, &panels[0].1.scene))
        } else {
            None
        };

        let opts = render::Options {
            map_px: cfg.panel_px,
            ..render::Options::default()
        };
        let gif = dir.join(format!("{}.gif", e.stem()));
        let files = write_episode(
            &gif,
            &panels,
            event_actor,
            opts,
            cfg.filmstrip_frames,
            k < cfg.mcap_entries,
        )?;
        bytes += files.bytes;
        items.push((e, files));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let folder = dir.file_name().map_or_else(
        || "gallery".to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    let _ = writeln!(
        md,
        "Episodes drawn from this run's evaluation (`{folder}/`, {} entries, {:.1} MB): for each curated agent \
         against the baseline, the {} {} scenario(s) where the share of seeds that collide differs most; for \
         each learned agent, its {} most frequent failure(s) (collision or off-road; agents that share one are \
         drawn together); under the `{}` protocol. Each picture shows the drivers side by side, the logged SDC \
         as a green outline, the flagged steps marked; MCAP logs (for Foxglove) come with the first {} \
         entr{}. The config's `gallery` section sets these counts.\n",
        items.len(),
        bytes as f64 / 1e6,
        cfg.disagreements,
        if sources.strata.is_stratified() { "long-tail" } else { "evaluation" },
        cfg.failures,
        sources.protocol.name(),
        cfg.mcap_entries.min(items.len()),
        if cfg.mcap_entries.min(items.len()) == 1 { "y" } else { "ies" },
    );
    if differing.is_empty() {
        md.push_str("Every episode drawn has exactly the metrics of its evaluation record.\n\n");
    } else {
        let _ = writeln!(
            md,
            "**{} episode(s) drawn differ from their evaluation record** (the metrics of the re-run are shown): {}\n",
            differing.len(),
            differing.join("; ")
        );
    }
    if items.is_empty() {
        md.push_str(
            "No agent disagreed with the baseline or failed on any scenario: nothing to draw.\n",
        );
    }
    for (e, files) in &items {
        let name = |p: &Path| {
            p.file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned())
        };
        let _ = writeln!(md, "### {}\n", e.title);
        let _ = writeln!(md, "![{}]({folder}/{})\n", e.title, name(&files.gif));
        let mut links = vec![format!("[filmstrip]({folder}/{})", name(&files.filmstrip))];
        links.extend(
            files
                .mcap
                .iter()
                .map(|p| format!("[{}]({folder}/{})", name(p), name(p))),
        );
        let _ = writeln!(md, "{}\n", links.join(" · "));
    }
    let readme = format!(
        "# Failure gallery\n\n{}",
        md.replace(&format!("]({folder}/"), "](")
    );
    std::fs::write(dir.join("README.md"), readme)
        .with_context(|| format!("writing {}/README.md", dir.display()))?;
    Ok(Gallery {
        markdown: md,
        entries: items.len(),
        bytes,
    })
}

fn driver_of(agent: &str, seed: u64, runs: &[GalleryRun]) -> anyhow::Result<Driver> {
    if let Some(r) = ReferenceDriver::of_record_name(agent) {
        return Ok(Driver::Reference(r));
    }
    let run = runs
        .iter()
        .find(|r| r.agent == agent && r.seed == seed)
        .with_context(|| {
            format!("the gallery needs {agent} seed {seed}, which this run did not train")
        })?;
    Ok(Driver::Trained {
        name: agent.to_string(),
        dir: run.dir.to_path_buf(),
        seed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(agent: &str, seed: u64, id: &str, collided: bool, offroad: bool) -> EpisodeRecord {
        let mut values = [Some(0.0); 9];
        values[Metric::CollisionRate.index()] = Some(f64::from(u8::from(collided)));
        values[Metric::OffroadRate.index()] = Some(f64::from(u8::from(offroad)));
        EpisodeRecord {
            scenario_id: id.into(),
            agent: agent.into(),
            seed,
            protocol: Protocol::Study,
            values,
            failure: None,
            collision_at_fault: collided.then_some(true),
            offroad_clauses: None,
            failure_cause: None,
        }
    }

    #[test]
    fn disagreements_rank_by_the_gap_in_collision_share_and_pick_seeds_that_show_it() {
        let mut recs = Vec::new();
        for seed in 0..3 {
            // s1: CQL-H never collides, CQL+BC always; s2: 1 of 3 against 2 of 3; s3: the same.
            recs.push(record("CQL-H", seed, "s1", false, false));
            recs.push(record("CQL+BC", seed, "s1", true, false));
            recs.push(record("CQL-H", seed, "s2", seed == 2, false));
            recs.push(record("CQL+BC", seed, "s2", seed != 0, false));
            recs.push(record("CQL-H", seed, "s3", seed == 1, seed == 0));
            recs.push(record("CQL+BC", seed, "s3", seed == 1, false));
            recs.push(record("CQL", seed, "s1", seed > 0, false));
            recs.push(record("Expert (log)", 0, "s1", false, false));
            recs.push(record("Constant velocity", 0, "s1", true, false));
        }
        let strata = Strata::from_events(
            [
                ("s1", "cut_in", "urban"),
                ("s2", "hard_brake", "urban"),
                ("s3", "none", "urban"),
            ],
            0.1,
            "test",
        );
        let an = eval::AnalysisConfig {
            compared: vec!["CQL-H".into(), "CQL-E".into()],
            ..eval::AnalysisConfig::default()
        };
        let cfg = GallerySection {
            disagreements: 5,
            failures: 1,
            ..GallerySection::default()
        };
        let e = select(&recs, &strata, &an, &cfg);
        let dis: Vec<&Entry> = e
            .iter()
            .filter(|e| matches!(e.kind, EntryKind::Disagreement { .. }))
            .collect();
        // s3 is mundane (not the long tail); CQL-E has no records.
        assert_eq!(
            dis.iter()
                .map(|e| e.scenario_id.as_str())
                .collect::<Vec<_>>(),
            ["s1", "s2"]
        );
        assert_eq!(
            dis[0].drivers,
            vec![
                ("CQL-H".into(), 0),
                ("CQL+BC".into(), 0),
                ("Expert (log)".into(), 0)
            ]
        );
        // On s2 CQL-H is safer: a seed of it that does not collide (0), one of CQL+BC that does (1).
        assert_eq!(
            dis[1].drivers[..2],
            [("CQL-H".into(), 0), ("CQL+BC".into(), 1)]
        );
        assert!(
            dis[0].title.contains("(cut_in)")
                && dis[0]
                    .title
                    .contains("collides in 0 of 3 seeds, CQL+BC in 3 of 3"),
            "{}",
            dis[0].title
        );
        let fails: Vec<&Entry> = e
            .iter()
            .filter(|e| matches!(e.kind, EntryKind::Failure { .. }))
            .collect();
        // Each learned agent's worst scenario, in record order; CQL+BC's and CQL's (s1) are one
        // entry with both; the reference rows have none.
        assert_eq!(fails.len(), 2);
        assert_eq!(
            (fails[0].scenario_id.as_str(), &fails[0].drivers[0]),
            ("s3", &("CQL-H".to_string(), 0))
        );
        assert!(
            fails[0]
                .title
                .contains("CQL-H fails in 2 of 3 seeds (collision in 1, off-road in 1)"),
            "{}",
            fails[0].title
        );
        assert_eq!(fails[1].scenario_id, "s1");
        assert_eq!(
            fails[1].drivers,
            vec![
                ("CQL+BC".into(), 0),
                ("CQL".into(), 1),
                ("Expert (log)".into(), 0)
            ]
        );
        assert_eq!(
            fails[1].kind,
            EntryKind::Failure {
                agents: vec!["CQL+BC".into(), "CQL".into()]
            }
        );
        assert_eq!(fails[0].stem(), "fails-CQL-H-s3");
        assert_eq!(dis[0].stem(), "disagree-CQL-H-s1");
        // Counts of 0 select nothing.
        let none = GallerySection {
            disagreements: 0,
            failures: 0,
            ..GallerySection::default()
        };
        assert!(select(&recs, &strata, &an, &none).is_empty());
    }
}
