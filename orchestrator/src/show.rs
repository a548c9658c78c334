//! `orchestrator show`: one scenario's episode for one driver, or several compared side by
//! side, as a GIF animation, a PNG filmstrip and (optionally) MCAP logs. The gallery of a
//! run draws its episodes the same way ([`crate::gallery`]).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use eval::{EvalConfig, ReferenceDriver, Rollout, SdcDriver, StepBackend};
use womd::Scenario;

use crate::cli::ShowArgs;
use crate::policy::CqlPolicy;

/// Who drives the SDC in a shown episode: a reference driver or a trained run.
#[derive(Debug, Clone, PartialEq)]
pub enum Driver {
    /// Log replay, constant velocity or the expert's inverse actions.
    Reference(ReferenceDriver),
    /// A trained run folder (train.json and weights) under its agent name and seed.
    Trained {
        /// The agent's table name.
        name: String,
        /// The run folder.
        dir: PathBuf,
        /// The run's training seed (read from its train.json).
        seed: u64,
    },
}

impl Driver {
    /// Parses `NAME=DIR` (a trained run) or a reference driver's name.
    pub fn parse(spec: &str) -> anyhow::Result<Self> {
        if let Some((name, dir)) = spec.split_once('=') {
            let dir = PathBuf::from(dir);
            return Ok(Self::Trained {
                name: name.to_string(),
                seed: run_seed(&dir)?,
                dir,
            });
        }
        if let Ok(r) = <ReferenceDriver as clap::ValueEnum>::from_str(spec, false) {
            return Ok(Self::Reference(r));
        }
        anyhow::bail!(
            "driver {spec:?}: expected NAME=DIR (a trained run folder) or one of expert_log, \
             constant_velocity, expert_actions"
        )
    }

    /// The panel title: the agent name, with its seed for a trained run.
    pub fn label(&self) -> String {
        match self {
            Self::Reference(r) => r.name().to_string(),
            Self::Trained { name, seed, .. } => format!("{name} seed {seed}"),
        }
    }

    /// The seed the episode records carry (0 for references).
    pub fn seed(&self) -> u64 {
        match self {
            Self::Reference(_) => 0,
            Self::Trained { seed, .. } => *seed,
        }
    }
}

/// The training seed a run folder's train.json records.
fn run_seed(dir: &Path) -> anyhow::Result<u64> {
    let path = dir.join("train.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading {} (is {} a training run folder?)",
            path.display(),
            dir.display()
        )
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    v.get("seed")
        .and_then(serde_json::Value::as_u64)
        .with_context(|| format!("{}: no seed field", path.display()))
}

/// How episodes are run for pictures.
pub struct RolloutSettings<'a> {
    /// Sim agents, batch size and conversion, as the evaluation ran them.
    pub eval: EvalConfig,
    /// Which weights of a trained run.
    pub checkpoint: learn::train::Checkpoint,
    pub device: tch::Device,
    pub backend: &'a mut dyn StepBackend,
}

/// The episodes of `driver` on `scenarios` with records labelled `seed`, keeping the
/// rollouts of `keep` (in the order of `scenarios`; a scenario that fails before simulating
/// has a record and no rollout). Scenarios are stepped in batches of
/// `settings.eval.batch_size`, as the evaluation stepped them.
pub fn rollouts(
    driver: &Driver,
    seed: u64,
    scenarios: &[Scenario],
    keep: &[String],
    settings: &mut RolloutSettings,
) -> anyhow::Result<eval::EvalOutput> {
    let cfg = EvalConfig {
        seed,
        keep_rollouts: keep.to_vec(),
        ..settings.eval.clone()
    };
    let out = match driver {
        Driver::Reference(r) => eval::evaluate_with(scenarios, r.driver(), &cfg, settings.backend),
        Driver::Trained { name, dir, .. } => {
            let agent = learn::train::load_checkpoint(dir, settings.checkpoint, settings.device)
                .with_context(|| format!("loading {}", dir.display()))?;
            let mut policy = CqlPolicy::new(agent, name);
            eval::evaluate_with(
                scenarios,
                SdcDriver::Policy(&mut policy),
                &cfg,
                settings.backend,
            )
        }
    }
    .with_context(|| format!("running {} for the pictures", driver.label()))?;
    Ok(out)
}

/// What [`write_episode`] wrote.
#[derive(Debug, Clone)]
pub struct EpisodeFiles {
    pub gif: PathBuf,
    pub filmstrip: PathBuf,
    pub mcap: Vec<PathBuf>,
    /// Bytes of all of them.
    pub bytes: u64,
    /// Steps animated.
    pub frames: usize,
}

/// The filmstrip's path beside a GIF at `gif`: `<stem>-filmstrip.png`.
pub fn filmstrip_path(gif: &Path) -> PathBuf {
    let stem = gif
        .file_stem()
        .map_or_else(|| "episode".into(), |s| s.to_string_lossy().into_owned());
    gif.with_file_name(format!("{stem}-filmstrip.png"))
}

/// Draws `panels` (label, rollout; one scenario) as a GIF at `gif`, its filmstrip beside it
/// with `frames` steps, and with `mcap` one MCAP log per panel (`<stem>-<k>-<label>.mcap`).
pub fn write_episode(
    gif: &Path,
    panels: &[(String, &Rollout)],
    event_actor: Option<usize>,
    opts: render::Options,
    frames: usize,
    mcap: bool,
) -> anyhow::Result<EpisodeFiles> {
    let list: Vec<render::Panel> = panels
        .iter()
        .map(|(label, rollout)| render::Panel { rollout, label })
        .collect();
    let mut episode = render::Episode::new(&list, event_actor, opts)?;
    let summary = render::write_gif(gif, &mut episode)?;
    let filmstrip = filmstrip_path(gif);
    let steps = render::default_steps(panels[0].1.sim.num_steps, frames.max(1));
    render::write_filmstrip(&filmstrip, &mut episode, &steps)?;
    let mut bytes = summary.bytes + file_len(&filmstrip);
    let mut logs = Vec::new();
    if mcap {
        let stem = gif
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        for (k, (label, rollout)) in panels.iter().enumerate() {
            let path = gif.with_file_name(format!("{stem}-{k}-{}.mcap", slug(label)));
            eval::mcap_log::write_rollout_mcap(&path, rollout)?;
            bytes += file_len(&path);
            logs.push(path);
        }
    }
    Ok(EpisodeFiles {
        gif: gif.to_path_buf(),
        filmstrip,
        mcap: logs,
        bytes,
        frames: summary.frames,
    })
}

/// `label` as a file-name part: lower case, runs of anything but letters and digits as one
/// `-` ("Expert (log)" → "expert-log", "CQL+BC seed 2" → "cql-bc-seed-2").
fn slug(label: &str) -> String {
    let lower = label.to_ascii_lowercase();
    let parts: Vec<&str> = lower
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|p| !p.is_empty())
        .collect();
    parts.join("-")
}

fn file_len(p: &Path) -> u64 {
    std::fs::metadata(p).map_or(0, |m| m.len())
}

/// The event labels (`events.csv`) beside the data: `--events`, else an `events.csv` in
/// the folder of the first data path (what `orchestrator synth` writes).
fn event_labels(args: &ShowArgs) -> anyhow::Result<Option<scoring::events::EventTable>> {
    let path = match &args.events {
        Some(p) => Some(p.clone()),
        None => args.data.iter().find_map(|spec| {
            let p = Path::new(spec);
            let dir = if p.is_dir() { Some(p) } else { p.parent() };
            dir.map(|d| d.join("events.csv")).filter(|c| c.exists())
        }),
    };
    path.map(|p| {
        scoring::events::EventTable::read(&p)
            .with_context(|| format!("reading event labels {}", p.display()))
    })
    .transpose()
}

pub fn run(args: &ShowArgs) -> anyhow::Result<ExitCode> {
    let mut drivers = vec![Driver::parse(&args.agent)?];
    for c in &args.compare {
        drivers.push(Driver::parse(c)?);
    }
    let backend_kind = args.backend.backend.unwrap_or_default();
    let mut backend = crate::backend::make(backend_kind, args.backend.python.as_deref())?;
    let device = learn::device::select(args.device)?;
    let files = womd::expand_paths(&args.data)?;
    let ids: BTreeSet<String> = [args.scenario.clone()].into();
    let scenarios = crate::stages::data::load_scenarios(&files, &ids, womd::ReadOptions::default())
        .with_context(|| {
            format!(
                "looking for scenario {} in {}",
                args.scenario,
                args.data.join(" ")
            )
        })?;
    let labels = event_labels(args)?;
    let is_event = labels
        .as_ref()
        .and_then(|t| t.get(&args.scenario))
        .is_some_and(|l| l.is_event());
    let mut settings = RolloutSettings {
        eval: EvalConfig {
            sim_agents: args.sim_agents,
            batch_size: args.batch_size.max(1),
            ..EvalConfig::default()
        },
        checkpoint: if args.best_validation {
            learn::train::Checkpoint::BestValidation
        } else {
            learn::train::Checkpoint::Final
        },
        device,
        backend: backend.as_mut(),
    };
    let started = Instant::now();
    let mut kept = Vec::new();
    for d in &drivers {
        let keep: Vec<String> = ids.iter().cloned().collect();
        let mut out = rollouts(d, d.seed(), &scenarios, &keep, &mut settings)?;
        if out.rollouts.is_empty() {
            let why = out
                .records
                .iter()
                .find_map(|r| r.failure.as_ref())
                .map_or("no rollout was kept".to_string(), |f| f.reason.clone());
            anyhow::bail!(
                "scenario {} cannot be simulated for {}: {why}",
                args.scenario,
                d.label()
            );
        }
        kept.push((d.label(), out.rollouts.remove(0)));
    }
    let simulated = started.elapsed();
    let event_actor = is_event
        .then(|| render::event_actor(&scenarios[0], &kept[0].1.scene))
        .flatten();
    let panels: Vec<(String, &Rollout)> = kept.iter().map(|(l, r)| (l.clone(), r)).collect();
    let drawn = Instant::now();
    let opts = render::Options {
        map_px: args.size,
        ..render::Options::default()
    };
    let files = write_episode(
        &args.out,
        &panels,
        event_actor,
        opts,
        args.frames,
        args.mcap,
    )?;
    let drawing = drawn.elapsed();
    for (label, r) in &kept {
        println!("{label}: {}", episode_line(r));
    }
    println!(
        "{} frames in {} ({:.0} ms to simulate, {:.0} ms to draw); filmstrip {}{}",
        files.frames,
        files.gif.display(),
        simulated.as_secs_f64() * 1e3,
        drawing.as_secs_f64() * 1e3,
        files.filmstrip.display(),
        if files.mcap.is_empty() {
            String::new()
        } else {
            format!("; {} MCAP log(s) beside them", files.mcap.len())
        }
    );
    if labels.is_some() && !is_event {
        println!("scenario {} holds no labelled event", args.scenario);
    }
    Ok(ExitCode::SUCCESS)
}

/// One line of an episode's outcome under both protocols.
pub fn episode_line(r: &Rollout) -> String {
    use eval::Metric;
    let flag = |p: &eval::metrics::ProtocolResult, m: Metric| match p.values[m.index()] {
        Some(v) if v > 0.5 => "yes",
        Some(_) => "no",
        None => "–",
    };
    let failed = r
        .failure
        .as_ref()
        .map_or(String::new(), |f| format!(" (FAILED: {})", f.reason));
    format!(
        "study collision {} off-road {} · waymax collision {} off-road {}{failed}",
        flag(&r.study, Metric::CollisionRate),
        flag(&r.study, Metric::OffroadRate),
        flag(&r.waymax, Metric::CollisionRate),
        flag(&r.waymax, Metric::OffroadRate),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drivers_parse_from_reference_names_and_run_folders() {
        assert_eq!(
            Driver::parse("expert_log").unwrap(),
            Driver::Reference(ReferenceDriver::ExpertLog)
        );
        assert_eq!(
            Driver::parse("constant_velocity").unwrap().label(),
            "constant_velocity"
        );
        let err = Driver::parse("nobody").unwrap_err().to_string();
        assert!(
            err.contains("NAME=DIR") && err.contains("expert_log"),
            "{err}"
        );
        let dir = tempfile::tempdir().unwrap();
        let missing = Driver::parse(&format!("CQL={}", dir.path().display())).unwrap_err();
        assert!(format!("{missing:#}").contains("train.json"), "{missing:#}");
        std::fs::write(dir.path().join("train.json"), r#"{"seed": 4, "cql": {}}"#).unwrap();
        let d = Driver::parse(&format!("CQL-H={}", dir.path().display())).unwrap();
        assert_eq!((d.label(), d.seed()), ("CQL-H seed 4".to_string(), 4));
        assert_eq!(
            filmstrip_path(Path::new("a/b/x.gif")),
            PathBuf::from("a/b/x-filmstrip.png")
        );
        assert_eq!(slug("Expert (log)"), "expert-log");
        assert_eq!(slug("CQL+BC seed 2"), "cql-bc-seed-2");
    }
}
