//! One scenario's transitions: observations at every step that is part of a transition,
//! expert actions, rewards and `done`.
//!
//! A transition exists at t where the SDC is valid at t and t+1. Each step that starts
//! or ends a transition gets one observation; the transition at t reads its next
//! observation from step t+1.

use womd::Scenario;

use crate::actions::{expert_action, Action, DT_S_F64};
use crate::context::SceneContext;
use crate::error::Result;
use crate::extract::extract;
use crate::layout::Observation;
use crate::reward::{reward_components, RewardConfig, RewardInputs, NUM_REWARD_COMPONENTS};
use crate::view::{LogView, WorldView};

/// The transition data of a step that starts a transition.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionData {
    /// Clipped expert action.
    pub action: Action,
    /// Weighted sum of `components`.
    pub reward: f32,
    /// Weighted reward components (see [`crate::reward::REWARD_COMPONENT_NAMES`]).
    pub components: [f32; NUM_REWARD_COMPONENTS],
    /// The scenario's last transition.
    pub done: bool,
}

/// One stored step: its observation and, if a transition starts here, the transition.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The step t.
    pub t: usize,
    /// The observation at t.
    pub obs: Observation,
    /// The transition from t to t+1, `None` when this step only ends one.
    pub transition: Option<TransitionData>,
}

/// All stored steps of one scenario, ascending in t.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSteps {
    /// Scenario id.
    pub scenario_id: String,
    /// The stored steps, ascending in t.
    pub steps: Vec<StepRecord>,
}

impl ScenarioSteps {
    /// Number of transitions.
    pub fn num_transitions(&self) -> usize {
        self.steps.iter().filter(|s| s.transition.is_some()).count()
    }
}

/// Logged SDC speed at each step, `None` where invalid.
fn logged_speeds(scenario: &Scenario) -> Vec<Option<f64>> {
    let o = &scenario.objects;
    (0..o.num_steps)
        .map(|t| {
            let i = o.idx(scenario.sdc_index, t);
            o.valid[i].then(|| (o.vel_x[i] as f64).hypot(o.vel_y[i] as f64))
        })
        .collect()
}

/// Logged jerk j_t = (g_t − g_{t−1})/dt with g_t = (v_{t+1} − v_t)/dt; 0 unless t−1, t, t+1 are valid.
pub fn logged_jerk(speeds: &[Option<f64>], t: usize) -> f64 {
    let dt = DT_S_F64;
    let get = |k: usize| speeds.get(k).copied().flatten();
    match (t.checked_sub(1).and_then(get), get(t), get(t + 1)) {
        (Some(vm), Some(v), Some(vp)) => ((vp - v) / dt - (v - vm) / dt) / dt,
        _ => 0.0,
    }
}

/// Centre distances from the SDC to every other valid object at `t`.
fn agent_distances(view: &impl WorldView, t: usize) -> Vec<f64> {
    let sdc = view.sdc_index();
    let Some(ego) = view.state(sdc, t) else {
        return Vec::new();
    };
    (0..view.num_objects())
        .filter(|&i| i != sdc)
        .filter_map(|i| view.state(i, t))
        .map(|s| (s.x - ego.x).hypot(s.y - ego.y))
        .collect()
}

/// Featurizes every transition of a logged scenario.
pub fn featurize_scenario(scenario: &Scenario, reward: &RewardConfig) -> Result<ScenarioSteps> {
    let ctx = SceneContext::new(scenario)?;
    let view = LogView::new(scenario);
    let speeds = logged_speeds(scenario);
    let n = speeds.len();
    let valid = |t: usize| t < n && speeds[t].is_some();
    let starts: Vec<usize> = (0..n.saturating_sub(1))
        .filter(|&t| valid(t) && valid(t + 1))
        .collect();
    let last = starts.last().copied();

    let mut steps = Vec::with_capacity(starts.len() + 1);
    for t in 0..n {
        let starts_here = valid(t) && valid(t + 1);
        let ends_here = t > 0 && valid(t) && valid(t - 1);
        if !(starts_here || ends_here) {
            continue;
        }
        let obs = extract(&ctx, &view, t)?;
        let transition = if starts_here {
            let action = expert_action(scenario, t).unwrap_or_default();
            let components = reward_components(
                reward,
                &RewardInputs {
                    obs: &obs,
                    accel: action.accel as f64,
                    jerk: logged_jerk(&speeds, t),
                    agent_distances: &agent_distances(&view, t),
                },
            );
            Some(TransitionData {
                action,
                reward: components.iter().sum::<f64>() as f32,
                components: components.map(|c| c as f32),
                done: Some(t) == last,
            })
        } else {
            None
        };
        steps.push(StepRecord { t, obs, transition });
    }
    Ok(ScenarioSteps {
        scenario_id: scenario.id.clone(),
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jerk_from_speeds() {
        // Speeds 10, 10.2, 10.6: g_{t-1} = 2, g_t = 4 → j = 20 m/s³.
        let v = [Some(10.0), Some(10.2), Some(10.6)];
        assert!((logged_jerk(&v, 1) - 20.0).abs() < 1e-9 * 1e4);
        assert_eq!(logged_jerk(&v, 0), 0.0);
        assert_eq!(logged_jerk(&[None, Some(1.0), Some(2.0)], 1), 0.0);
    }
}
