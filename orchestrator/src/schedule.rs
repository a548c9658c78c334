//! `orchestrator schedule-study`: trains agents under variants of a suite's training schedule
//! (each a patch of its `train` section) on the suite's data, scores and validation set, and
//! writes where each variant's closed-loop validation collision plateaus and how far it
//! spreads over seeds. Runs are the suite's own stage folders, so a variant equal to the
//! suite's schedule is the suite's training (trained once, used by both).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

use crate::config::{SuiteConfig, TrainSection};
use crate::convergence::{self, Convergence};
use crate::curves::AgentRuns;
use crate::stages::train::{train_runs, Agent, AgentDef};
use crate::suite::{prepare_training, SuitePaths};

/// What to train: agents, seeds and the schedule variants.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StudyPlan {
    /// The agents every variant trains (table names).
    pub agents: Vec<Agent>,
    /// Seeds per agent (the suite's first ones).
    pub seeds: usize,
    pub variants: Vec<Variant>,
}

/// One schedule: the suite's `train` section with `train` merged over it.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub name: String,
    /// What the variant changes, in words.
    pub note: String,
    /// A partial `train` section (nested mappings merge, other values replace).
    #[serde(default)]
    pub train: yaml_serde::Value,
    /// Other agents than the plan's (e.g. only those the change can affect).
    #[serde(default)]
    pub agents: Option<Vec<Agent>>,
    /// Other seeds per agent than the plan's.
    #[serde(default)]
    pub seeds: Option<usize>,
}

impl StudyPlan {
    pub fn from_file(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading schedule plan {}", path.display()))?;
        let plan: Self = yaml_serde::from_str(&text)
            .with_context(|| format!("parsing schedule plan {}", path.display()))?;
        if plan.variants.is_empty() {
            bail!("schedule plan {}: no variants", path.display());
        }
        Ok(plan)
    }
}

/// `patch` merged into `base`: mappings key by key, anything else replaced.
fn merge(base: &mut yaml_serde::Value, patch: &yaml_serde::Value) {
    match (base, patch) {
        (yaml_serde::Value::Mapping(b), yaml_serde::Value::Mapping(p)) => {
            for (k, v) in p {
                match b.get_mut(k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, p) if !p.is_null() => *b = p.clone(),
        _ => {}
    }
}

/// The suite's train section with a variant's patch (unknown fields are refused).
pub fn patched(base: &TrainSection, variant: &Variant) -> anyhow::Result<TrainSection> {
    let mut value = yaml_serde::to_value(base)?;
    merge(&mut value, &variant.train);
    yaml_serde::from_value(value)
        .with_context(|| format!("variant `{}`: its train patch", variant.name))
}

/// One variant's trained runs and their convergence.
struct VariantResult {
    variant: Variant,
    section: TrainSection,
    agents: Vec<AgentRuns>,
    rows: Vec<Convergence>,
}

pub fn run(
    cfg: &SuiteConfig,
    paths: &SuitePaths,
    plan: &StudyPlan,
    out: &Path,
) -> anyhow::Result<()> {
    let device = learn::device::select(cfg.train.device)?;
    // Every variant is checked before anything trains.
    let mut jobs = Vec::new();
    for v in &plan.variants {
        let section = patched(&cfg.train, v)?;
        let mut check = cfg.clone();
        check.train = section.clone();
        check
            .validate()
            .with_context(|| format!("variant `{}`", v.name))?;
        let defs: Vec<&'static AgentDef> = v
            .agents
            .as_ref()
            .unwrap_or(&plan.agents)
            .iter()
            .map(|a| a.def())
            .collect();
        let seeds = v.seeds.unwrap_or(plan.seeds);
        jobs.push((v.clone(), section, defs, seeds));
    }
    let setup = prepare_training(cfg, paths, device)?;
    let Some(validator) = &setup.sources.closed_loop else {
        bail!("a schedule study needs closed-loop validation (train.validation_rollouts > 0)");
    };
    let rollouts = validator.rollouts();
    let mut results = Vec::new();
    for (variant, section, defs, seeds) in jobs {
        println!("variant `{}`: {}", variant.name, variant.note);
        let runs: Vec<(&AgentDef, u64)> = (0..seeds as u64)
            .flat_map(|k| defs.iter().map(move |&a| (a, cfg.seed + k)))
            .collect();
        let dirs = train_runs(&paths.work, &setup.sources.data(), &section, &runs, device)?;
        let trained: Vec<(&'static str, u64, PathBuf)> = runs
            .iter()
            .zip(dirs)
            .map(|((a, s), d)| (a.name, *s, d))
            .collect();
        let agents = crate::curves::by_agent(&trained);
        let rows = convergence::of_agents(&agents, section.cql.steps, rollouts)?;
        results.push(VariantResult {
            variant,
            section,
            agents,
            rows,
        });
        // After every variant, so a study stopped later keeps what finished.
        write(out, cfg, plan, &results, rollouts)?;
    }
    println!("schedule study in {}", out.display());
    Ok(())
}

fn write(
    out: &Path,
    cfg: &SuiteConfig,
    plan: &StudyPlan,
    results: &[VariantResult],
    rollouts: usize,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut points = String::from(
        "variant,agent,seed,updates,val_cl_collision_pct,val_cl_offroad_pct,val_cl_success_pct,val_cl_progression_m,best_validation_updates\n",
    );
    let mut summary = String::from(
        "variant,agent,seeds,steps,bc_ramp_steps,batch_size,actor_lr,critic_lr,final_collision_mean,final_collision_sd,episode_sd,worst_seed_collision,final_success_mean,plateau_delta,plateau_lo,plateau_hi\n",
    );
    let mut md = format!(
        "# Schedule study on `{}`\n\n{} closed-loop validation scenarios per validation (study protocol). \
         Files: `schedule.csv` (every validation of every run), `summary.csv` (this table), \
         `schedule_<variant>.png` (validation collision, one line per seed, one panel per agent).\n",
        cfg.name, rollouts
    );
    for r in results {
        let c = &r.section.cql;
        for a in &r.agents {
            for (seed, dir) in &a.runs {
                let best = learn::train::RunFiles { dir: dir.clone() }
                    .read_best_validation()?
                    .map_or(String::new(), |b| b.updates.to_string());
                for p in convergence::read_points(dir)? {
                    points += &format!(
                        "{},{},{seed},{},{},{},{},{},{best}\n",
                        r.variant.name,
                        a.agent,
                        p.updates,
                        p.collision_pct,
                        p.offroad_pct,
                        p.success_pct,
                        p.progression_m
                    );
                }
            }
        }
        for row in &r.rows {
            summary += &format!(
                "{},{},{},{},{},{},{},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}\n",
                r.variant.name,
                row.agent,
                row.seeds,
                c.steps,
                c.bc_ramp_steps,
                c.batch_size,
                c.actor_lr,
                c.critic_lr,
                row.final_collision_mean,
                row.final_collision_sd,
                row.episode_sd,
                row.worst_collision,
                row.final_success_mean,
                row.plateau_delta,
                row.plateau_interval.0,
                row.plateau_interval.1
            );
        }
        md += &format!(
            "\n## `{}`: {}\n\n{} updates, batch {}, BC ramp {} updates ({:.0} % of the run), actor lr {}, critic lr {}.\n\n{}",
            r.variant.name,
            r.variant.note,
            c.steps,
            c.batch_size,
            c.bc_ramp_steps,
            100.0 * c.bc_ramp_steps as f64 / c.steps.max(1) as f64,
            c.actor_lr,
            c.critic_lr,
            convergence::markdown(&r.rows)
        );
        draw(out, r)?;
    }
    std::fs::write(out.join("schedule.csv"), points)?;
    std::fs::write(out.join("summary.csv"), summary)?;
    std::fs::write(out.join("summary.md"), md)?;
    std::fs::write(out.join("plan.yaml"), yaml_serde::to_string(plan)?)?;
    std::fs::write(out.join("config.yaml"), yaml_serde::to_string(cfg)?)?;
    Ok(())
}

/// `schedule_<variant>.png`: one panel per agent, its seeds' validation collision curves.
fn draw(out: &Path, r: &VariantResult) -> anyhow::Result<()> {
    let mut panels = Vec::new();
    for a in &r.agents {
        let mut series = Vec::new();
        for (seed, dir) in &a.runs {
            series.push(plot::Series {
                name: format!("seed {seed}"),
                points: convergence::read_points(dir)?
                    .iter()
                    .map(|p| (p.updates, p.collision_pct))
                    .collect(),
            });
        }
        panels.push(plot::LinePanel {
            title: a.agent.clone(),
            y_label: "val. collision (%)".into(),
            series,
        });
    }
    plot::line_panels(
        &out.join(format!("schedule_{}.png", r.variant.name)),
        &format!(
            "Closed-loop validation collision, variant `{}` (one line per seed)",
            r.variant.name
        ),
        "update",
        &panels,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variant(train: &str) -> Variant {
        Variant {
            name: "v".into(),
            note: "n".into(),
            train: yaml_serde::from_str(train).unwrap(),
            agents: None,
            seeds: None,
        }
    }

    #[test]
    fn a_patch_changes_only_what_it_names_and_refuses_unknown_fields() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/suite-tiny.yaml");
        let base = SuiteConfig::from_file(&path).unwrap().train;
        let p = patched(
            &base,
            &variant("cql: { bc_ramp_steps: 7, batch_size: 16 }\nvalidate_every: 3"),
        )
        .unwrap();
        assert_eq!(p.cql.bc_ramp_steps, 7);
        assert_eq!(p.cql.batch_size, 16);
        assert_eq!(p.validate_every, 3);
        assert_eq!(p.cql.steps, base.cql.steps);
        assert_eq!(p.cql.net, base.cql.net);
        assert_eq!(patched(&base, &variant("{}")).unwrap(), base);
        assert_eq!(patched(&base, &variant("")).unwrap(), base);
        let err = patched(&base, &variant("cql: { bc_ramp: 7 }")).unwrap_err();
        assert!(format!("{err:#}").contains("bc_ramp"), "{err:#}");
    }

    #[test]
    fn the_committed_plans_parse_and_an_unknown_agent_is_refused() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
        for name in ["schedule-study.yaml", "schedule-study-2.yaml"] {
            let plan = StudyPlan::from_file(&configs.join(name)).unwrap();
            assert!(plan.agents.contains(&Agent::CqlBc), "{name}");
        }
        let err = crate::config::tests::parse_error::<StudyPlan>(
            "agents: [CQL-H, CQL-Q]\nseeds: 1\nvariants: []",
        );
        assert!(
            err.contains("unknown agent `CQL-Q`") && err.contains("CQL-ARS"),
            "{err}"
        );
    }
}
