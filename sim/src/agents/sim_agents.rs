//! Behaviour of the objects other than the SDC.

use super::idm::{controls, idm_step, IdmParams};
use crate::dynamics::DT;
use crate::state::{KinematicState, Scene, SimState};

/// How the non-SDC objects move.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SimAgents {
    /// Every other object takes its log state at t+1 (Waymax's default; the golden setup).
    #[default]
    LogReplay,
    /// Objects valid at t keep their velocity and heading: x += vx·dt, y += vy·dt.
    ConstantVelocity,
    /// Waymax's `IDMRoutePolicy`: the objects it controls ([`SimAgents::controlled_objects`])
    /// follow their logged route at the IDM speed; the others replay their log.
    Idm(IdmParams),
}

impl SimAgents {
    /// The name used on the command line and in configs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::LogReplay => "log_replay",
            Self::ConstantVelocity => "constant_velocity",
            Self::Idm(_) => "idm",
        }
    }

    /// Whether this behaviour controls (rather than replays) non-SDC objects.
    pub fn controls_others(&self) -> bool {
        !matches!(self, Self::LogReplay)
    }

    /// Which objects of `scene` these sim agents control (`[N]`; never the SDC).
    pub fn controlled_objects(&self, scene: &Scene) -> Vec<bool> {
        let sdc = scene.sdc_index();
        (0..scene.num_objects())
            .map(|o| match self {
                Self::LogReplay => false,
                Self::ConstantVelocity => o != sdc,
                Self::Idm(_) => controls(scene, o),
            })
            .collect()
    }

    /// The next state of a non-SDC `object` that is valid at the current step (its log
    /// state at t+1 when these agents do not control it).
    pub fn next_state(&self, state: &SimState, object: usize) -> KinematicState {
        let cur = state.sim.kinematic(object, state.timestep);
        let replay = || state.log().kinematic(object, state.timestep + 1);
        match self {
            Self::LogReplay => replay(),
            Self::ConstantVelocity => KinematicState {
                x: cur.x + cur.vel_x * DT,
                y: cur.y + cur.vel_y * DT,
                ..cur
            },
            Self::Idm(p) => {
                if controls(&state.scene, object) {
                    idm_step(state, object, p)
                } else {
                    replay()
                }
            }
        }
    }
}
