//! Episode stepping with Waymax's `MultiAgentEnvironment` semantics (`init_steps` 11,
//! new objects allowed after warm-up, controlled object = SDC).
//!
//! Reset fills the simulated trajectory with −1/invalid and copies log steps 0..=10;
//! the current step is 10. A step writes t+1 for every object: the controlled SDC takes
//! the bicycle update of its state at t; uncontrolled objects take their log state at
//! t+1; z, length, width and height carry over from step t. A controlled object valid
//! at t stays valid; every other object's validity at t+1 is its log validity, so
//! objects appearing later are injected from the log.

use std::sync::Arc;

use crate::agents::SimAgents;
use crate::dynamics::{forward, Action};
use crate::error::{Result, SimError};
use crate::state::{Scene, SimState, Trajectory};

/// Log steps copied at reset (0..=10).
pub const INIT_STEPS: usize = 11;
/// Steps of a WOMD episode after reset.
pub const EPISODE_STEPS: usize = 80;

/// Waymax's `reset`: log steps `0..INIT_STEPS` copied into an invalid trajectory.
pub fn reset(scene: Arc<Scene>) -> SimState {
    let log = &scene.log;
    let mut sim = Trajectory::filled_invalid(log.num_objects, log.num_steps);
    let init = INIT_STEPS.min(log.num_steps);
    for o in 0..log.num_objects {
        for t in 0..init {
            sim.copy_entry_from(log, o, t);
        }
    }
    SimState {
        scene,
        sim,
        timestep: init.saturating_sub(1),
    }
}

/// Advances `state` by one step. `sdc_action` is the SDC's action, `None` when the SDC
/// is not controlled (log replay).
pub fn step(state: &mut SimState, sdc_action: Option<Action>, agents: &SimAgents) -> Result<()> {
    let t = state.timestep;
    let num_steps = state.sim.num_steps;
    if t + 1 >= num_steps {
        return Err(SimError::PastEnd {
            scenario_id: state.scene.scenario_id.clone(),
            timestep: t,
            num_steps,
        });
    }
    let scene = Arc::clone(&state.scene);
    let log = &scene.log;
    let sdc = scene.sdc_index();
    // Sim agents read every object at t; compute their moves before writing t+1.
    let agent_moves = agents.moves(state);
    let sim = &mut state.sim;
    for (o, agent_move) in agent_moves.into_iter().enumerate() {
        let cur_i = sim.idx(o, t);
        let next_i = cur_i + 1;
        let log_next = log.kinematic(o, t + 1);
        let cur_valid = sim.valid[cur_i];
        let next = match (o == sdc, sdc_action, agent_move) {
            (true, Some(a), _) => {
                let mut s = forward(&sim.kinematic(o, t), a);
                s.valid = if cur_valid { true } else { log_next.valid };
                s
            }
            (false, _, Some(s)) => s,
            _ => log_next,
        };
        sim.set_kinematic(o, t + 1, &next);
        sim.z[next_i] = sim.z[cur_i];
        sim.length[next_i] = sim.length[cur_i];
        sim.width[next_i] = sim.width[cur_i];
        sim.height[next_i] = sim.height[cur_i];
    }
    state.timestep = t + 1;
    Ok(())
}
