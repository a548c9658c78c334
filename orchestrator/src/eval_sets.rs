//! Named extra evaluation sets (config `eval_sets`, `run-suite --eval-set NAME=FILES`): every
//! trained run and the reference rows evaluated on each set with the same metrics, tables,
//! paired effects, figures and gallery, under `results/<name>/<set>/`.
//!
//! Real data gets checks before any number is read: a scene without road-edge points of
//! type 15/16 has Waymax's off-road rule measure against roadgraph point 0, so its off-road
//! (and success) flags are left undefined and the scene is named; a scene whose logged SDC
//! collides or leaves the road under Waymax's rules is listed as a data-quality note, never
//! dropped. Each set's report opens with whether each learned agent beats constant
//! velocity, paired over seeds, with the logged driver's rates beside, and marks a metric
//! that flags the logged driver often as measuring the rule rather than the policy.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context};
use eval::{EpisodeRecord, Metric, Outcome, Protocol};
use serde::{Deserialize, Serialize};
use womd::Scenario;

/// One named evaluation set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSetConfig {
    /// Folder name under the results (`results/<run>/<name>/`).
    pub name: String,
    /// WOMD files: files, folders, globs, `name@N`.
    pub data: Vec<String>,
    /// When the files are absent, skip the set with a line in the report instead of failing.
    #[serde(default)]
    pub optional: bool,
}

impl EvalSetConfig {
    /// Parses `--eval-set NAME=SPEC[,SPEC…]` (required: absent files are an error).
    pub fn from_flag(spec: &str) -> anyhow::Result<Self> {
        let (name, files) = spec
            .split_once('=')
            .with_context(|| format!("--eval-set {spec}: expected NAME=FILES (comma-separated)"))?;
        let data: Vec<String> = files
            .split(',')
            .filter(|f| !f.is_empty())
            .map(str::to_string)
            .collect();
        let cfg = Self {
            name: name.to_string(),
            data,
            optional: false,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The name is a plain folder name and some data is named.
    pub fn validate(&self) -> anyhow::Result<()> {
        let plain = !self.name.is_empty()
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !plain {
            bail!(
                "eval set name {:?}: use letters, digits, '-' and '_' (it names a results folder)",
                self.name
            );
        }
        if self.data.is_empty() {
            bail!("eval set {}: no data files named", self.name);
        }
        Ok(())
    }
}

/// Checks every set of a config: unique names, none shadowing a results folder of the run.
pub fn validate_sets(sets: &[EvalSetConfig]) -> anyhow::Result<()> {
    let mut seen = BTreeSet::new();
    for s in sets {
        s.validate()?;
        if ["gallery", "sensitivity-idm", "sensitivity-log_replay"].contains(&s.name.as_str())
            || s.name.starts_with("checkpoint-")
        {
            bail!(
                "eval set name {:?} is a results folder of the run itself",
                s.name
            );
        }
        if !seen.insert(s.name.as_str()) {
            bail!("eval set {:?} named twice", s.name);
        }
    }
    Ok(())
}

/// A set's files, or why it is skipped.
pub enum Resolved {
    /// The set's files (expanded).
    Files(Vec<PathBuf>),
    /// An optional set whose files are absent: the report's line.
    Skipped(String),
}

/// Expands a set's data specs; an optional set with no files is skipped with a reason.
pub fn resolve(set: &EvalSetConfig) -> anyhow::Result<Resolved> {
    match womd::expand_paths(&set.data) {
        Ok(files) if !files.is_empty() => Ok(Resolved::Files(files)),
        result if set.optional => Ok(Resolved::Skipped(format!(
            "evaluation set `{}`: {} not found ({}); skipped",
            set.name,
            set.data.join(" "),
            match result {
                Ok(_) => "no files".to_string(),
                Err(e) => e.to_string(),
            }
        ))),
        Ok(_) => bail!(
            "evaluation set {}: {} holds no files",
            set.name,
            set.data.join(" ")
        ),
        Err(e) => Err(e).with_context(|| format!("evaluation set {}", set.name)),
    }
}

/// Whether a scene has road-edge points of type 15/16 (Waymax's off-road rule needs them).
pub fn has_road_edges(s: &Scenario) -> bool {
    s.map_features
        .iter()
        .any(|f| matches!(sim::convert::map_element_type(&f.kind), 15 | 16) && !f.points.is_empty())
}

/// What the data checks found on a set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DataChecks {
    /// Scenes without road-edge points of type 15/16: off-road left undefined.
    pub no_road_edges: Vec<String>,
    /// Scenes whose logged SDC collides under Waymax's overlap rule.
    pub logged_collides: Vec<String>,
    /// Scenes whose logged SDC leaves the road under Waymax's off-road rule.
    pub logged_offroad: Vec<String>,
    /// Scenes also in the training split.
    pub in_training: usize,
}

/// The off-road and success flags of `ids`' episodes made undefined (both protocols), and an
/// off-road cause with them (a collision first still names its contact).
pub fn undefine_offroad(records: &mut [EpisodeRecord], ids: &BTreeSet<String>) {
    for r in records.iter_mut().filter(|r| ids.contains(&r.scenario_id)) {
        r.values[Metric::OffroadRate.index()] = None;
        r.values[Metric::SuccessRate.index()] = None;
        r.offroad_clauses = None;
        let offroad_cause = r
            .failure_cause
            .as_deref()
            .and_then(eval::cause::Cause::from_name)
            .is_some_and(|c| {
                matches!(
                    c,
                    eval::cause::Cause::LeftRoadInTurn | eval::cause::Cause::LeftRoadOnStraight
                )
            });
        if offroad_cause {
            r.failure_cause = None;
        }
    }
}

/// `strata` with the set's own shares as prevalences, so the total of a set is the plain
/// mean over its scenes (not reweighted to the training corpus' mix).
pub fn own_shares(mut strata: eval::Strata, ids: &BTreeSet<String>) -> eval::Strata {
    if !strata.is_stratified() || ids.is_empty() {
        return strata;
    }
    let n = strata.names.len();
    let mut counts = vec![0usize; n];
    for id in ids {
        counts[strata.stratum_of(id)] += 1;
    }
    strata.prevalence = counts
        .iter()
        .map(|&c| c as f64 / ids.len() as f64)
        .collect();
    let shares: Vec<String> = strata
        .names
        .iter()
        .zip(&counts)
        .map(|(name, c)| format!("{c} {name}"))
        .collect();
    strata.source = format!(
        "{}; totals weighted by the set's own shares ({} of {} scenes), so a total is the plain mean over the set",
        strata.source,
        shares.join(", "),
        ids.len()
    );
    strata
}

/// The data-quality notes from the logged driver's own records (Waymax protocol).
pub fn logged_driver_notes(records: &[EpisodeRecord], checks: &mut DataChecks) {
    let logged = eval::SdcDriver::ExpertLog.name();
    for r in records
        .iter()
        .filter(|r| r.agent == logged && r.protocol == Protocol::Waymax)
    {
        if r.value(Metric::CollisionRate) == Some(1.0) {
            checks.logged_collides.push(r.scenario_id.clone());
        }
        if r.value(Metric::OffroadRate) == Some(1.0) {
            checks.logged_offroad.push(r.scenario_id.clone());
        }
    }
}

/// The report lines of the data checks.
pub fn checks_markdown(checks: &DataChecks, scenarios: usize) -> String {
    let list = |ids: &[String]| {
        let shown: Vec<&str> = ids.iter().take(12).map(String::as_str).collect();
        format!(
            "{}{}",
            shown.join(", "),
            if ids.len() > 12 { ", …" } else { "" }
        )
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "- {} of {scenarios} scenes have no road-edge points of type 15/16: their off-road and success \
         flags are **undefined** (left out of those rates, both protocols){}",
        checks.no_road_edges.len(),
        if checks.no_road_edges.is_empty() { String::new() } else { format!(": {}", list(&checks.no_road_edges)) }
    );
    let _ = writeln!(
        s,
        "- data quality: the logged SDC collides under Waymax's overlap rule in {} scene(s){}, and leaves \
         the road under Waymax's off-road rule in {}{} (kept, not dropped)",
        checks.logged_collides.len(),
        if checks.logged_collides.is_empty() { String::new() } else { format!(" ({})", list(&checks.logged_collides)) },
        checks.logged_offroad.len(),
        if checks.logged_offroad.is_empty() { String::new() } else { format!(" ({})", list(&checks.logged_offroad)) },
    );
    if checks.in_training > 0 {
        let _ = writeln!(
            s,
            "- **{} of these scenes are also training scenes** of this run: the set does not measure generalisation",
            checks.in_training
        );
    }
    s
}

/// Share of scenes (%) above which a metric that flags the logged driver measures the rule.
pub const RULE_FLAG_PCT: f64 = 10.0;

/// The outcomes the opening section tests against constant velocity.
const AGAINST_REFERENCE: [(Protocol, Outcome); 4] = [
    (Protocol::Waymax, Outcome::Metric(Metric::CollisionRate)),
    (Protocol::Waymax, Outcome::AtFaultCollision),
    (Protocol::Waymax, Outcome::Metric(Metric::OffroadRate)),
    (Protocol::Study, Outcome::Metric(Metric::OffroadRate)),
];

/// The set report's opening section: each learned agent against constant velocity on the same
/// scenes, paired over seeds (the reference's episode, deterministic, stands in for each of
/// the agent's seeds), with the constant-velocity and logged-driver rates beside.
pub fn against_references_markdown(
    records: &[EpisodeRecord],
    strata: &eval::Strata,
    base: &eval::AnalysisConfig,
) -> String {
    let cv = eval::SdcDriver::ConstantVelocity.name();
    let logged = eval::SdcDriver::ExpertLog.name();
    let mut learned: Vec<String> = Vec::new();
    let mut seeds: BTreeSet<u64> = BTreeSet::new();
    for r in records {
        if eval::ReferenceDriver::of_record_name(&r.agent).is_none() {
            if !learned.contains(&r.agent) {
                learned.push(r.agent.clone());
            }
            seeds.insert(r.seed);
        }
    }
    if learned.is_empty() {
        return "No learned agent was evaluated on this set.\n".to_string();
    }
    let mut paired: Vec<EpisodeRecord> =
        records.iter().filter(|r| r.agent != cv).cloned().collect();
    for r in records.iter().filter(|r| r.agent == cv) {
        for &s in &seeds {
            paired.push(EpisodeRecord {
                seed: s,
                ..r.clone()
            });
        }
    }
    let cfg = eval::AnalysisConfig {
        baseline: cv.clone(),
        compared: learned.clone(),
        ..base.clone()
    };
    let an = eval::Analysis::run(&paired, strata, &cfg);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Δ = agent − constant velocity on the same scenes (pp), mean over the agent's {} seed(s), 95 % \
         hierarchical-bootstrap interval over seeds and scenes; verdict by the run's rule (interval excludes 0 \
         and the sign-flip test over seeds, Holm-adjusted across the {} agents, rejects at α = {}): **beats** / \
         **worse** / not resolved. Rates of the whole set (stratum slot `{}`: the mean over its scenes).\n",
        seeds.len(),
        learned.len(),
        cfg.alpha,
        strata.slot_name(0)
    );
    let rate = |pa: &eval::study_stats::ProtocolAnalysis, agent: &str, o: Outcome| {
        pa.summary(agent, o, 0)
            .and_then(|sm| sm.mean.value)
            .map_or("–".to_string(), |v| format!("{v:.1}"))
    };
    let mut head = String::from("| agent |");
    let mut rule = String::from("|---|");
    for (p, o) in AGAINST_REFERENCE {
        let _ = write!(head, " {} {} |", p.name(), o.label());
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for who in [logged.as_str(), cv.as_str()] {
        let _ = write!(s, "| {who} |");
        for (p, o) in AGAINST_REFERENCE {
            let v = an
                .protocol(p)
                .map_or("–".to_string(), |pa| rate(pa, who, o));
            let _ = write!(s, " {v} |");
        }
        s.push('\n');
    }
    for agent in &learned {
        let _ = write!(s, "| {agent} |");
        for (p, o) in AGAINST_REFERENCE {
            let cell = an
                .protocol(p)
                .and_then(|pa| pa.effect(agent, o, 0).map(|e| (pa, e)))
                .map_or("–".to_string(), |(pa, e)| {
                    let verdict = match eval::effects::verdict(e, cfg.alpha) {
                        eval::effects::Verdict::Better => " **beats**",
                        eval::effects::Verdict::Worse => " **worse**",
                        eval::effects::Verdict::NotResolved => " not resolved",
                    };
                    let delta = match (e.delta.value, e.delta.interval) {
                        (Some(v), Some(iv)) => format!("{v:+.1} [{:+.1}, {:+.1}]", iv.lo, iv.hi),
                        (Some(v), None) => format!("{v:+.1}"),
                        _ => "–".to_string(),
                    };
                    format!("{} (Δ {delta}{verdict})", rate(pa, agent, o))
                });
            let _ = write!(s, " {cell} |");
        }
        s.push('\n');
    }
    s.push('\n');
    for (p, o) in AGAINST_REFERENCE {
        let Some(v) = an
            .protocol(p)
            .and_then(|pa| pa.summary(&logged, o, 0))
            .and_then(|sm| sm.mean.value)
        else {
            continue;
        };
        if v >= RULE_FLAG_PCT {
            let _ = writeln!(
                s,
                "- **{} {} flags the logged driver in {v:.1} % of the scenes**: on this set it measures the rule \
                 rather than the policy.",
                p.name(),
                o.label()
            );
        }
    }
    // Holm over the agents multiplies the smallest p by their number.
    let min_p = 1.0 / f64::powi(2.0, seeds.len() as i32 - 1);
    let min_holm = (min_p * learned.len() as f64).min(1.0);
    if min_holm > cfg.alpha {
        let _ = writeln!(
            s,
            "- With {} seed(s) the sign-flip test's smallest p is {min_p:.3}, {min_holm:.3} after Holm over the {} \
             agents, > α: no verdict can be reached here, whatever the effect.",
            seeds.len(),
            learned.len()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_and_configs_parse_and_bad_names_are_refused() {
        let s = EvalSetConfig::from_flag("womd-real=../shared/data/womd-real/,x.tfrecord").unwrap();
        assert_eq!(s.name, "womd-real");
        assert_eq!(s.data, vec!["../shared/data/womd-real/", "x.tfrecord"]);
        assert!(!s.optional);
        assert!(EvalSetConfig::from_flag("no-equals").is_err());
        assert!(EvalSetConfig::from_flag("a/b=x").is_err());
        assert!(EvalSetConfig::from_flag("a=").is_err());
        let twice = vec![s.clone(), s.clone()];
        assert!(validate_sets(&twice)
            .unwrap_err()
            .to_string()
            .contains("twice"));
        let gallery = EvalSetConfig {
            name: "gallery".into(),
            ..s.clone()
        };
        assert!(validate_sets(&[gallery]).is_err());
        let missing = EvalSetConfig {
            data: vec!["/nonexistent/womd-real/".into()],
            optional: true,
            ..s.clone()
        };
        match resolve(&missing).unwrap() {
            Resolved::Skipped(line) => assert!(
                line.contains("womd-real") && line.contains("skipped"),
                "{line}"
            ),
            Resolved::Files(_) => panic!("no files there"),
        }
        assert!(resolve(&EvalSetConfig {
            optional: false,
            ..missing
        })
        .is_err());
    }

    #[test]
    fn a_set_is_weighted_by_its_own_shares() {
        let strata = eval::Strata::from_scores(
            [("a", 5.0), ("b", 4.0), ("c", 3.0), ("d", 0.5)],
            1.0,
            0.1,
            "score",
        );
        let ids: BTreeSet<String> = ["a", "b", "c", "d"].map(String::from).into();
        let own = own_shares(strata, &ids);
        assert_eq!(own.prevalence, vec![0.75, 0.25]);
        assert!(
            own.source.contains("3 event, 1 mundane of 4 scenes"),
            "{}",
            own.source
        );
        let single = own_shares(eval::Strata::single(), &ids);
        assert_eq!(single.prevalence, vec![1.0]);
    }

    fn record(
        agent: &str,
        seed: u64,
        id: &str,
        collided: bool,
        protocol: Protocol,
    ) -> EpisodeRecord {
        let mut values = [Some(0.0); 9];
        values[Metric::CollisionRate.index()] = Some(f64::from(u8::from(collided)));
        values[Metric::SuccessRate.index()] = Some(f64::from(u8::from(!collided)));
        EpisodeRecord {
            scenario_id: id.into(),
            agent: agent.into(),
            seed,
            protocol,
            values,
            failure: None,
            collision_at_fault: collided.then_some(true),
            offroad_clauses: None,
            failure_cause: None,
        }
    }

    #[test]
    fn the_opening_section_pairs_each_seed_with_constant_velocity_and_notes_the_logged_driver() {
        let mut recs = Vec::new();
        for p in Protocol::ALL {
            for k in 0..40 {
                let id = format!("s{k:02}");
                recs.push(record("Constant velocity", 0, &id, k < 20, p));
                recs.push(record("Expert (log)", 0, &id, k < 8, p));
                for seed in 0..4 {
                    recs.push(record("CQL", seed, &id, k < 2, p));
                }
            }
        }
        let an = eval::AnalysisConfig {
            resamples: 200,
            ..eval::AnalysisConfig::default()
        };
        let md = against_references_markdown(&recs, &eval::Strata::single(), &an);
        // CQL collides in 5 % against constant velocity's 50 % on every seed: Δ = −45 pp.
        assert!(md.contains("| CQL | 5.0 (Δ -45.0"), "{md}");
        assert!(md.contains("| Constant velocity | 50.0 |"), "{md}");
        // The logged driver collides in 20 % of the scenes: that rule is marked.
        assert!(
            md.contains("waymax Collision (%) flags the logged driver in 20.0 %"),
            "{md}"
        );
        // Four seeds cannot pass α = 0.05 (smallest p 0.125).
        assert!(
            md.contains("not resolved") && md.contains("smallest p is 0.125"),
            "{md}"
        );
        let mut undefined = recs.clone();
        let ids: BTreeSet<String> = ["s00".to_string()].into();
        undefine_offroad(&mut undefined, &ids);
        assert!(undefined
            .iter()
            .filter(|r| r.scenario_id == "s00")
            .all(|r| r.value(Metric::OffroadRate).is_none()));
        let mut offroad = vec![record("CQL", 0, "s00", false, Protocol::Waymax)];
        offroad[0].failure_cause = Some("left_road_in_turn".into());
        undefine_offroad(&mut offroad, &ids);
        assert_eq!(
            offroad[0].failure_cause, None,
            "an off-road cause goes with the flag"
        );
        let mut checks = DataChecks::default();
        logged_driver_notes(&recs, &mut checks);
        assert_eq!(checks.logged_collides.len(), 8);
        let text = checks_markdown(&checks, 40);
        assert!(
            text.contains("collides under Waymax's overlap rule in 8 scene(s)"),
            "{text}"
        );
    }
}
