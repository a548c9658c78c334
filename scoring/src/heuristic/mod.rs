//! Heuristic criticality (method §6.1–6.2): CQL-H per transition from five log-derived
//! components, CQL-HS per scenario from their aggregates. Pure functions of the scenario
//! log and a [`HeuristicConfig`]; no learned model and no dataset-wide normalisation.

pub mod components;
pub mod config;

use std::collections::HashSet;

use rayon::prelude::*;
use womd::Scenario;

pub use components::{scenario_components, Components, MapGrids};
pub use config::{HeuristicConfig, HeuristicWeights};

use crate::error::{Result, ScoringError};
use crate::keys::TransitionKeys;
use crate::scoreset::{ScenarioRow, ScoreKind, ScoreSet, TimestepTable};
use crate::stats::{clip01, mean, quantile, std_population};

/// Timestep component names, in order.
pub const COMPONENTS: [&str; 5] = ["volatility", "interaction", "offroad", "lane", "density"];
/// Scenario aggregate names, in order (same weights as the timestep components).
pub const SCENARIO_COMPONENTS: [&str; 5] = [
    "p99_volatility",
    "p99_interaction",
    "p99_offroad",
    "std_lane",
    "mean_density",
];

/// Scenarios scored in parallel per chunk (memory bound only; the output does not depend on it).
const CHUNK_SCENARIOS: usize = 64;

/// clip(Σ w_k·c_k) over the five components.
pub fn combine(c: &Components, w: &HeuristicWeights) -> f64 {
    clip01(c.iter().zip(w.as_array()).map(|(c, w)| c * w).sum())
}

/// The scenario aggregates over the valid steps: P_q(volatility), P_q(interaction),
/// P_q(offroad) (q = `scenario_quantile`, P99 by default), population std(lane),
/// mean(density). All zero when no step is valid.
pub fn aggregate(steps: &[Option<Components>], cfg: &HeuristicConfig) -> Components {
    let col = |k: usize| -> Vec<f64> { steps.iter().flatten().map(|c| c[k]).collect() };
    let q = cfg.scenario_quantile;
    [
        quantile(&col(0), q).unwrap_or(0.0),
        quantile(&col(1), q).unwrap_or(0.0),
        quantile(&col(2), q).unwrap_or(0.0),
        std_population(&col(3)).unwrap_or(0.0),
        mean(&col(4)).unwrap_or(0.0),
    ]
}

/// One scenario's heuristic scores at every step.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioHeuristic {
    /// The scenario id.
    pub id: String,
    /// Components per step (`None` where the SDC is invalid).
    pub steps: Vec<Option<Components>>,
    /// CQL-H per step (0 where the SDC is invalid).
    pub step_scores: Vec<f64>,
    /// The aggregates ([`SCENARIO_COMPONENTS`]).
    pub aggregates: Components,
    /// CQL-HS.
    pub scenario_score: f64,
}

/// Scores one scenario.
pub fn score_scenario(s: &Scenario, cfg: &HeuristicConfig) -> Result<ScenarioHeuristic> {
    let steps = scenario_components(s, cfg)?;
    let step_scores = steps
        .iter()
        .map(|c| c.as_ref().map_or(0.0, |c| combine(c, &cfg.weights)))
        .collect();
    let aggregates = aggregate(&steps, cfg);
    Ok(ScenarioHeuristic {
        id: s.id.clone(),
        scenario_score: combine(&aggregates, &cfg.weights),
        steps,
        step_scores,
        aggregates,
    })
}

fn rows_for(
    s: &Scenario,
    keys: &TransitionKeys,
    cfg: &HeuristicConfig,
) -> Result<(TimestepTable, ScenarioRow)> {
    let entry = keys.get(&s.id).ok_or_else(|| ScoringError::UnknownKey {
        scenario: s.id.clone(),
        t: None,
        context: "heuristic scoring input".into(),
    })?;
    let h = score_scenario(s, cfg)?;
    let mut rows = TimestepTable::with_capacity(COMPONENTS.len(), entry.steps.len());
    for &t in &entry.steps {
        let c = h.steps.get(t).copied().flatten().ok_or_else(|| {
            ScoringError::MalformedScenario {
                scenario: s.id.clone(),
                reason: format!("the dataset holds transition t = {t} but the SDC is not valid there in this log"),
            }
        })?;
        rows.push(&s.id, t, h.step_scores[t] as f32, &c.map(|v| v as f32));
    }
    let scenario = ScenarioRow {
        scenario_id: s.id.clone(),
        score: h.scenario_score as f32,
        components: h.aggregates.iter().map(|v| *v as f32).collect(),
    };
    Ok((rows, scenario))
}

/// CQL-H and CQL-HS for every key of `keys`, from a stream of scenarios (any order; scored
/// in parallel). A scenario not in `keys`, a repeated one, one whose log disagrees with
/// the keys, or a key scenario never seen is an error.
pub fn score_heuristic<I>(
    scenarios: I,
    keys: &TransitionKeys,
    cfg: &HeuristicConfig,
) -> Result<ScoreSet>
where
    I: IntoIterator<Item = Result<Scenario>>,
{
    cfg.validate()?;
    let mut seen: HashSet<String> = HashSet::new();
    let mut timestep = TimestepTable::with_capacity(COMPONENTS.len(), keys.num_transitions());
    let mut scenario = Vec::with_capacity(keys.num_scenarios());
    let mut chunk: Vec<Scenario> = Vec::with_capacity(CHUNK_SCENARIOS);
    let mut flush = |chunk: &mut Vec<Scenario>| -> Result<()> {
        let out: Vec<Result<(TimestepTable, ScenarioRow)>> =
            chunk.par_iter().map(|s| rows_for(s, keys, cfg)).collect();
        chunk.clear();
        for r in out {
            let (rows, srow) = r?;
            timestep.append(rows);
            scenario.push(srow);
        }
        Ok(())
    };
    for s in scenarios {
        let s = s?;
        if !seen.insert(s.id.clone()) {
            return Err(ScoringError::DuplicateScenario {
                scenario: s.id,
                context: "heuristic scoring input".into(),
            });
        }
        chunk.push(s);
        if chunk.len() == CHUNK_SCENARIOS {
            flush(&mut chunk)?;
        }
    }
    flush(&mut chunk)?;
    ScoreSet {
        kind: ScoreKind::Heuristic,
        config: crate::to_json(cfg)?,
        seed: None,
        source_fingerprint: keys.fingerprint(),
        derived: serde_json::json!({}),
        timestep_components: COMPONENTS.iter().map(|s| s.to_string()).collect(),
        scenario_components: SCENARIO_COMPONENTS.iter().map(|s| s.to_string()).collect(),
        timestep,
        scenario,
    }
    .finish(Some(keys))
}
