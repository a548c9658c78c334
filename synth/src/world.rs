//! The traffic simulation at 10 Hz: IDM car-following on geometric leaders, signal
//! compliance (stop lines, yellow dilemma, box clearance, pedestrian walk phase), curve
//! speeds, MOBIL-style lane changes, mandatory merges, hazard anticipation (the SDC
//! anticipates everyone; others anticipate event agents), event scripts and spawning.

use crate::agents::{pose_on, Agent, AgentKind, Lateral, Route, Script};
use crate::geom::{wrap, Pose};
use crate::map::{LaneKind, RoadMap};
use crate::signals::Light;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Step length (s).
pub const DT_S: f64 = 0.1;
/// Comfortable lateral acceleration used to pick curve speeds (m/s²).
const CURVE_LAT_ACCEL: f64 = 2.2;
/// Deceleration used to approach a curve speed (m/s²).
const CURVE_DECEL: f64 = 1.5;
/// Prediction horizon samples for hazard anticipation (s).
const HAZARD_TAUS: [f64; 8] = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0];

/// A source of vehicles entering the map at the start of a lane.
#[derive(Debug, Clone)]
pub struct Spawner {
    pub lane: usize,
    /// Mean arrivals per second.
    pub rate_per_s: f64,
}

/// Factory for background vehicles, used by spawners.
pub type MakeVehicle = fn(&mut ChaCha8Rng, &RoadMap, Route, f64, f64) -> Agent;

/// Current-step snapshot of one agent.
#[derive(Debug, Clone, Copy)]
struct Snap {
    pose: Pose,
    v: f64,
    active: bool,
    /// Lane the agent's centre is on, and its arc length on that lane.
    lane: usize,
    local_s: f64,
    /// Lateral offset from that lane's centre.
    d: f64,
    /// Mid lane change (its path is not its lane's).
    changing: bool,
    /// Others must predict it geometrically: changing lanes, an event agent, inside an
    /// intersection, or a pedestrian off the sidewalk.
    unusual: bool,
    /// Never in anyone's path: parked, or a pedestrian on a sidewalk.
    inert: bool,
    /// Metres travelled per metre of route arc length.
    stretch: f64,
}

/// What one agent decided this step (applied after everyone has decided).
#[derive(Debug, Default)]
struct Decision {
    accel: f64,
    change: Option<(Route, f64, Lateral)>,
    fired: bool,
    script_done: bool,
    step_out: Option<f64>,
    yellow_go: Option<Option<bool>>,
}

/// The simulated world.
pub struct World {
    pub map: RoadMap,
    pub agents: Vec<Agent>,
    pub sdc: usize,
    /// Log step of the current state (negative during warm-up).
    pub step: i64,
    pub rng: ChaCha8Rng,
    pub spawners: Vec<Spawner>,
    pub make_vehicle: MakeVehicle,
    /// Factor on the desired speed of every vehicle `make_vehicle` spawns (congestion; 1 = free flow).
    pub desired_speed_factor: f64,
    snaps: Vec<Snap>,
    /// Agents active and not inert at the last snapshot, in index order: the only ones that
    /// can be a leader or a hazard (most of a scene's objects stand or walk off the roads).
    movers: Vec<usize>,
    /// Whether `snaps` describes the current state.
    fresh: bool,
    /// Approaches with a vehicle inside the intersection this step.
    busy_approaches: [bool; 4],
}

/// A constraint's verdict: the acceleration it allows and whether it is a slow obstacle.
#[derive(Debug, Clone, Copy)]
struct Limit {
    accel: f64,
    obstacle_speed: Option<f64>,
}

impl World {
    pub fn new(map: RoadMap, agents: Vec<Agent>, sdc: usize, rng: ChaCha8Rng, step: i64) -> Self {
        Self {
            map,
            agents,
            sdc,
            step,
            rng,
            spawners: Vec::new(),
            make_vehicle: |_, _, r, s, v| Agent::vehicle(r, s, v),
            desired_speed_factor: 1.0,
            snaps: Vec::new(),
            movers: Vec::new(),
            fresh: false,
            busy_approaches: [false; 4],
        }
    }

    pub fn time_s(&self) -> f64 {
        self.step as f64 * DT_S
    }

    /// Refreshes the per-step snapshot (poses of every agent).
    pub fn snapshot(&mut self) {
        if self.fresh {
            return;
        }
        self.fresh = true;
        let map = &self.map;
        self.snaps = self
            .agents
            .iter()
            .map(|a| {
                let li = a.route.lane_at(a.s);
                let lane = a.route.lanes[li];
                let changing = a.lat.changing(a.s);
                let on_connector = map.lanes[lane].signal.is_some();
                let walk = map.lanes[lane].kind == LaneKind::Walk;
                let sidewalk = walk && !map.lanes[lane].crossing && !a.hazard;
                Snap {
                    pose: a.pose(map),
                    v: a.v,
                    active: a.active,
                    lane,
                    local_s: a.s - a.route.cum[li],
                    d: a.lat.at(a.s).0,
                    changing,
                    unusual: changing
                        || a.hazard
                        || on_connector
                        || (walk && !sidewalk)
                        || map.lanes[lane]
                            .mandatory_merge_before
                            .is_some_and(|e| a.s - a.route.cum[li] > e - 25.0),
                    inert: a.fixed.is_some() || sidewalk,
                    // Only moving agents advance along their route.
                    stretch: if a.fixed.is_some() {
                        1.0
                    } else {
                        a.stretch(map)
                    },
                }
            })
            .collect();
        self.movers = (0..self.snaps.len())
            .filter(|&j| self.snaps[j].active && !self.snaps[j].inert)
            .collect();
        self.busy_approaches = [false; 4];
        for a in &self.agents {
            if !a.active || a.fixed.is_some() || !a.is_vehicle_like() {
                continue;
            }
            for s in [a.s, a.s - a.length / 2.0] {
                let lane = &self.map.lanes[a.route.lanes[a.route.lane_at(s)]];
                if let Some(sig) = lane.signal {
                    self.busy_approaches[sig.approach % 4] = true;
                }
            }
        }
    }

    /// Pose of agent `i` at the last snapshot.
    pub fn pose_of(&self, i: usize) -> Pose {
        self.snaps[i].pose
    }

    /// Advances the world by one step.
    pub fn advance(&mut self) {
        self.snapshot();
        let n = self.agents.len();
        let mut accels = vec![0.0; n];
        let t = self.time_s();
        let draws: Vec<f64> = (0..n).map(|_| self.rng.gen()).collect();
        let decisions: Vec<Option<Decision>> = (0..n)
            .map(|i| {
                let a = &self.agents[i];
                (a.active && a.fixed.is_none() && !a.stalled).then(|| self.decide(i, draws[i]))
            })
            .collect();
        for (i, d) in decisions.into_iter().enumerate() {
            let Some(d) = d else { continue };
            accels[i] = d.accel;
            let step = self.step;
            let a = &mut self.agents[i];
            if d.fired && a.fired_at.is_none() {
                a.fired_at = Some(match a.script {
                    Script::HardBrake { at_step, .. } => at_step,
                    _ => step,
                });
            }
            if let Some(speed) = d.step_out {
                a.idm.v0 = speed;
                a.idm.accel = 3.0;
            }
            if d.script_done {
                a.script = Script::None;
            }
            if let Some(y) = d.yellow_go {
                a.yellow_go = y;
            }
            if let Some((route, s, lat)) = d.change {
                a.route = route;
                a.s = s;
                a.lat = lat;
                a.last_lane_change = t;
                self.snaps[i].stretch = a.stretch(&self.map);
            }
        }
        self.fresh = false;
        for (i, acc) in accels.iter().enumerate() {
            let stretch = self.snaps[i].stretch;
            let a = &mut self.agents[i];
            if !a.active || a.fixed.is_some() || a.stalled {
                continue;
            }
            let v1 = (a.v + acc * DT_S).max(0.0);
            a.s += 0.5 * (a.v + v1) * DT_S / stretch;
            a.v = v1;
            let end = a.route.length();
            if a.kind == AgentKind::Pedestrian {
                if a.s >= end {
                    a.s = end;
                    a.v = 0.0;
                }
            } else if a.s - a.length / 2.0 > end {
                a.active = false;
            }
        }
        self.spawn();
        self.step += 1;
    }

    fn spawn(&mut self) {
        for k in 0..self.spawners.len() {
            let sp = self.spawners[k].clone();
            if !self.rng.gen_bool((sp.rate_per_s * DT_S).clamp(0.0, 1.0)) {
                continue;
            }
            // Nearest agent on this lane from its start.
            let mut nearest: Option<(f64, f64)> = None;
            for a in &self.agents {
                if !a.active || a.fixed.is_some() {
                    continue;
                }
                let li = a.route.lane_at(a.s);
                if a.route.lanes[li] == sp.lane {
                    let s_lane = a.s - a.route.cum[li] - a.length / 2.0;
                    if nearest.is_none_or(|(s, _)| s_lane < s) {
                        nearest = Some((s_lane, a.v));
                    }
                }
            }
            // Nothing physically near the entry point (lane changers included).
            let entry = self.map.lanes[sp.lane].path.start();
            let crowded = self.agents.iter().any(|a| {
                a.active && {
                    let p = a.pose(&self.map);
                    (p.x - entry.x).hypot(p.y - entry.y) < 12.0 + a.length / 2.0
                }
            });
            if crowded {
                continue;
            }
            let route = extend_route(&self.map, sp.lane, &mut self.rng);
            let v0 = self.map.lanes[sp.lane].speed_limit() * self.desired_speed_factor;
            let v = match nearest {
                Some((s, v_ahead)) if s < 15.0 + 1.5 * v0 => {
                    if s < 12.0 + 1.2 * v_ahead {
                        continue;
                    }
                    v_ahead.min(v0)
                }
                _ => v0 * 0.9,
            };
            let mut agent = (self.make_vehicle)(&mut self.rng, &self.map, route, 0.0, v);
            agent.idm.v0 *= self.desired_speed_factor;
            agent.v = agent.v.min(agent.idm.v0);
            agent.s = agent.length / 2.0;
            self.agents.push(agent);
        }
    }

    /// What agent `i` does this step; `u` is a uniform draw for its random choices.
    fn decide(&self, i: usize, u: f64) -> Decision {
        let t = self.time_s();
        let step = self.step;
        let me = &self.agents[i];
        let mut out = Decision::default();
        if t < me.hold_until_s {
            out.accel = (-me.v / DT_S).max(-me.idm.max_decel);
            return out;
        }

        // Scripts that fire on conditions.
        let mut blind_to: Option<usize> = None;
        match me.script {
            Script::CutInto {
                target,
                gap_lo,
                gap_hi,
                duration_s,
            } if me.fired_at.is_none() => {
                let gap = self.gap_ahead_of_sdc(i);
                if step >= 12 && gap.is_some_and(|g| g >= gap_lo && g <= gap_hi) {
                    out.change = self.lane_change_to(i, target, (me.v * duration_s).max(8.0));
                    out.fired = out.change.is_some();
                }
            }
            Script::CutOut {
                stalled,
                target,
                trigger_gap,
                duration_s,
            } if me.fired_at.is_none() => {
                blind_to = Some(stalled);
                let p = self.snaps[stalled].pose;
                let (ss, _) = me.route.project(&self.map, p.x, p.y, me.s, me.s + 300.0);
                let gap = ss - me.s - (me.length + self.agents[stalled].length) / 2.0;
                if gap < trigger_gap {
                    out.change = self.lane_change_to(i, target, (me.v * duration_s).max(10.0));
                    if out.change.is_some() {
                        out.fired = true;
                        blind_to = None;
                    }
                }
            }
            Script::StepOut { tta_s, speed } => {
                if me.fired_at.is_none() {
                    let sdc = &self.agents[self.sdc];
                    let p = self.snaps[i].pose;
                    let (sc, _) = sdc.route.project(&self.map, p.x, p.y, sdc.s, sdc.s + 200.0);
                    let tta = (sc - sdc.s - sdc.length / 2.0) / sdc.v.max(0.1);
                    if step >= 12 && tta <= tta_s && sc > sdc.s {
                        out.fired = true;
                        out.step_out = Some(speed);
                    }
                    out.accel = -me.v / DT_S;
                } else {
                    // Running out: ignores traffic.
                    out.accel = me.idm.accel(me.v, None);
                }
                return out;
            }
            Script::Runner { stop_line_s } if me.fired_at.is_none() => {
                out.fired = me.s + me.length / 2.0 >= stop_line_s;
            }
            Script::HardBrake {
                at_step,
                decel,
                until_speed,
            } if step >= at_step => {
                if me.v > until_speed {
                    out.fired = true;
                    out.accel = -decel;
                    return out;
                }
                out.script_done = true;
            }
            _ => {}
        }

        let lookahead = if me.kind == AgentKind::Pedestrian {
            12.0
        } else {
            (me.v * 4.0 + 25.0).max(50.0)
        };
        let leader = self.leader(i, &me.route, me.s, &me.lat, lookahead, blind_to);
        let mut binding = Limit {
            accel: me.idm.accel(me.v, leader.map(|(g, v, _)| (g, v))),
            obstacle_speed: leader.map(|(_, v, _)| v),
        };
        let mut tighten = |l: Option<Limit>| {
            if let Some(l) = l {
                if l.accel < binding.accel {
                    binding = l;
                }
            }
        };
        if me.kind == AgentKind::Pedestrian {
            tighten(self.crossing_limit(me, t));
            let end_gap = me.route.length() - me.s;
            if end_gap < 8.0 {
                tighten(Some(Limit {
                    accel: me.idm.accel(me.v, Some((end_gap, 0.0))),
                    obstacle_speed: Some(0.0),
                }));
            }
        } else {
            let (l, yellow) = self.signal_limit(me, t);
            out.yellow_go = yellow;
            tighten(l);
            tighten(Some(self.curve_limit(me)));
            tighten(self.merge_end_limit(me));
            tighten(self.hazard_limit(i, me));
        }
        out.accel = binding.accel.clamp(-me.idm.max_decel, me.idm.accel);
        if out.change.is_none() && me.kind == AgentKind::Vehicle && !me.lat.changing(me.s) {
            out.change = self.consider_lane_change(i, me, out.accel, binding, t, u);
        }
        out
    }

    /// Gap from the SDC's front bumper to agent `i`'s rear, along the SDC's route.
    fn gap_ahead_of_sdc(&self, i: usize) -> Option<f64> {
        let sdc = &self.agents[self.sdc];
        let p = self.snaps[i].pose;
        let (s, _) = sdc
            .route
            .project(&self.map, p.x, p.y, sdc.s - 20.0, sdc.s + 150.0);
        let g = s - sdc.s - (sdc.length + self.agents[i].length) / 2.0;
        (s > sdc.s).then_some(g)
    }

    /// Nearest agent in the path ahead: (gap, speed along the path, index). Agents on the
    /// route's own lanes are placed by arc length; only unusual agents (changing lanes,
    /// inside an intersection, crossing, event agents) are projected geometrically.
    fn leader(
        &self,
        i: usize,
        route: &Route,
        s: f64,
        lat: &Lateral,
        lookahead: f64,
        blind_to: Option<usize>,
    ) -> Option<(f64, f64, usize)> {
        let me = &self.agents[i];
        let here = self.snaps[i].pose;
        let me_changing = lat.changing(s);
        let lane_w = self.map.lanes[route.lanes[route.lane_at(s)]].width;
        let mut best: Option<(f64, f64, usize)> = None;
        for &j in &self.movers {
            let (other, sn) = (&self.agents[j], &self.snaps[j]);
            if j == i || Some(j) == blind_to {
                continue;
            }
            // Pedestrians only follow pedestrians; vehicles see everyone.
            if me.kind == AgentKind::Pedestrian && other.kind != AgentKind::Pedestrian {
                continue;
            }
            let on_route = route.lanes.iter().position(|&l| l == sn.lane);
            let (sj, ej, dh) = match on_route {
                Some(r) if !sn.changing => (route.cum[r] + sn.local_s, sn.d, 0.0),
                _ if sn.unusual || me_changing => {
                    let p = sn.pose;
                    if (p.x - here.x).hypot(p.y - here.y) > lookahead + 15.0 {
                        continue;
                    }
                    let (sj, ej) = route.project(&self.map, p.x, p.y, s - 2.0, s + lookahead);
                    let (c, _) = route.eval(&self.map, sj);
                    (sj, ej, wrap(p.h - c.h))
                }
                _ => continue,
            };
            if sj <= s + 0.05 || sj > s + lookahead {
                continue;
            }
            let (cos, sin) = if dh == 0.0 {
                (1.0, 0.0)
            } else {
                (dh.cos(), dh.sin().abs())
            };
            let along = cos.abs() * other.length + sin * other.width;
            let across = sin * other.length + cos.abs() * other.width;
            let (d_me, _) = lat.at(sj);
            let in_corridor = (ej - d_me).abs() < (me.width + across) / 2.0 + 0.3;
            let in_lane =
                me.kind != AgentKind::Pedestrian && ej.abs() < lane_w / 2.0 + across / 2.0 - 0.4;
            if !(in_corridor || in_lane) {
                continue;
            }
            let gap = sj - s - me.length / 2.0 - along / 2.0;
            let v_lead = (sn.v * cos).max(-5.0);
            if best.is_none_or(|(g, _, _)| gap < g) {
                best = Some((gap, v_lead, j));
            }
        }
        best
    }

    /// Stop-line behaviour of a vehicle approaching a signalised connector.
    fn signal_limit(&self, me: &Agent, t: f64) -> (Option<Limit>, Option<Option<bool>>) {
        let Some(plan) = self.map.signals.as_ref() else {
            return (None, None);
        };
        if me.ignore_signals {
            return (None, None);
        }
        let first = me.route.lane_at(me.s);
        for r in first..me.route.lanes.len() {
            let lane = &self.map.lanes[me.route.lanes[r]];
            let Some(sig) = lane.signal else { continue };
            let d = me.route.cum[r] - me.s - me.length / 2.0;
            if !(-0.3..=150.0).contains(&d) {
                return (None, None);
            }
            let mut light = plan.light(sig.approach, t);
            let mut yellow_go = me.yellow_go;
            match light {
                Light::Green => yellow_go = None,
                Light::Yellow => {
                    if yellow_go.is_none() {
                        let needed = me.v * me.v / (2.0 * (d - 1.0).max(0.1));
                        yellow_go = Some(needed > me.idm.decel);
                    }
                }
                Light::Red => {}
            }
            let update = (yellow_go != me.yellow_go).then_some(yellow_go);
            if yellow_go == Some(true) && light != Light::Green {
                return (None, update);
            }
            // Do not enter while another approach's vehicle is still inside.
            let other_inside = (0..4).any(|a| a != sig.approach % 4 && self.busy_approaches[a]);
            let can_stop = me.v * me.v / (2.0 * (d - 1.0).max(0.1)) < me.idm.decel;
            if light == Light::Green && other_inside && d < 25.0 && can_stop {
                light = Light::Red;
            }
            if light == Light::Green {
                return (None, update);
            }
            let limit = Limit {
                accel: me.idm.accel(me.v, Some(((d - 0.5).max(0.05), 0.0))),
                obstacle_speed: Some(0.0),
            };
            return (Some(limit), update);
        }
        (None, None)
    }

    /// Pedestrians wait at a crossing unless the walk phase leaves time to cross.
    fn crossing_limit(&self, me: &Agent, t: f64) -> Option<Limit> {
        let first = me.route.lane_at(me.s);
        for r in first..me.route.lanes.len() {
            let lane = &self.map.lanes[me.route.lanes[r]];
            if !lane.crossing {
                continue;
            }
            let d = me.route.cum[r] - me.s;
            if !(-0.05..=15.0).contains(&d) {
                return None;
            }
            let need = lane.path.length() / me.idm.v0.max(0.5) + 1.0;
            let walk = self
                .map
                .signals
                .as_ref()
                .and_then(|p| p.walk_remaining(t))
                .unwrap_or(0.0);
            if walk >= need && !self.busy_approaches.iter().any(|b| *b) {
                return None;
            }
            return Some(Limit {
                accel: me.idm.accel(me.v, Some(((d - 0.2).max(0.05), 0.0))),
                obstacle_speed: Some(0.0),
            });
        }
        None
    }

    /// Slows for upcoming curvature: the speed from which a curve can be reached at
    /// `CURVE_DECEL`, tracked by a proportional controller.
    fn curve_limit(&self, me: &Agent) -> Limit {
        let horizon = (me.v * 5.0).max(40.0);
        let lat_acc = if me.kind == AgentKind::Cyclist {
            2.0
        } else {
            CURVE_LAT_ACCEL
        };
        let mut v_des = f64::INFINITY;
        let first = me.route.lane_at(me.s);
        for r in first..me.route.lanes.len() {
            let base = me.route.cum[r];
            if base > me.s + horizon {
                break;
            }
            let path = &self.map.lanes[me.route.lanes[r]].path;
            for (s0, prim) in path.pieces() {
                let k = prim.curvature().abs();
                let start = base + s0;
                if k < 1e-3 || start + prim.len() < me.s || start > me.s + horizon {
                    continue;
                }
                let dist = (start - me.s - me.length / 2.0).max(0.0);
                let vc = (lat_acc / k).sqrt();
                v_des = v_des.min((vc * vc + 2.0 * CURVE_DECEL * dist).sqrt());
            }
        }
        Limit {
            accel: if v_des < me.v {
                (2.0 * (v_des - me.v)).clamp(-3.5, me.idm.accel)
            } else {
                f64::INFINITY
            },
            obstacle_speed: None,
        }
    }

    /// Vehicles on an acceleration lane stop at its end if they could not merge.
    fn merge_end_limit(&self, me: &Agent) -> Option<Limit> {
        let r = me.route.lane_at(me.s);
        let end = self.map.lanes[me.route.lanes[r]].mandatory_merge_before?;
        let d = me.route.cum[r] + end - me.s - me.length / 2.0;
        (d < 200.0).then(|| Limit {
            accel: me.idm.accel(me.v, Some((d.max(0.05), 0.0))),
            obstacle_speed: Some(0.0),
        })
    }

    /// Anticipation of predicted conflicts: the SDC predicts every nearby mover; other
    /// vehicles predict event agents only.
    fn hazard_limit(&self, i: usize, me: &Agent) -> Option<Limit> {
        let here = self.snaps[i].pose;
        let mut best: Option<(f64, f64)> = None;
        for &j in &self.movers {
            let (other, sn) = (&self.agents[j], &self.snaps[j]);
            if j == i || other.stalled {
                continue;
            }
            // Others keep to their lanes: only unusual agents can enter our path unseen.
            if !(other.hazard || (me.is_sdc && sn.unusual)) {
                continue;
            }
            let p = self.snaps[j].pose;
            if (p.x - here.x).hypot(p.y - here.y) > 70.0 {
                continue;
            }
            // Skip agents behind us in our own path (followers).
            let (sj, ej) = me
                .route
                .project(&self.map, p.x, p.y, me.s - 30.0, me.s + 80.0);
            let (d_me, _) = me.lat.at(sj);
            if sj <= me.s && (ej - d_me).abs() < (me.width + other.width) / 2.0 + 0.5 {
                continue;
            }
            let v_pred = match other.script {
                Script::StepOut { speed, .. } if other.fired_at.is_some() => other.v.max(speed),
                _ => other.v,
            };
            if v_pred < 0.2 {
                continue;
            }
            for tau in HAZARD_TAUS {
                let sp = (other.s + v_pred * tau).min(other.route.length());
                let q = pose_on(&self.map, &other.route, &other.lat, sp);
                let (sc, ec) = me.route.project(&self.map, q.x, q.y, me.s, me.s + 80.0);
                if sc <= me.s + me.length / 2.0 {
                    continue;
                }
                let (c, _) = me.route.eval(&self.map, sc);
                let dh = wrap(q.h - c.h);
                let across = dh.sin().abs() * other.length + dh.cos().abs() * other.width;
                let along = dh.cos().abs() * other.length + dh.sin().abs() * other.width;
                let (d_me, _) = me.lat.at(sc);
                if (ec - d_me).abs() >= (me.width + across) / 2.0 + 0.6 {
                    continue;
                }
                let aligned = dh.cos() > 0.85;
                // Aligned (merging, cutting in): compare with where we will be at tau;
                // crossing: stop short of the conflict point.
                let gap = if aligned {
                    sc - (me.s + me.v * tau) - me.length / 2.0 - along / 2.0
                } else {
                    sc - me.s - me.length / 2.0 - along / 2.0 - 1.5
                };
                if aligned && gap < -along {
                    continue;
                }
                if !aligned {
                    // We clear the conflict point well before the other arrives: go on.
                    let clear = (sc - me.s + me.length + along) / me.v.max(0.1);
                    if clear < tau - 1.5 {
                        continue;
                    }
                }
                let v_obs = if aligned { v_pred * dh.cos() } else { 0.0 };
                if best.is_none_or(|(g, _)| gap < g) {
                    best = Some((gap, v_obs));
                }
            }
        }
        best.map(|(gap, v)| Limit {
            accel: me.idm.accel(me.v, Some((gap.max(0.05), v))),
            obstacle_speed: Some(v),
        })
    }

    /// A lane change of agent `i` into lane `target` over `len` metres, if geometry allows.
    fn lane_change_to(&self, i: usize, target: usize, len: f64) -> Option<(Route, f64, Lateral)> {
        let p = self.snaps[i].pose;
        let path = &self.map.lanes[target].path;
        let (s_t, e_t) = path.project(p.x, p.y);
        if s_t <= 0.5 || s_t >= path.length() - 1.0 {
            return None;
        }
        let route = first_route(&self.map, target);
        Some((
            route,
            s_t,
            Lateral {
                base: 0.0,
                shift: e_t,
                s0: s_t,
                len,
            },
        ))
    }

    /// MOBIL-style discretionary change, a mandatory merge off an acceleration lane, or the
    /// SDC's evasive swerve around a stopped obstacle.
    #[allow(clippy::too_many_arguments)]
    fn consider_lane_change(
        &self,
        i: usize,
        me: &Agent,
        accel: f64,
        binding: Limit,
        t: f64,
        u: f64,
    ) -> Option<(Route, f64, Lateral)> {
        let lane_idx = me.route.lanes[me.route.lane_at(me.s)];
        let lane = &self.map.lanes[lane_idx];
        let mandatory = lane.mandatory_merge_before.is_some();
        let swerve = me.is_sdc && accel < -4.0 && binding.obstacle_speed.is_some_and(|v| v < 2.0);
        let period = if mandatory || swerve { 3 } else { 10 };
        if !(swerve || (self.step + i as i64) % period == 0) {
            return None;
        }
        if !swerve && !mandatory && (!lane.lane_change || !me.may_change_lanes) {
            return None;
        }
        if !swerve && (me.v < 5.0 || t - me.last_lane_change < 5.0) {
            return None;
        }
        if !matches!(me.script, Script::None) && !swerve {
            return None;
        }
        if let Some(end) = lane.mandatory_merge_before {
            let local = me.s - me.route.cum[me.route.lane_at(me.s)];
            if local < 5.0 || local > end - 5.0 {
                return None;
            }
        }
        let b_safe = if swerve {
            3.5
        } else if mandatory {
            3.0
        } else {
            2.0
        };
        let p = self.snaps[i].pose;
        let mut options: Vec<usize> = lane.left.clone();
        if !mandatory {
            options.extend(lane.right.iter().copied());
        }
        for target in options {
            let tl = &self.map.lanes[target];
            if !matches!(tl.kind, LaneKind::Road { .. }) {
                continue;
            }
            let (s_t, e_t) = tl.path.project(p.x, p.y);
            if s_t <= 30.0 || s_t >= tl.path.length() - 40.0 || e_t.abs() > tl.width * 1.5 {
                continue;
            }
            let route = first_route(&self.map, target);
            let centred = Lateral::constant(0.0);
            let lead = self.leader(
                i,
                &route,
                s_t,
                &centred,
                (me.v * 4.0 + 25.0).max(50.0),
                None,
            );
            let a_new = me.idm.accel(me.v, lead.map(|(g, v, _)| (g, v)));
            if let Some((g, _, _)) = lead {
                if g < 2.0 + 0.3 * me.v || a_new < -b_safe {
                    continue;
                }
            }
            if !self.follower_safe(i, &route, s_t, b_safe)
                || self.someone_merging_into(i, target, p)
            {
                continue;
            }
            if !(swerve || mandatory) && a_new - accel < 0.5 {
                continue;
            }
            let len = if swerve {
                (me.v * 2.0).max(12.0)
            } else if mandatory {
                (me.v * 3.0).max(25.0)
            } else {
                (me.v * (3.0 + 2.0 * u)).max(25.0)
            };
            return Some((
                route,
                s_t,
                Lateral {
                    base: 0.0,
                    shift: e_t,
                    s0: s_t,
                    len,
                },
            ));
        }
        None
    }

    /// Whether the nearest agent behind on `route` can accept us without braking harder than `b_safe`.
    fn follower_safe(&self, i: usize, route: &Route, s: f64, b_safe: f64) -> bool {
        let me = &self.agents[i];
        let here = self.snaps[i].pose;
        for (j, other) in self.agents.iter().enumerate() {
            // Parked cars never follow anyone.
            if j == i
                || !self.snaps[j].active
                || other.kind == AgentKind::Pedestrian
                || other.fixed.is_some()
            {
                continue;
            }
            let p = self.snaps[j].pose;
            if (p.x - here.x).hypot(p.y - here.y) > 120.0 {
                continue;
            }
            let (sj, ej) = route.project(&self.map, p.x, p.y, s - 100.0, s + 5.0);
            if sj > s + 0.5 * me.length || ej.abs() > (me.width + other.width) / 2.0 + 0.5 {
                continue;
            }
            let gap = s - sj - (me.length + other.length) / 2.0;
            if gap < 2.0 + 0.4 * other.v {
                return false;
            }
            if other.idm.accel(other.v, Some((gap, me.v))) < -b_safe {
                return false;
            }
        }
        true
    }

    /// Whether another agent is already changing into `target` near us.
    fn someone_merging_into(&self, i: usize, target: usize, here: Pose) -> bool {
        self.agents.iter().enumerate().any(|(j, a)| {
            j != i
                && self.snaps[j].active
                && a.lat.changing(a.s)
                && a.route.lanes.contains(&target)
                && {
                    let p = self.snaps[j].pose;
                    (p.x - here.x).hypot(p.y - here.y) < 45.0
                }
        })
    }
}

/// A route from `lane` following the first successor at every branch.
pub fn first_route(map: &RoadMap, lane: usize) -> Route {
    let mut lanes = vec![lane];
    while lanes.len() < 12 {
        match map.lanes[lanes[lanes.len() - 1]].successors.first() {
            Some(&n) => lanes.push(n),
            None => break,
        }
    }
    Route::new(map, lanes)
}

/// A route from `lane` following successors (random choice at branches) to the map's end.
pub fn extend_route(map: &RoadMap, lane: usize, rng: &mut ChaCha8Rng) -> Route {
    let mut lanes = vec![lane];
    let mut cur = lane;
    while lanes.len() < 12 {
        let succ = &map.lanes[cur].successors;
        if succ.is_empty() {
            break;
        }
        cur = succ[if succ.len() == 1 {
            0
        } else {
            rng.gen_range(0..succ.len())
        }];
        lanes.push(cur);
    }
    Route::new(map, lanes)
}

impl Agent {
    /// A car with middle-of-the-road IDM parameters at route arc length `s` and speed `v`
    /// (the base every builder refines).
    pub fn vehicle(route: Route, s: f64, v: f64) -> Agent {
        Agent {
            kind: AgentKind::Vehicle,
            length: 4.5,
            width: 1.9,
            height: 1.6,
            route,
            s,
            v,
            lat: Lateral::constant(0.0),
            idm: crate::agents::Idm {
                v0: v.max(1.0),
                headway_s: 1.5,
                min_gap_m: 2.0,
                accel: 1.5,
                decel: 2.0,
                max_decel: 8.0,
            },
            fixed: None,
            stalled: false,
            active: true,
            is_sdc: false,
            hazard: false,
            ignore_signals: false,
            yellow_go: None,
            script: Script::None,
            fired_at: None,
            last_lane_change: -100.0,
            may_change_lanes: true,
            hold_until_s: f64::NEG_INFINITY,
        }
    }
}
