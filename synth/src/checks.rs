//! Acceptance checks on a finished scenario, with the simulator's own metric code
//! (`sim`'s Waymax overlap and offroad, and its bicycle-model inverse): the SDC and every
//! moving road vehicle must never overlap another object nor leave the road; in mundane
//! scenarios the SDC's expert actions must lie inside the action box. Parked cars and
//! pedestrians are exempt from the off-road check (they are off-road in real WOMD too),
//! and pairs of two exempt objects from the overlap check.

use sim::geometry::Box2;
use sim::metrics::overlap::has_overlap;
use sim::metrics::roadgraph::is_offroad;
use sim::spatial::NearestEdgeIndex;
use sim::{inverse_from_states, Action, KinematicState, MAX_ACCEL, MAX_CURVATURE};
use womd::Scenario;

/// Why a scenario was rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// Objects `a` and `b` (one of them the SDC or a moving vehicle) overlap.
    Overlap {
        /// The log step.
        step: usize,
        /// One object's index.
        a: usize,
        /// The other's.
        b: usize,
    },
    /// The SDC or a moving vehicle is off the road.
    Offroad {
        /// The log step.
        step: usize,
        /// The object's index.
        object: usize,
    },
    /// A mundane scenario's SDC expert action lies outside the action box.
    ActionOutOfBox {
        /// The step the action leaves.
        step: usize,
        /// (acceleration m/s², curvature 1/m).
        action: (f32, f32),
    },
    /// The SDC is not logged at this step (it drove off the map).
    SdcInvalid {
        /// The log step.
        step: usize,
    },
}

impl Violation {
    /// Short reason label used in the summary's rejection counts.
    pub fn label(&self, sdc: usize) -> &'static str {
        match self {
            Violation::Overlap { a, b, .. } if *a == sdc || *b == sdc => "sdc_overlap",
            Violation::Overlap { .. } => "vehicle_overlap",
            Violation::Offroad { object, .. } if *object == sdc => "sdc_offroad",
            Violation::Offroad { .. } => "vehicle_offroad",
            Violation::ActionOutOfBox { .. } => "mundane_action_out_of_box",
            Violation::SdcInvalid { .. } => "sdc_left_map",
        }
    }

    /// The step and the objects involved, with their poses, velocities and sizes.
    pub fn describe(&self, s: &Scenario) -> String {
        let object = |o: usize, t: usize| {
            let k = s.objects.idx(o, t);
            format!(
                "#{o}{} {:?} ({:.1}, {:.1}) yaw {:.2} v ({:.1}, {:.1}) {:.1}x{:.1}",
                if o == s.sdc_index { " [SDC]" } else { "" },
                s.objects.object_type[o],
                s.objects.x[k],
                s.objects.y[k],
                s.objects.yaw[k],
                s.objects.vel_x[k],
                s.objects.vel_y[k],
                s.objects.length[k],
                s.objects.width[k]
            )
        };
        let sdc = s.sdc_index;
        match *self {
            Violation::Overlap { step, a, b } => {
                format!("step {step}: {} / {}", object(a, step), object(b, step))
            }
            Violation::Offroad { step, object: o } => format!("step {step}: {}", object(o, step)),
            Violation::ActionOutOfBox { step, action } => format!(
                "step {step}: action (accel {:.2}, curvature {:.3}) {} -> {}",
                action.0,
                action.1,
                object(sdc, step),
                object(sdc, step + 1)
            ),
            Violation::SdcInvalid { step } => {
                format!("step {step}: {}", object(sdc, step.saturating_sub(1)))
            }
        }
    }
}

fn kin(s: &Scenario, o: usize, t: usize) -> KinematicState {
    let k = s.objects.idx(o, t);
    KinematicState {
        x: s.objects.x[k] as f32,
        y: s.objects.y[k] as f32,
        yaw: s.objects.yaw[k],
        vel_x: s.objects.vel_x[k],
        vel_y: s.objects.vel_y[k],
        valid: s.objects.valid[k],
    }
}

fn box_at(s: &Scenario, o: usize, t: usize) -> Box2 {
    let k = s.objects.idx(o, t);
    Box2 {
        x: s.objects.x[k] as f32,
        y: s.objects.y[k] as f32,
        yaw: s.objects.yaw[k],
        length: s.objects.length[k],
        width: s.objects.width[k],
    }
}

/// The SDC's unclipped expert actions for transitions t → t+1 (None where invalid).
pub fn sdc_actions(s: &Scenario) -> Vec<Option<Action>> {
    let o = s.sdc_index;
    (0..s.num_steps().saturating_sub(1))
        .map(|t| {
            let (a, valid) = inverse_from_states(&kin(s, o, t), &kin(s, o, t + 1));
            valid.then_some(a)
        })
        .collect()
}

/// A road-edge index for a scenario's map (sim's roadgraph conversion and k-d tree).
pub struct EdgeIndex {
    rg: sim::state::RoadgraphPoints,
    index: NearestEdgeIndex,
}

impl EdgeIndex {
    /// Builds the index of `s`'s map.
    pub fn new(s: &Scenario) -> Self {
        let rg = sim::convert::roadgraph_from_map_features(&s.map_features);
        let index = NearestEdgeIndex::build(&rg);
        Self { rg, index }
    }
    /// Waymax's offroad test of a box at height `z`.
    pub fn offroad(&self, b: &Box2, z: f32) -> bool {
        is_offroad(b, z, &self.rg, &self.index)
    }
}

/// First violation found, or None when the scenario is acceptable.
pub fn check(s: &Scenario, checked: &[bool], mundane: bool) -> Option<Violation> {
    let n = s.objects.num_objects;
    let t_n = s.num_steps();
    if let Some(step) = (0..t_n).find(|&t| !s.objects.valid[s.objects.idx(s.sdc_index, t)]) {
        return Some(Violation::SdcInvalid { step });
    }
    let edges = EdgeIndex::new(s);
    // A box identical to the previous step's has the same offroad verdict (stationary objects).
    let mut last_checked: Vec<Option<Box2>> = vec![None; n];
    for t in 0..t_n {
        let boxes: Vec<Option<Box2>> = (0..n)
            .map(|o| s.objects.valid[s.objects.idx(o, t)].then(|| box_at(s, o, t)))
            .collect();
        for a in 0..n {
            let Some(ba) = boxes[a] else { continue };
            if !checked[a] {
                continue;
            }
            if last_checked[a] != Some(ba) {
                if edges.offroad(&ba, s.objects.z[s.objects.idx(a, t)] as f32) {
                    return Some(Violation::Offroad { step: t, object: a });
                }
                last_checked[a] = Some(ba);
            }
            for (b, bb) in boxes.iter().enumerate() {
                let Some(bb) = bb else { continue };
                if b == a || (checked[b] && b < a) {
                    continue;
                }
                let r = ba.radius() + bb.radius();
                if (ba.x - bb.x).abs() > r || (ba.y - bb.y).abs() > r {
                    continue;
                }
                if has_overlap(&ba, bb) {
                    return Some(Violation::Overlap { step: t, a, b });
                }
            }
        }
    }
    if mundane {
        for (t, a) in sdc_actions(s).iter().enumerate() {
            if let Some(a) = a {
                if a.accel.abs() > MAX_ACCEL || a.curvature.abs() > MAX_CURVATURE {
                    return Some(Violation::ActionOutOfBox {
                        step: t,
                        action: (a.accel, a.curvature),
                    });
                }
            }
        }
    }
    None
}
