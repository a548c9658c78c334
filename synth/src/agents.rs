//! Road users: their boxes, routes through the lane graph, lateral profiles (lane changes as
//! smooth offsets along the route), car-following parameters and event scripts.

use crate::geom::{smoothstep, Pose};
use crate::map::RoadMap;

/// What kind of road user an agent is (maps to the WOMD object type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgentKind {
    Vehicle,
    Cyclist,
    Pedestrian,
}

impl AgentKind {
    pub fn object_type(self) -> womd::ObjectType {
        match self {
            AgentKind::Vehicle => womd::ObjectType::Vehicle,
            AgentKind::Cyclist => womd::ObjectType::Cyclist,
            AgentKind::Pedestrian => womd::ObjectType::Pedestrian,
        }
    }
}

/// Intelligent Driver Model parameters (Treiber et al.) plus a physical braking limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Idm {
    /// Desired speed (m/s).
    pub v0: f64,
    /// Time headway (s).
    pub headway_s: f64,
    /// Minimum gap (m).
    pub min_gap_m: f64,
    /// Maximum acceleration (m/s²).
    pub accel: f64,
    /// Comfortable deceleration (m/s²).
    pub decel: f64,
    /// Hardest braking the agent can do (m/s²).
    pub max_decel: f64,
}

impl Idm {
    /// IDM acceleration at speed `v` with an optional leader (gap, leader speed).
    pub fn accel(&self, v: f64, leader: Option<(f64, f64)>) -> f64 {
        let free = if self.v0 > 0.1 {
            1.0 - (v / self.v0).powi(4)
        } else {
            -1.0
        };
        let interaction = match leader {
            Some((gap, v_lead)) => {
                let s_star = self.min_gap_m
                    + (v * self.headway_s
                        + v * (v - v_lead) / (2.0 * (self.accel * self.decel).sqrt()))
                    .max(0.0);
                (s_star / gap.max(0.1)).powi(2)
            }
            None => 0.0,
        };
        (self.accel * (free - interaction)).clamp(-self.max_decel, self.accel)
    }
}

/// A sequence of connected lanes, addressed by arc length from the route start.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub lanes: Vec<usize>,
    /// Route arc length at the start of each lane, and the total as the last entry.
    pub cum: Vec<f64>,
}

impl Route {
    pub fn new(map: &RoadMap, lanes: Vec<usize>) -> Self {
        let mut cum = vec![0.0];
        for &l in &lanes {
            cum.push(cum[cum.len() - 1] + map.lanes[l].path.length());
        }
        Self { lanes, cum }
    }
    pub fn length(&self) -> f64 {
        self.cum[self.cum.len() - 1]
    }
    /// Index into `lanes` of the lane holding route arc length `s` (clamped).
    pub fn lane_at(&self, s: f64) -> usize {
        let i = self.cum.partition_point(|c| *c <= s);
        i.saturating_sub(1).min(self.lanes.len() - 1)
    }
    /// Centreline pose and curvature at `s`.
    pub fn eval(&self, map: &RoadMap, s: f64) -> (Pose, f64) {
        let i = self.lane_at(s);
        map.lanes[self.lanes[i]].path.eval(s - self.cum[i])
    }
    /// Nearest centreline point to (x, y) among the lanes overlapping [lo, hi]: (s, lateral).
    pub fn project(&self, map: &RoadMap, x: f64, y: f64, lo: f64, hi: f64) -> (f64, f64) {
        let mut best = (lo, f64::INFINITY);
        let mut best_d = f64::INFINITY;
        for (i, &l) in self.lanes.iter().enumerate() {
            if self.cum[i + 1] < lo || self.cum[i] > hi {
                continue;
            }
            let path = &map.lanes[l].path;
            let (s, e) = path.project(x, y);
            let (p, _) = path.eval(s);
            let d = (p.x - x).hypot(p.y - y);
            if d < best_d {
                best_d = d;
                best = (self.cum[i] + s, e);
            }
        }
        best
    }
}

/// Lateral offset from the route centreline as a function of route arc length: a constant
/// base (cyclists keep right) plus a shift that decays smoothly to zero over [s0, s0 + len].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lateral {
    pub base: f64,
    pub shift: f64,
    pub s0: f64,
    pub len: f64,
}

impl Lateral {
    pub fn constant(base: f64) -> Self {
        Self {
            base,
            shift: 0.0,
            s0: 0.0,
            len: 1.0,
        }
    }
    /// Offset and its derivative with respect to `s`.
    pub fn at(&self, s: f64) -> (f64, f64) {
        if self.shift == 0.0 {
            return (self.base, 0.0);
        }
        let (f, df) = smoothstep((s - self.s0) / self.len);
        (
            self.base + self.shift * (1.0 - f),
            if s > self.s0 && s < self.s0 + self.len {
                -self.shift * df / self.len
            } else {
                0.0
            },
        )
    }
    /// Whether a lane change is still in progress at `s`.
    pub fn changing(&self, s: f64) -> bool {
        self.shift != 0.0 && s < self.s0 + self.len
    }
}

/// Scripted behaviour that stages a critical event.
#[derive(Debug, Clone, PartialEq)]
pub enum Script {
    None,
    /// Brake at `decel` from log step `at_step` until the speed falls to `until_speed`.
    HardBrake {
        at_step: i64,
        decel: f64,
        until_speed: f64,
    },
    /// Change into `target` (a lane index) once the gap ahead of the SDC's front falls into
    /// [lo, hi] m, over `duration_s` seconds of travel.
    CutInto {
        target: usize,
        gap_lo: f64,
        gap_hi: f64,
        duration_s: f64,
    },
    /// Lead vehicle that is blind to `stalled` until its gap to it falls below `trigger_gap`,
    /// then escapes into `target`.
    CutOut {
        stalled: usize,
        target: usize,
        trigger_gap: f64,
        duration_s: f64,
    },
    /// Pedestrian waiting at the kerb who runs out once the SDC is `tta_s` seconds away.
    StepOut {
        tta_s: f64,
        speed: f64,
    },
    /// Vehicle that ignores its red light; the event step is when it crosses the stop line.
    Runner {
        stop_line_s: f64,
    },
}

/// One road user.
#[derive(Debug, Clone)]
pub struct Agent {
    pub kind: AgentKind,
    pub length: f64,
    pub width: f64,
    pub height: f64,
    pub route: Route,
    /// Route arc length of the box centre.
    pub s: f64,
    /// Speed along the path (m/s).
    pub v: f64,
    pub lat: Lateral,
    pub idm: Idm,
    /// Parked cars: a fixed pose, never moves (off-road by design, exempt from the checks).
    pub fixed: Option<Pose>,
    /// Stalled: stays put on its lane.
    pub stalled: bool,
    /// Still on the map (false once it has driven off the end of its route).
    pub active: bool,
    pub is_sdc: bool,
    /// Others predict this agent's path and yield to it (event agents).
    pub hazard: bool,
    pub ignore_signals: bool,
    /// Decision taken at the onset of a yellow: Some(true) = go through.
    pub yellow_go: Option<bool>,
    pub script: Script,
    /// Log step at which the script fired.
    pub fired_at: Option<i64>,
    /// Simulation time of the last lane change.
    pub last_lane_change: f64,
    /// Whether discretionary lane changes are allowed.
    pub may_change_lanes: bool,
    /// Stands still (brakes to a stop and stays) until this simulation time (s): a parked
    /// or waiting SDC. `NEG_INFINITY` for everyone who drives from the start.
    pub hold_until_s: f64,
}

impl Agent {
    /// World pose with the heading following the motion.
    pub fn pose(&self, map: &RoadMap) -> Pose {
        match self.fixed {
            Some(p) => p,
            None => pose_on(map, &self.route, &self.lat, self.s),
        }
    }
    /// |dp/ds|: metres of travel per metre of route arc length.
    pub fn stretch(&self, map: &RoadMap) -> f64 {
        let (_, k) = self.route.eval(map, self.s);
        let (d, dd) = self.lat.at(self.s);
        ((1.0 - k * d).powi(2) + dd * dd).sqrt().max(0.05)
    }
    pub fn is_vehicle_like(&self) -> bool {
        self.kind != AgentKind::Pedestrian
    }
    /// A moving road vehicle: its log must be collision-free and on-road.
    pub fn is_checked(&self) -> bool {
        self.is_vehicle_like() && self.fixed.is_none()
    }
}

/// Pose at route arc length `s` with lateral profile `lat`; the heading follows the motion
/// (route tangent turned by atan(d'(s) / (1 − κd))).
pub fn pose_on(map: &RoadMap, route: &Route, lat: &Lateral, s: f64) -> Pose {
    let (c, k) = route.eval(map, s);
    let (d, dd) = lat.at(s);
    let (x, y) = c.offset(0.0, d);
    Pose::new(x, y, c.h + dd.atan2(1.0 - k * d))
}
