//! Behaviour of the objects other than the SDC.

use super::idm::{idm_step, IdmParams};
use crate::dynamics::DT;
use crate::state::{KinematicState, SimState};

/// How the non-SDC objects move.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SimAgents {
    /// Every other object takes its log state at t+1 (Waymax's default; the golden setup).
    #[default]
    LogReplay,
    /// Objects valid at t keep their velocity and heading: x += vx·dt, y += vy·dt.
    ConstantVelocity,
    /// Objects valid at t follow their logged path at the IDM speed.
    Idm(IdmParams),
}

impl SimAgents {
    /// Whether this behaviour controls (rather than replays) non-SDC objects.
    pub fn controls_others(&self) -> bool {
        !matches!(self, Self::LogReplay)
    }

    /// The next state of a controlled non-SDC `object` that is valid at the current step.
    pub fn next_state(&self, state: &SimState, object: usize) -> KinematicState {
        let cur = state.sim.kinematic(object, state.timestep);
        match self {
            Self::LogReplay => state.log().kinematic(object, state.timestep + 1),
            Self::ConstantVelocity => KinematicState {
                x: cur.x + cur.vel_x * DT,
                y: cur.y + cur.vel_y * DT,
                ..cur
            },
            Self::Idm(p) => idm_step(state, object, p),
        }
    }
}
