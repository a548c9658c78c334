//! Closed-loop evaluation: the SDC is driven for 80 steps from t = 10 on each scenario,
//! the other objects on log replay (default) or IDM, and both metric protocols are
//! computed on every episode. No episode is dropped: one that cannot be set up, or
//! whose policy fails, is recorded with the reason.

use std::collections::HashSet;
use std::sync::Arc;

use features::SceneContext;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim::agents::{BatchPolicy, IdmParams, SimAgents};
use sim::convert::{scene_from_scenario, ConvertOptions};
use sim::env::{EPISODE_STEPS, INIT_STEPS};
use sim::metrics::MetricSet;
use sim::rollout::{Episode, RolloutConfig};
use sim::state::{Scene, Trajectory};
use womd::Scenario;

use crate::backend::{rollout_batch, NativeBackend, StepBackend};
use crate::error::{EvalError, Result};
use crate::map::MapInfo;
use crate::metrics::{self, EpisodeView, Metric, MetricValues, Protocol, ProtocolResult};
use crate::policy::{reference_policy, Failure, ObservationAdapter, SdcDriver};

/// Steps a scenario must have: 10 history steps, the current step and 80 future steps.
pub const SCENARIO_STEPS: usize = INIT_STEPS + EPISODE_STEPS;

/// How the objects other than the SDC move (config `eval.sim_agents`, `--sim-agents`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum SimAgentsChoice {
    /// Every other object replays its log (the study's protocol).
    #[default]
    #[value(name = "log_replay")]
    LogReplay,
    /// Other objects follow their logged path at the IDM speed (Waymax's defaults).
    Idm,
}

impl std::fmt::Display for SimAgentsChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl SimAgentsChoice {
    /// The name configs, the command line and output folders use.
    pub fn name(self) -> &'static str {
        self.to_sim().name()
    }

    pub(crate) fn to_sim(self) -> SimAgents {
        match self {
            Self::LogReplay => SimAgents::LogReplay,
            Self::Idm => SimAgents::Idm(IdmParams::default()),
        }
    }
}

/// What an evaluation runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalConfig {
    /// How the objects other than the SDC move.
    pub sim_agents: SimAgentsChoice,
    /// The agent's training seed: a label copied into every record (0 for references).
    pub seed: u64,
    /// Episodes stepped together (one policy call per step serves them all); bounds memory.
    pub batch_size: usize,
    /// Scenario ids whose whole rollout is kept (for rollout logs and pictures).
    pub keep_rollouts: Vec<String>,
    /// Object / roadgraph / signal padding, Waymax's defaults.
    pub convert: ConvertOptions,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            sim_agents: SimAgentsChoice::LogReplay,
            seed: 0,
            batch_size: 64,
            keep_rollouts: Vec::new(),
            convert: ConvertOptions::default(),
        }
    }
}

/// One episode under one protocol: the row of the per-episode CSV.
/// Serialisable without loss (`serde_json` with `float_roundtrip`), so records evaluated in
/// parts on other machines merge into exactly the records of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// The WOMD scenario id.
    pub scenario_id: String,
    /// The driver's name ([`SdcDriver::name`]).
    pub agent: String,
    /// The agent's training seed ([`EvalConfig::seed`]; 0 for references).
    pub seed: u64,
    /// The protocol `values` follow.
    pub protocol: Protocol,
    /// The nine metrics; flags 0/1. A failed episode has success 0; one that failed
    /// before simulating has every other metric undefined.
    pub values: MetricValues,
    /// Why and when the episode failed; `None` for a clean episode.
    pub failure: Option<Failure>,
    /// Whether the SDC is at fault for its first collision under this protocol
    /// ([`metrics::attribution`]); `None` without a collision or when the episode failed
    /// before simulating (and in records written before attribution existed).
    #[serde(default)]
    pub collision_at_fault: Option<bool>,
    /// The first step of each clause of the study protocol's off-road rule (study records
    /// of simulated episodes; `None` otherwise and in records written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offroad_clauses: Option<crate::metrics::OffroadClauses>,
    /// Why the episode failed under this protocol ([`crate::cause::Cause::name`]); `None`
    /// for an episode the protocol flags nothing in, one that failed before simulating, and
    /// records written before causes existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_cause: Option<String>,
}

impl EpisodeRecord {
    /// The value of `m`.
    pub fn value(&self, m: Metric) -> Option<f64> {
        self.values[m.index()]
    }
    /// Whether the episode counts as a success (never when it failed).
    pub fn is_success(&self) -> bool {
        self.failure.is_none() && self.value(Metric::SuccessRate) == Some(1.0)
    }
    /// The at-fault collision flag: 1 when the SDC collided and is at fault, 0 when it did
    /// not collide or is not at fault; `None` when the collision flag is undefined, or it
    /// collided without an attribution (records from before attribution).
    pub fn at_fault_collision(&self) -> Option<f64> {
        if self.value(Metric::CollisionRate)? == 0.0 {
            return Some(0.0);
        }
        self.collision_at_fault.map(f64::from)
    }
}

/// A kept rollout: everything the rollout logs and pictures (the `render` crate) draw.
#[derive(Debug, Clone)]
pub struct Rollout {
    /// The WOMD scenario id.
    pub scenario_id: String,
    /// The driver's name ([`SdcDriver::name`]).
    pub agent: String,
    /// The agent's training seed ([`EvalConfig::seed`]).
    pub seed: u64,
    /// The converted simulator scene (padded objects, roadgraph, signals, log).
    pub scene: Arc<Scene>,
    /// The simulated trajectory `[N, 91]`.
    pub sim: Trajectory,
    /// The scenario's map as the metrics and drawings read it.
    pub map: Arc<MapInfo>,
    /// The episode's `waymax` protocol result, per-step flags included.
    pub waymax: ProtocolResult,
    /// The episode's `study` protocol result, per-step flags included.
    pub study: ProtocolResult,
    /// Why and when the episode failed; `None` for a clean episode.
    pub failure: Option<Failure>,
}

/// The result of [`evaluate`].
#[derive(Debug, Clone, Default)]
pub struct EvalOutput {
    /// Two records per scenario (waymax, then study), in input order.
    pub records: Vec<EpisodeRecord>,
    /// The rollouts of [`EvalConfig::keep_rollouts`], in input order.
    pub rollouts: Vec<Rollout>,
}

impl EvalOutput {
    /// Number of failed episodes (each episode counted once).
    pub fn failures(&self) -> usize {
        self.records
            .iter()
            .filter(|r| r.protocol == Protocol::Waymax && r.failure.is_some())
            .count()
    }
}

pub(crate) struct Prepared {
    pub(crate) scene: Arc<Scene>,
    map: Arc<MapInfo>,
    ctx: Option<Arc<SceneContext>>,
}

pub(crate) fn prepare(
    s: &Scenario,
    need_ctx: bool,
    convert: &ConvertOptions,
) -> std::result::Result<Prepared, String> {
    if s.num_steps() != SCENARIO_STEPS {
        return Err(format!(
            "scenario has {} steps, evaluation needs {SCENARIO_STEPS}",
            s.num_steps()
        ));
    }
    let scene = scene_from_scenario(s, convert).map_err(|e| format!("simulator state: {e}"))?;
    let ctx = if need_ctx {
        Some(Arc::new(
            SceneContext::new(s).map_err(|e| format!("scene context: {e}"))?,
        ))
    } else {
        None
    };
    Ok(Prepared {
        scene: Arc::new(scene),
        map: Arc::new(MapInfo::new(s)),
        ctx,
    })
}

/// Runs one closed-loop episode per scenario with `driver` on the SDC and returns both
/// protocols' records for each (see the module docs), on the native simulator. Errors
/// are reserved for a batch that cannot be stepped at all; per-episode problems become
/// [`Failure`]s.
pub fn evaluate(scenarios: &[Scenario], driver: SdcDriver, cfg: &EvalConfig) -> Result<EvalOutput> {
    evaluate_with(scenarios, driver, cfg, &mut NativeBackend)
}

/// [`evaluate`] with the episodes stepped by `backend`.
pub fn evaluate_with(
    scenarios: &[Scenario],
    mut driver: SdcDriver,
    cfg: &EvalConfig,
    backend: &mut dyn StepBackend,
) -> Result<EvalOutput> {
    if cfg.batch_size == 0 {
        return Err(EvalError::Input("batch_size must be at least 1".into()));
    }
    let agent = driver.name();
    let keep: HashSet<&str> = cfg.keep_rollouts.iter().map(String::as_str).collect();
    let rollout_cfg = RolloutConfig {
        num_steps: EPISODE_STEPS,
        sim_agents: cfg.sim_agents.to_sim(),
        metrics: MetricSet::NONE,
    };
    let need_ctx = matches!(driver, SdcDriver::Policy(_));
    let mut out = EvalOutput::default();
    for chunk in scenarios.chunks(cfg.batch_size) {
        let prepared: Vec<std::result::Result<Prepared, String>> = chunk
            .par_iter()
            .map(|s| prepare(s, need_ctx, &cfg.convert))
            .collect();
        let live: Vec<usize> = (0..chunk.len()).filter(|&i| prepared[i].is_ok()).collect();
        let ready: Vec<&Prepared> = prepared.iter().filter_map(|p| p.as_ref().ok()).collect();
        let (episodes, failures) =
            roll(&ready, &mut driver, &rollout_cfg, cfg.batch_size, backend)?;
        // Per episode of the chunk: (records, kept rollout).
        let scored: Vec<(Vec<EpisodeRecord>, Option<Rollout>)> = (0..chunk.len())
            .into_par_iter()
            .map(|i| {
                let id = chunk[i].id.clone();
                match &prepared[i] {
                    Err(reason) => {
                        let failure = Failure {
                            step: None,
                            reason: reason.clone(),
                        };
                        let recs = Protocol::ALL
                            .iter()
                            .map(|&protocol| {
                                let mut values: MetricValues = [None; 9];
                                values[Metric::SuccessRate.index()] = Some(0.0);
                                EpisodeRecord {
                                    scenario_id: id.clone(),
                                    agent: agent.clone(),
                                    seed: cfg.seed,
                                    protocol,
                                    values,
                                    failure: Some(failure.clone()),
                                    collision_at_fault: None,
                                    offroad_clauses: None,
                                    failure_cause: None,
                                }
                            })
                            .collect();
                        (recs, None)
                    }
                    Ok(p) => {
                        let k = live.iter().position(|&j| j == i).unwrap_or(0);
                        let ep = &episodes[k];
                        let failure = failures.get(k).cloned().flatten();
                        let view = EpisodeView {
                            scene: &p.scene,
                            sim: &ep.state.sim,
                            map: &p.map,
                        };
                        let waymax = metrics::waymax::evaluate(&view);
                        let study = metrics::study::evaluate(&view);
                        let recs = [(Protocol::Waymax, &waymax), (Protocol::Study, &study)]
                            .iter()
                            .map(|(protocol, r)| {
                                let mut values = r.values;
                                if failure.is_some() {
                                    values[Metric::SuccessRate.index()] = Some(0.0);
                                }
                                EpisodeRecord {
                                    scenario_id: id.clone(),
                                    agent: agent.clone(),
                                    seed: cfg.seed,
                                    protocol: *protocol,
                                    values,
                                    failure: failure.clone(),
                                    collision_at_fault: r.collision_at_fault,
                                    offroad_clauses: r.offroad_clauses,
                                    failure_cause: crate::cause::cause(&view, *protocol, r)
                                        .map(|c| c.name().to_string()),
                                }
                            })
                            .collect();
                        let kept = keep.contains(id.as_str()).then(|| Rollout {
                            scenario_id: id.clone(),
                            agent: agent.clone(),
                            seed: cfg.seed,
                            scene: Arc::clone(&p.scene),
                            sim: ep.state.sim.clone(),
                            map: Arc::clone(&p.map),
                            waymax: waymax.clone(),
                            study: study.clone(),
                            failure: failure.clone(),
                        });
                        (recs, kept)
                    }
                }
            })
            .collect();
        for (recs, kept) in scored {
            out.records.extend(recs);
            out.rollouts.extend(kept);
        }
    }
    Ok(out)
}

/// Rolls out the prepared episodes with `driver` on `backend`: the episodes and, per
/// episode, the policy failure (if any). A learned policy is called on `policy_rows`
/// observations at least ([`ObservationAdapter`]).
pub(crate) fn roll(
    ready: &[&Prepared],
    driver: &mut SdcDriver,
    rollout_cfg: &RolloutConfig,
    policy_rows: usize,
    backend: &mut dyn StepBackend,
) -> Result<(Vec<Episode>, Vec<Option<Failure>>)> {
    if ready.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let scenes: Vec<Arc<Scene>> = ready.iter().map(|p| Arc::clone(&p.scene)).collect();
    match driver {
        SdcDriver::Policy(p) => {
            let ctxs = ready.iter().filter_map(|p| p.ctx.clone()).collect();
            let mut adapter = ObservationAdapter::new(&mut **p, ctxs, policy_rows);
            let eps = rollout_batch(backend, &scenes, &mut adapter, rollout_cfg)
                .map_err(|e| backend_err(&*backend, e))?;
            Ok((eps, adapter.failures))
        }
        other => {
            let mut policy: Box<dyn BatchPolicy + Send> = reference_policy(other)
                .ok_or_else(|| EvalError::Input("no reference policy".into()))?;
            let eps = rollout_batch(backend, &scenes, policy.as_mut(), rollout_cfg)
                .map_err(|e| backend_err(&*backend, e))?;
            let n = eps.len();
            Ok((eps, vec![None; n]))
        }
    }
}

fn backend_err(backend: &dyn StepBackend, source: crate::backend::BackendError) -> EvalError {
    EvalError::Backend {
        backend: backend.name().to_string(),
        source,
    }
}

/// The evaluation set: `n` scenario ids drawn without replacement by a seeded shuffle of
/// the sorted ids (all of them when `n` ≥ their number), returned sorted.
pub fn sample_ids(ids: &[String], n: usize, seed: u64) -> Vec<String> {
    let mut sorted: Vec<String> = ids.to_vec();
    sorted.sort();
    sorted.dedup();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sorted.shuffle(&mut rng);
    sorted.truncate(n);
    sorted.sort();
    sorted
}
