//! Who drives the SDC during evaluation: a learned policy behind [`ObservationPolicy`]
//! (the orchestrator implements it for the CQL actor, so this crate needs no tch), or a
//! built-in reference. All of them run through sim's batched rollout: one policy call
//! per step serves every episode of the batch.

use std::sync::Arc;

use features::{extract_sim, Observation, SceneContext};
use rayon::prelude::*;
use sim::agents::{BatchPolicy, ConstantVelocityPolicy, ExpertActionPolicy, LogReplayPolicy};
use sim::{Action, SimState};

/// The error a policy may return; anything `Send + Sync` converts into it with `?`.
pub type PolicyError = Box<dyn std::error::Error + Send + Sync>;

/// A policy for the SDC acting on ego-frame observations, batched across episodes.
pub trait ObservationPolicy {
    /// One `[acceleration m/s², curvature 1/m]` action per observation, in order (rows may
    /// repeat: the evaluation pads every call to its batch size). The
    /// simulator clips actions to the action box; a non-finite action fails its episode.
    fn act(&mut self, obs: &[&Observation]) -> std::result::Result<Vec<[f32; 2]>, PolicyError>;

    /// The agent name written in the results (e.g. `CQL-H`).
    fn name(&self) -> &str;
}

/// Agent name of the logged-expert reference row.
pub const EXPERT_LOG_NAME: &str = "Expert (log)";
/// Agent name of the expert-action reference (inverse bicycle actions through the dynamics).
pub const EXPERT_ACTIONS_NAME: &str = "Expert (actions)";
/// Agent name of the constant-velocity reference row.
pub const CONSTANT_VELOCITY_NAME: &str = "Constant velocity";

/// What drives the SDC in an evaluation.
pub enum SdcDriver<'a> {
    /// The SDC replays its log exactly (Waymax's log-playback expert). This is the
    /// `Expert (log)` reference row: its collision and off-road rates are those of the
    /// log itself.
    ExpertLog,
    /// The SDC takes the clipped inverse-bicycle expert action of its log transition
    /// t → t+1 through the dynamics; it drifts from the log where the inverse is lossy
    /// (clipping, speeds below 0.6 m/s). Kept for comparison; not the reference row.
    ExpertActions,
    /// Zero acceleration and zero curvature: keeps the speed and heading it has at t = 10.
    ConstantVelocity,
    /// A learned policy on ego-frame observations.
    Policy(&'a mut dyn ObservationPolicy),
}

impl SdcDriver<'_> {
    /// The agent name written in the results.
    pub fn name(&self) -> String {
        match self {
            Self::ExpertLog => EXPERT_LOG_NAME.to_string(),
            Self::ExpertActions => EXPERT_ACTIONS_NAME.to_string(),
            Self::ConstantVelocity => CONSTANT_VELOCITY_NAME.to_string(),
            Self::Policy(p) => p.name().to_string(),
        }
    }
}

/// The drivers that need no trained agent (`--driver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReferenceDriver {
    /// [`SdcDriver::ExpertActions`].
    #[value(name = "expert_actions")]
    ExpertActions,
    /// [`SdcDriver::ExpertLog`].
    #[value(name = "expert_log")]
    ExpertLog,
    /// [`SdcDriver::ConstantVelocity`].
    #[value(name = "constant_velocity")]
    ConstantVelocity,
}

impl ReferenceDriver {
    /// Every reference driver.
    pub const ALL: [ReferenceDriver; 3] =
        [Self::ExpertLog, Self::ConstantVelocity, Self::ExpertActions];

    /// The reference whose records carry the driver name `name` ("Expert (log)", …), `None`
    /// for a learned agent.
    pub fn of_record_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.driver().name() == name)
    }

    /// The name the command line uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::ExpertActions => "expert_actions",
            Self::ExpertLog => "expert_log",
            Self::ConstantVelocity => "constant_velocity",
        }
    }

    /// The [`SdcDriver`] it names.
    pub fn driver<'a>(self) -> SdcDriver<'a> {
        match self {
            Self::ExpertActions => SdcDriver::ExpertActions,
            Self::ExpertLog => SdcDriver::ExpertLog,
            Self::ConstantVelocity => SdcDriver::ConstantVelocity,
        }
    }
}

/// Why one episode failed, and at which step (None: before the first step).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// The simulation step at which the episode failed (featurization, policy call or action);
    /// `None` when it failed before the first step (setup).
    pub step: Option<usize>,
    /// What went wrong, in words.
    pub reason: String,
}

/// Adapts an [`ObservationPolicy`] to sim's [`BatchPolicy`]: featurizes every live
/// episode (in parallel), makes one policy call for the batch and checks each action.
/// An episode whose featurization fails, whose action is not finite, or whose batch the
/// policy rejects is marked failed with the reason and step; from then on its SDC takes
/// the zero action (constant velocity) so the batch can go on, and it is never counted
/// as a success.
///
/// Every policy call gets at least `rows` observations: fewer live episodes are padded
/// with copies of the first one, whose actions are dropped. A row's action then does not
/// depend on how many other episodes share its call, so episodes evaluated in parts on
/// other machines equal those of one run (matrix kernels may sum in another order for
/// another row count).
pub struct ObservationAdapter<'a> {
    policy: &'a mut dyn ObservationPolicy,
    contexts: Vec<Arc<SceneContext>>,
    rows: usize,
    /// One slot per episode of the batch, in the order of the states passed to `act`.
    pub failures: Vec<Option<Failure>>,
}

impl<'a> ObservationAdapter<'a> {
    /// An adapter for a batch whose episode `i` is featurized with `contexts[i]`, calling
    /// the policy on `rows` observations at least (the evaluation's batch size).
    pub fn new(
        policy: &'a mut dyn ObservationPolicy,
        contexts: Vec<Arc<SceneContext>>,
        rows: usize,
    ) -> Self {
        let n = contexts.len();
        Self {
            policy,
            contexts,
            rows,
            failures: vec![None; n],
        }
    }
}

impl BatchPolicy for ObservationAdapter<'_> {
    fn act(&mut self, states: &[&SimState]) -> Vec<Action> {
        let mut actions = vec![Action::default(); states.len()];
        let step_of = |i: usize| states[i].timestep;
        if states.len() != self.contexts.len() {
            // The rollout always passes the whole batch; anything else fails every episode.
            for (i, slot) in self.failures.iter_mut().enumerate() {
                slot.get_or_insert(Failure {
                    step: states.get(i).map(|s| s.timestep),
                    reason: format!(
                        "batch of {} states for {} episodes",
                        states.len(),
                        self.contexts.len()
                    ),
                });
            }
            return actions;
        }
        let featurized: Vec<Option<std::result::Result<Observation, String>>> = states
            .par_iter()
            .zip(self.contexts.par_iter())
            .zip(self.failures.par_iter())
            .map(|((s, ctx), failed)| {
                failed
                    .is_none()
                    .then(|| extract_sim(ctx, s).map_err(|e| format!("featurization: {e}")))
            })
            .collect();
        let mut live = Vec::new();
        let mut obs = Vec::new();
        for (i, f) in featurized.into_iter().enumerate() {
            match f {
                Some(Ok(o)) => {
                    live.push(i);
                    obs.push(o);
                }
                Some(Err(reason)) => {
                    self.failures[i] = Some(Failure {
                        step: Some(step_of(i)),
                        reason,
                    })
                }
                None => {}
            }
        }
        if obs.is_empty() {
            return actions;
        }
        let mut rows: Vec<&Observation> = obs.iter().collect();
        rows.resize(self.rows.max(obs.len()), &obs[0]);
        let out = match self.policy.act(&rows) {
            Ok(out) if out.len() == rows.len() => Ok(out),
            Ok(out) => Err(format!(
                "policy returned {} actions for {} observations",
                out.len(),
                rows.len()
            )),
            Err(e) => Err(format!("policy error: {e}")),
        };
        match out {
            Ok(out) => {
                for (&i, a) in live.iter().zip(out) {
                    if a.iter().all(|v| v.is_finite()) {
                        actions[i] = Action {
                            accel: a[0],
                            curvature: a[1],
                        };
                    } else {
                        self.failures[i] = Some(Failure {
                            step: Some(step_of(i)),
                            reason: format!("non-finite action [{}, {}]", a[0], a[1]),
                        });
                    }
                }
            }
            Err(reason) => {
                for &i in &live {
                    self.failures[i] = Some(Failure {
                        step: Some(step_of(i)),
                        reason: reason.clone(),
                    });
                }
            }
        }
        actions
    }
}

/// The sim policy of a built-in reference driver (`None` for [`SdcDriver::Policy`]).
pub(crate) fn reference_policy(driver: &SdcDriver) -> Option<Box<dyn BatchPolicy + Send>> {
    match driver {
        SdcDriver::ExpertLog => Some(Box::new(LogReplayPolicy)),
        SdcDriver::ExpertActions => Some(Box::new(ExpertActionPolicy)),
        SdcDriver::ConstantVelocity => Some(Box::new(ConstantVelocityPolicy)),
        SdcDriver::Policy(_) => None,
    }
}
