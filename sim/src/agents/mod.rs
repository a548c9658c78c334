//! Who moves the objects: the batch policy interface for the controlled SDC and its
//! built-in policies, and the sim agents that may drive the other objects (log replay
//! by default, constant velocity, IDM along the logged route).

pub mod idm;
pub mod sim_agents;

pub use idm::IdmParams;
pub use sim_agents::SimAgents;

use crate::dynamics::{inverse, Action};
use crate::state::SimState;

/// A policy for the SDC that acts on a whole batch of episodes at once, so a neural
/// policy can run one batched inference per simulation step. The rollout calls `act`
/// once per step with every unfinished episode's state and steps the episodes (and
/// computes their metrics) in parallel between calls.
pub trait BatchPolicy {
    /// One bicycle action for the SDC of each state, in order.
    fn act(&mut self, states: &[&SimState]) -> Vec<Action>;

    /// Whether the SDC takes the dynamics update. When false the SDC replays its log
    /// like an uncontrolled object and `act` is not called.
    fn controls_sdc(&self) -> bool {
        true
    }
}

/// Expert log replay: the SDC is not controlled and follows its log exactly
/// (zero log divergence).
#[derive(Debug, Clone, Copy, Default)]
pub struct LogReplayPolicy;

impl BatchPolicy for LogReplayPolicy {
    fn act(&mut self, states: &[&SimState]) -> Vec<Action> {
        vec![Action::default(); states.len()]
    }

    fn controls_sdc(&self) -> bool {
        false
    }
}

/// The expert's bicycle actions: the clipped inverse of the SDC's log transition
/// t → t+1 (zero where either step is invalid), applied through the dynamics.
#[derive(Debug, Clone, Copy, Default)]
pub struct ExpertActionPolicy;

impl BatchPolicy for ExpertActionPolicy {
    fn act(&mut self, states: &[&SimState]) -> Vec<Action> {
        states
            .iter()
            .map(|s| inverse(s.log(), s.scene.sdc_index(), s.timestep as i64).0)
            .collect()
    }
}

/// Constant velocity in the action space: zero acceleration and zero curvature, so the
/// SDC keeps its speed and its box heading.
#[derive(Debug, Clone, Copy, Default)]
pub struct ConstantVelocityPolicy;

impl BatchPolicy for ConstantVelocityPolicy {
    fn act(&mut self, states: &[&SimState]) -> Vec<Action> {
        vec![Action::default(); states.len()]
    }
}

/// A fixed open-loop action sequence, indexed by `timestep − start_timestep` (the same
/// for every episode); steps past its end get zero actions.
#[derive(Debug, Clone, Default)]
pub struct ScriptedPolicy {
    /// The actions, one per step from `start_timestep` on.
    pub actions: Vec<Action>,
    /// The step at which `actions[0]` is applied.
    pub start_timestep: usize,
}

impl BatchPolicy for ScriptedPolicy {
    fn act(&mut self, states: &[&SimState]) -> Vec<Action> {
        states
            .iter()
            .map(|s| {
                s.timestep
                    .checked_sub(self.start_timestep)
                    .and_then(|k| self.actions.get(k).copied())
                    .unwrap_or_default()
            })
            .collect()
    }
}
