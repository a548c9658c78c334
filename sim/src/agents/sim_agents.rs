//! Behaviour of the objects other than the SDC.

use super::idm::{controls, idm_step, IdmParams, StepBoxes};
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

    /// The next state of every object these agents move (`[N]`): a non-SDC object valid at
    /// the current step, when they control others; `None` for the rest (the SDC, invalid
    /// objects, everything under log replay), whose next state the caller sets.
    pub fn moves(&self, state: &SimState) -> Vec<Option<KinematicState>> {
        let t = state.timestep;
        let sdc = state.scene.sdc_index();
        let moved =
            |o: usize| self.controls_others() && o != sdc && state.sim.valid[state.sim.idx(o, t)];
        // IDM's leader searches all read the same boxes at t: prepare them once.
        let boxes = matches!(self, Self::Idm(_)).then(|| StepBoxes::of(state));
        (0..state.sim.num_objects)
            .map(|o| {
                moved(o).then(|| {
                    let cur = state.sim.kinematic(o, t);
                    let replay = || state.log().kinematic(o, t + 1);
                    match (self, &boxes) {
                        (Self::LogReplay, _) => replay(),
                        (Self::ConstantVelocity, _) => KinematicState {
                            x: cur.x + cur.vel_x * DT,
                            y: cur.y + cur.vel_y * DT,
                            ..cur
                        },
                        (Self::Idm(p), Some(b)) if controls(&state.scene, o) => {
                            idm_step(state, o, p, b)
                        }
                        (Self::Idm(_), _) => replay(),
                    }
                })
            })
            .collect()
    }
}
