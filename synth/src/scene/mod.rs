//! Staging one scenario: draw the map, place the SDC, stage the event (if any), fill in
//! background traffic, parked cars, cyclists and pedestrians, and set up spawners.

use crate::agents::{Agent, AgentKind, Idm, Lateral, Route};
use crate::config::{Background, Event, Family, SdcMix};
use crate::geom::Pose;
use crate::map::{self, LaneKind, RoadMap};
use crate::world::{extend_route, Spawner, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod events;

/// The SDC's agent index.
const SDC: usize = 0;

/// The scene being staged: the map (an event may add a crossing), the agents placed so
/// far (the SDC first) and the stretches of lane kept clear of background traffic.
struct Draft {
    map: RoadMap,
    agents: Vec<Agent>,
    reserved: Reserved,
}

/// Log steps simulated before step 0 so queues and gaps settle.
pub const WARMUP_STEPS: i64 = 20;

/// A staged scenario ready to run, or why staging failed (the attempt is retried).
pub struct Staged {
    pub world: World,
    pub event: Event,
    /// The agent that carries the event (lead, cutter, merger, pedestrian, runner, stalled car).
    pub event_agent: Option<usize>,
}

/// Why an attempt was abandoned before or after simulation.
pub type Reject = String;

/// How the SDC of a mundane scenario drives ([`SdcMix`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SdcMode {
    /// At the road's speed (the traffic's free flow).
    Cruise,
    /// Stands in its lane for the whole log.
    Parked,
    /// Stands until `depart_s` (log time), then drives off.
    Waiting { depart_s: f64 },
    /// Everyone's desired speed is the limit times `factor`.
    Congested { factor: f64 },
}

impl SdcMode {
    /// Draws the mode of a mundane scenario; parked and waiting SDCs exist only on urban
    /// roads (a freeway SDC that drew one is congested instead).
    pub fn draw(mix: &SdcMix, urban: bool, rng: &mut ChaCha8Rng) -> Self {
        let u: f64 = rng.gen();
        let [f_lo, f_hi] = mix.congested_speed_factor;
        let congested = |rng: &mut ChaCha8Rng| SdcMode::Congested {
            factor: rng.gen_range(f_lo..f_hi),
        };
        if u < mix.parked + mix.waiting && !urban {
            return congested(rng);
        }
        if u < mix.parked {
            SdcMode::Parked
        } else if u < mix.parked + mix.waiting {
            let [lo, hi] = mix.depart_after_s;
            SdcMode::Waiting {
                depart_s: rng.gen_range(lo..hi),
            }
        } else if u < mix.parked + mix.waiting + mix.congested {
            congested(rng)
        } else {
            SdcMode::Cruise
        }
    }
    /// Factor on every vehicle's desired speed.
    pub fn speed_factor(self) -> f64 {
        match self {
            SdcMode::Congested { factor } => factor,
            _ => 1.0,
        }
    }
    /// Simulation time until which the SDC stands.
    fn hold_until_s(self) -> f64 {
        match self {
            SdcMode::Parked => f64::INFINITY,
            SdcMode::Waiting { depart_s } => depart_s,
            _ => f64::NEG_INFINITY,
        }
    }
}

/// Keeps background vehicles off lane intervals (lane, lo, hi) in lane arc length.
#[derive(Default)]
struct Reserved(Vec<(usize, f64, f64)>);

impl Reserved {
    fn add(&mut self, lane: usize, lo: f64, hi: f64) {
        self.0.push((lane, lo, hi));
    }
    /// Reserves route arc lengths [lo, hi] on every lane of the route they touch.
    fn add_route(&mut self, route: &Route, lo: f64, hi: f64) {
        for (i, &l) in route.lanes.iter().enumerate() {
            let (a, b) = (route.cum[i], route.cum[i + 1]);
            if hi > a && lo < b {
                self.add(l, lo - a, hi - a);
            }
        }
    }
    fn blocks(&self, lane: usize, lo: f64, hi: f64) -> bool {
        self.0
            .iter()
            .any(|&(l, a, b)| l == lane && hi > a && lo < b)
    }
}

fn car_size(rng: &mut ChaCha8Rng) -> (f64, f64, f64) {
    (
        rng.gen_range(4.2..5.2),
        rng.gen_range(1.8..2.05),
        rng.gen_range(1.45..1.9),
    )
}

fn agent(kind: AgentKind, size: (f64, f64, f64), route: Route, s: f64, v: f64, idm: Idm) -> Agent {
    let mut a = Agent::vehicle(route, s, v);
    a.kind = kind;
    a.length = size.0;
    a.width = size.1;
    a.height = size.2;
    a.idm = idm;
    a
}

/// A background vehicle (cars; trucks on straight and freeway roads), the spawner factory.
pub fn background_vehicle(
    rng: &mut ChaCha8Rng,
    map: &RoadMap,
    route: Route,
    s: f64,
    v: f64,
) -> Agent {
    let limit = map.lanes[route.lanes[route.lane_at(s)]].speed_limit();
    let truck = map.family != Family::Intersection && rng.gen_bool(0.08);
    if truck {
        let idm = Idm {
            v0: limit.min(25.0) * rng.gen_range(0.85..1.0),
            headway_s: rng.gen_range(1.5..2.2),
            min_gap_m: 3.0,
            accel: 0.8,
            decel: 1.5,
            max_decel: 7.0,
        };
        let size = (
            rng.gen_range(8.0..12.0),
            rng.gen_range(2.4..2.6),
            rng.gen_range(3.0..3.8),
        );
        let mut a = agent(AgentKind::Vehicle, size, route, s, v.min(idm.v0), idm);
        a.may_change_lanes = false;
        return a;
    }
    let idm = Idm {
        v0: limit * rng.gen_range(0.9..1.15),
        headway_s: rng.gen_range(1.0..1.8),
        min_gap_m: rng.gen_range(1.5..3.0),
        accel: rng.gen_range(1.0..2.0),
        decel: rng.gen_range(1.5..2.5),
        max_decel: 8.0,
    };
    let size = car_size(rng);
    agent(AgentKind::Vehicle, size, route, s, v, idm)
}

fn sdc_agent(rng: &mut ChaCha8Rng, route: Route, s: f64, v: f64, limit: f64) -> Agent {
    let idm = Idm {
        v0: limit * rng.gen_range(0.95..1.05),
        headway_s: 1.4,
        min_gap_m: 2.5,
        accel: 1.5,
        decel: 2.0,
        max_decel: 9.0,
    };
    let mut a = agent(AgentKind::Vehicle, (4.8, 2.1, 1.7), route, s, v, idm);
    a.is_sdc = true;
    a
}

/// Draws the map of `family`.
pub fn build_map(family: Family, rng: &mut ChaCha8Rng) -> RoadMap {
    match family {
        Family::Straight => map::build_straight(rng),
        Family::Curved => map::build_curved(rng),
        Family::Merge => map::build_merge(rng),
        Family::Intersection => map::build_intersection(rng),
    }
}

fn is_road(map: &RoadMap, l: usize) -> bool {
    matches!(map.lanes[l].kind, LaneKind::Road { .. })
}

/// The connector out of `lane` for a movement: 0 straight, 1 left, -1 right.
fn connector(map: &RoadMap, lane: usize, movement: i32) -> Option<usize> {
    map.lanes[lane].successors.iter().copied().find(|&c| {
        let p = &map.lanes[c].path;
        let turn = crate::geom::wrap(p.end().h - p.start().h);
        match movement {
            0 => turn.abs() < 0.3,
            1 => turn > 0.3,
            _ => turn < -0.3,
        }
    })
}

fn route_through(map: &RoadMap, lane: usize, movement: i32) -> Option<Route> {
    let c = connector(map, lane, movement)?;
    let mut lanes = vec![lane, c];
    lanes.extend(map.lanes[c].successors.first());
    Some(Route::new(map, lanes))
}

/// Stages one scenario attempt; `sdc_mix` decides how the SDC of a mundane scenario drives,
/// `background` how many objects stand or walk off the roads.
pub fn stage(
    family: Family,
    event: Event,
    sdc_mix: &SdcMix,
    background: &Background,
    rng: &mut ChaCha8Rng,
) -> Result<Staged, Reject> {
    let map = build_map(family, rng);
    let mut d = Draft {
        map,
        agents: Vec::new(),
        reserved: Reserved::default(),
    };
    let gap_mean = rng.gen_range(8.0..60.0);
    let mode = if event == Event::None {
        let urban = family == Family::Intersection
            || (family != Family::Merge && d.map.corridors.first().is_some_and(|c| c.urban));
        SdcMode::draw(sdc_mix, urban, rng)
    } else {
        SdcMode::Cruise
    };
    let speed_factor = mode.speed_factor();
    let road_lanes: Vec<usize> = (0..d.map.lanes.len())
        .filter(|&l| is_road(&d.map, l) && !d.map.lanes[l].interpolating)
        .collect();
    let sdc = place_sdc(&mut d, &road_lanes, family, event, sdc_mix, mode, rng)?;
    let event_agent = events::stage_event(&mut d, event, &sdc, rng)?;
    add_background_traffic(&mut d, &road_lanes, gap_mean, speed_factor, rng);
    let t0 = -(WARMUP_STEPS as f64) * 0.1;
    let Draft {
        mut map,
        mut agents,
        mut reserved,
    } = d;
    let (sdc_lane, sdc) = (sdc.lane, SDC);
    // Entering traffic at every lane that starts at the map boundary.
    let mut spawners = Vec::new();
    for &l in &road_lanes {
        if map.lanes[l].predecessors.is_empty() {
            let v = map.lanes[l].speed_limit();
            spawners.push(Spawner {
                lane: l,
                rate_per_s: 0.8 * v / (gap_mean + 5.0 + 1.2 * v),
            });
        }
    }

    // --- Urban extras: parked cars, cyclists, pedestrians.
    let crossing_line = event_agent
        .filter(|_| event == Event::PedestrianStepOut)
        .map(|e| agents[e].route.eval(&map, 0.0).0);
    add_vulnerable_users(
        &mut map,
        &mut agents,
        &mut reserved,
        rng,
        family,
        crossing_line,
        sdc_lane,
        event,
        background.pedestrians,
    );
    // Car parks draw from a stream of their own, so the scene's other draws do not move with
    // them.
    let world_seed: u64 = rng.gen();
    let mut park_rng = ChaCha8Rng::seed_from_u64(world_seed.rotate_left(17) ^ CAR_PARK_STREAM);
    add_car_parks(&map, &mut agents, &mut park_rng, family, background);

    if agents[sdc].hold_until_s > t0 {
        slow_down_behind(&mut agents, sdc);
    }
    let world_rng = ChaCha8Rng::seed_from_u64(world_seed);
    let mut world = World::new(map, agents, sdc, world_rng, -WARMUP_STEPS);
    world.spawners = spawners;
    world.make_vehicle = background_vehicle;
    world.desired_speed_factor = speed_factor;
    Ok(Staged {
        world,
        event,
        event_agent,
    })
}

/// The lanes the SDC may start on: the main corridor's (straight, curved), the through
/// lanes long enough (merge) or the inbound arms (intersection), less those the event
/// cannot use.
fn sdc_lane_choices(
    map: &RoadMap,
    road_lanes: &[usize],
    family: Family,
    event: Event,
) -> Result<Vec<usize>, Reject> {
    let needs_neighbour = matches!(event, Event::CutIn | Event::StalledVehicle);
    let candidates: Vec<usize> = match family {
        Family::Straight | Family::Curved => {
            let c = &map.corridors[0];
            c.forward_lanes
                .iter()
                .chain(&c.backward_lanes)
                .copied()
                .collect()
        }
        Family::Merge => road_lanes
            .iter()
            .copied()
            .filter(|&l| {
                map.lanes[l].mandatory_merge_before.is_none()
                    && map.lanes[l].predecessors.is_empty()
                    && map.lanes[l].path.length() > 150.0
                    && map.lanes[l].path.start().h == map.lanes[road_lanes[0]].path.start().h
            })
            .collect(),
        Family::Intersection => map
            .corridors
            .iter()
            .flat_map(|c| c.backward_lanes.clone())
            .collect(),
    };
    let mut choices: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&l| {
            !needs_neighbour || !map.lanes[l].left.is_empty() || !map.lanes[l].right.is_empty()
        })
        .collect();
    if event == Event::MergeConflict {
        choices.retain(|&l| is_right_a(map, l));
    }
    if choices.is_empty() {
        return Err(format!(
            "no SDC lane for {} on this {} map",
            event.name(),
            family.name()
        ));
    }
    Ok(choices)
}

/// Where and how fast the SDC starts.
struct SdcStart {
    lane: usize,
    route: Route,
    s: f64,
    v: f64,
}

/// Places the SDC (agent [`SDC`]): its lane, route, position and speed, the space kept
/// clear around it, and the signal timing its approach needs.
fn place_sdc(
    d: &mut Draft,
    road_lanes: &[usize],
    family: Family,
    event: Event,
    sdc_mix: &SdcMix,
    mode: SdcMode,
    rng: &mut ChaCha8Rng,
) -> Result<SdcStart, Reject> {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let speed_factor = mode.speed_factor();
    let choices = sdc_lane_choices(map, road_lanes, family, event)?;
    let sdc_lane = choices[rng.gen_range(0..choices.len())];
    let limit = map.lanes[sdc_lane].speed_limit();
    let lane_len = map.lanes[sdc_lane].path.length();
    let (sdc_route, sdc_s) = if family == Family::Intersection {
        let d_stop = match event {
            Event::RedLightRunner => rng.gen_range(40.0..70.0),
            Event::PedestrianStepOut => rng.gen_range(70.0..115.0),
            Event::LeadHardBrake => rng.gen_range(40.0..95.0),
            _ => rng.gen_range(5.0..95.0),
        };
        let mut moves = vec![0];
        if connector(map, sdc_lane, 1).is_some() && event != Event::PedestrianStepOut {
            moves.push(1);
        }
        if connector(map, sdc_lane, -1).is_some() && event != Event::RedLightRunner {
            moves.push(-1);
        }
        let m = moves[rng.gen_range(0..moves.len())];
        let route = route_through(map, sdc_lane, m).ok_or("no connector for the SDC")?;
        (route, lane_len - d_stop - 2.4)
    } else if event == Event::MergeConflict {
        // The merger will start 10–60 m into the acceleration lane, about 25–45 m ahead.
        let accel = map
            .acceleration_lane()
            .ok_or("merge map without an acceleration lane")?;
        let a0 = map.lanes[accel].path.start();
        let (s_a0, _) = map.lanes[sdc_lane].path.project(a0.x, a0.y);
        let s = s_a0 + rng.gen_range(10.0..60.0) - rng.gen_range(25.0..45.0);
        if s < 20.0 {
            return Err("SDC would start before the map".into());
        }
        (extend_route(map, sdc_lane, rng), s)
    } else {
        (extend_route(map, sdc_lane, rng), rng.gen_range(60.0..100.0))
    };
    // Mundane intersections: a share start with the SDC's approach turning green.
    if family == Family::Intersection
        && event == Event::None
        && rng.gen_bool(sdc_mix.intersection_green)
    {
        if let (Some(plan), Some(head)) =
            (map.signals.as_mut(), map.lanes[sdc_route.lanes[1]].signal)
        {
            let start = rng.gen_range(-12.0..2.0);
            plan.offset_s = plan.offset_for_green_start(head.approach, start);
        }
    }
    let mut sdc_v = match mode {
        SdcMode::Parked | SdcMode::Waiting { .. } => 0.0,
        _ => limit * speed_factor * rng.gen_range(0.75..0.95),
    };
    if let (Some(plan), Some(head)) = (
        map.signals.as_ref(),
        sdc_route.lanes.get(1).and_then(|&c| map.lanes[c].signal),
    ) {
        let t0 = -(WARMUP_STEPS as f64) * 0.1;
        if event == Event::None && plan.light(head.approach, t0) != crate::signals::Light::Green {
            let d = sdc_route.cum[1] - sdc_s - 2.4;
            sdc_v = sdc_v.min((2.0 * 1.2 * (d - 4.0).max(0.0)).sqrt());
        }
    }
    let mut driver = sdc_agent(rng, sdc_route.clone(), sdc_s, sdc_v, limit * speed_factor);
    driver.hold_until_s = mode.hold_until_s();
    agents.push(driver);
    reserved.add_route(
        &sdc_route,
        sdc_s - 12.0 - 0.8 * sdc_v,
        sdc_s + 8.0 + 1.3 * sdc_v,
    );

    // Intersection signal timing: green for the SDC in events that need it moving.
    if let Some(plan) = map.signals.as_mut() {
        let approach = map.lanes[sdc_route.lanes[1]]
            .signal
            .map(|s| s.approach)
            .unwrap_or(0);
        if event != Event::None {
            if let Some(p) = plan
                .phases
                .iter_mut()
                .find(|p| p.approach == Some(approach))
            {
                p.green_s = 16.0;
            }
            let start = -(WARMUP_STEPS as f64) * 0.1 - rng.gen_range(1.0..4.0);
            plan.offset_s = plan.offset_for_green_start(approach, start);
        }
    }
    Ok(SdcStart {
        lane: sdc_lane,
        route: sdc_route,
        s: sdc_s,
        v: sdc_v,
    })
}

/// Background vehicles along every road lane, placed upstream from each lane's end
/// (connectors stay empty at the start).
fn add_background_traffic(
    d: &mut Draft,
    road_lanes: &[usize],
    gap_mean: f64,
    speed_factor: f64,
    rng: &mut ChaCha8Rng,
) {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let t0 = -(WARMUP_STEPS as f64) * 0.1;
    for &l in road_lanes {
        let lane = map.lanes[l].clone();
        let usable = lane
            .mandatory_merge_before
            .map_or(lane.path.length(), |e| e - 10.0);
        // Rear bumper of the vehicle placed last (placement runs upstream).
        let mut rear = usable - rng.gen_range(0.0..25.0);
        let mut ahead_v: Option<f64> = None;
        let red_ahead = lane.successors.iter().any(|&c| {
            map.lanes[c]
                .signal
                .zip(map.signals.as_ref())
                .is_some_and(|(sig, plan)| {
                    plan.light(sig.approach, t0) != crate::signals::Light::Green
                })
        });
        while rear > 3.0 {
            let route = extend_route(map, l, rng);
            let mut proto = background_vehicle(rng, map, route, rear, 0.0);
            proto.idm.v0 *= speed_factor;
            let gap = proto.idm.min_gap_m + rng.gen_range(0.0..2.0) * gap_mean;
            let half = proto.length / 2.0;
            let s = rear - gap - half;
            if s - half < 0.0 {
                break;
            }
            if !reserved.blocks(l, s - half - 2.0, s + half + 2.0) {
                let mut v = proto.idm.v0 * rng.gen_range(0.85..1.0);
                if let Some(va) = ahead_v {
                    // Roughly IDM-consistent: no faster than the leader, slower when close.
                    v = v
                        .min(va + 1.0)
                        .min(((gap - proto.idm.min_gap_m) / proto.idm.headway_s).max(0.0));
                }
                if red_ahead || lane.mandatory_merge_before.is_some() {
                    let d = usable + 10.0 * lane.mandatory_merge_before.is_some() as u8 as f64
                        - s
                        - half;
                    v = v.min((2.0 * 1.5 * (d - 4.0).max(0.0)).sqrt());
                }
                let mut a = proto;
                a.v = v.max(0.0);
                a.s = s;
                ahead_v = Some(a.v);
                agents.push(a);
            } else {
                ahead_v = None;
            }
            rear = s - half;
        }
    }
}

/// Vehicles placed upstream of a standing SDC on its lane start no faster than they can stop
/// behind it comfortably (1.5 m/s², 4 m short).
fn slow_down_behind(agents: &mut [Agent], sdc: usize) {
    let (lane, s_sdc, half) = {
        let a = &agents[sdc];
        (a.route.lanes[0], a.s, a.length / 2.0)
    };
    for (i, a) in agents.iter_mut().enumerate() {
        if i == sdc || a.fixed.is_some() || a.route.lanes[0] != lane || a.s >= s_sdc {
            continue;
        }
        let gap = s_sdc - a.s - half - a.length / 2.0;
        a.v = a.v.min((2.0 * 1.5 * (gap - 4.0).max(0.0)).sqrt());
    }
}

fn is_right_a(map: &RoadMap, l: usize) -> bool {
    // The main-road lane that the acceleration lane merges next to.
    map.lanes
        .iter()
        .any(|a| a.mandatory_merge_before.is_some() && a.left.contains(&l))
}

#[allow(clippy::too_many_arguments)]
fn add_vulnerable_users(
    map: &mut RoadMap,
    agents: &mut Vec<Agent>,
    reserved: &mut Reserved,
    rng: &mut ChaCha8Rng,
    family: Family,
    crossing: Option<Pose>,
    sdc_lane: usize,
    event: Event,
    pedestrians: [usize; 2],
) {
    let corridors = map.corridors.clone();
    for c in corridors.iter().filter(|c| c.urban) {
        // Parked cars just outside the edges (off-road, as in WOMD), 85 % of streets; on an
        // intersection arm (its reference starts at the stop line) clear of the crosswalk.
        if rng.gen_bool(0.85) {
            let first = if family == Family::Intersection {
                12.0
            } else {
                5.0
            };
            for (edge, side) in [(c.right_edge, -1.0), (c.left_edge, 1.0)] {
                let mut s = first + rng.gen_range(0.0..25.0);
                while s < c.reference.length() - 10.0 {
                    let (l, w, h) = car_size(rng);
                    let (rp, _) = c.reference.eval(s);
                    let (x, y) = rp.offset(0.0, edge + side * 1.15);
                    let near_crossing = crossing.is_some_and(|p| (p.x - x).hypot(p.y - y) < 6.0);
                    if rng.gen_bool(0.8) && !near_crossing {
                        let heading = if side < 0.0 {
                            rp.h
                        } else {
                            rp.h + std::f64::consts::PI
                        };
                        agents.push(parked_car(
                            map,
                            c.forward_lanes[0],
                            (l, w, h),
                            Pose::new(x, y, crate::geom::wrap(heading)),
                        ));
                    }
                    s += l + rng.gen_range(1.0..6.0);
                }
            }
        }
        // A cyclist in the rightmost lane of one direction.
        if family != Family::Intersection && event == Event::None && rng.gen_bool(0.35) {
            let lanes = if rng.gen_bool(0.5) {
                &c.forward_lanes
            } else {
                &c.backward_lanes
            };
            let lane = *lanes.last().unwrap_or(&c.forward_lanes[0]);
            let len = map.lanes[lane].path.length();
            let s = rng.gen_range(20.0..len * 0.7);
            if !reserved.blocks(lane, s - 25.0, s + 25.0) || lane != sdc_lane {
                // Clear the lane around the cyclist of already placed vehicles.
                agents.retain(|a| {
                    a.is_sdc
                        || a.fixed.is_some()
                        || a.route.lanes[a.route.lane_at(a.s)] != lane
                        || (a.s - s).abs() > 20.0
                });
                let route = extend_route(map, lane, rng);
                let v = rng.gen_range(4.0..6.5);
                let idm = Idm {
                    v0: v,
                    headway_s: 1.0,
                    min_gap_m: 1.5,
                    accel: 1.0,
                    decel: 2.0,
                    max_decel: 5.0,
                };
                let size = (
                    rng.gen_range(1.6..1.9),
                    rng.gen_range(0.6..0.8),
                    rng.gen_range(1.6..1.8),
                );
                let mut bike = agent(AgentKind::Cyclist, size, route, s, v, idm);
                bike.lat = Lateral::constant(-(map.lanes[lane].width / 2.0 - 0.7));
                bike.may_change_lanes = false;
                reserved.add(lane, s - 20.0, s + 20.0);
                agents.push(bike);
            }
        }
    }
    // Pedestrians on the walkways.
    let walks: Vec<usize> = (0..map.lanes.len())
        .filter(|&l| {
            map.lanes[l].kind == LaneKind::Walk
                && !map.lanes[l].crossing
                && map.lanes[l].path.length() > 20.0
        })
        .collect();
    if walks.is_empty() {
        return;
    }
    let count = rng.gen_range(pedestrians[0]..=pedestrians[1]);
    let mut placed: Vec<(usize, f64)> = Vec::new();
    for _ in 0..count {
        let l = walks[rng.gen_range(0..walks.len())];
        let len = map.lanes[l].path.length();
        let s = rng.gen_range(1.0..len - 1.0);
        if placed
            .iter()
            .any(|&(pl, ps)| pl == l && (ps - s).abs() < 3.0)
        {
            continue;
        }
        placed.push((l, s));
        let standing = rng.gen_bool(0.25);
        let idm = Idm {
            v0: if standing {
                0.0
            } else {
                rng.gen_range(1.0..1.6)
            },
            headway_s: 1.0,
            min_gap_m: 1.0,
            accel: 1.0,
            decel: 1.5,
            max_decel: 3.0,
        };
        let size = (
            rng.gen_range(0.5..0.9),
            rng.gen_range(0.5..0.9),
            rng.gen_range(1.5..1.9),
        );
        let route = extend_route(map, l, rng);
        let v = idm.v0;
        agents.push(agent(AgentKind::Pedestrian, size, route, s, v, idm));
    }
}

/// A car that stands at `pose` for the whole log; `lane` only anchors its (unused) route.
fn parked_car(map: &RoadMap, lane: usize, size: (f64, f64, f64), pose: Pose) -> Agent {
    let idm = Idm {
        v0: 0.0,
        headway_s: 1.0,
        min_gap_m: 1.0,
        accel: 1.0,
        decel: 1.0,
        max_decel: 1.0,
    };
    let mut a = agent(
        AgentKind::Vehicle,
        size,
        Route::new(map, vec![lane]),
        0.0,
        0.0,
        idm,
    );
    a.fixed = Some(pose);
    a
}

/// Mixed into the world's seed for the car parks' stream.
const CAR_PARK_STREAM: u64 = 0x9E37_79B9_7F4A_7C15;

/// Bay width along the street and depth across it; aisle between two rows (m).
const BAY_WIDTH_M: f64 = 2.7;
const BAY_DEPTH_M: f64 = 5.4;
const AISLE_M: f64 = 6.0;
/// Kerb-side clearance of the first row beyond the road edge: past the kerb-side parked
/// cars (edge + 1.15) and the two walkways (edge + 2.8 … 3.6).
const CAR_PARK_SETBACK_M: f64 = 4.8;
/// Least distance of a bay's centre from a road lane's centre line (half a lane, half a car
/// across, a margin) and from another parked car's centre.
const ROAD_CLEARANCE_M: f64 = 7.0;
const CAR_CLEARANCE_M: f64 = 2.5;

/// Off-street car parks beside urban streets: stretches of 20–60 m along either side, a share
/// of them lined by rows of perpendicular bays beyond the sidewalk, some bays occupied. A bay
/// is left empty where it would come near a road lane (curves, the cross street of an
/// intersection) or another object.
fn add_car_parks(
    map: &RoadMap,
    agents: &mut Vec<Agent>,
    rng: &mut ChaCha8Rng,
    family: Family,
    cfg: &Background,
) {
    if cfg.car_park_share <= 0.0 {
        return;
    }
    let road_points: Vec<(f64, f64)> = (0..map.lanes.len())
        .filter(|&l| is_road(map, l))
        .flat_map(|l| map.lanes[l].path.sample(3.0))
        .map(|p| (p[0], p[1]))
        .collect();
    let mut taken: Vec<(f64, f64)> = agents
        .iter()
        .filter_map(|a| a.fixed.map(|p| (p.x, p.y)))
        .collect();
    let near = |pts: &[(f64, f64)], x: f64, y: f64, r: f64| {
        pts.iter()
            .any(|&(px, py)| (px - x).powi(2) + (py - y).powi(2) < r * r)
    };
    let [rows_lo, rows_hi] = cfg.car_park_rows;
    for c in map.corridors.iter().filter(|c| c.urban) {
        let len = c.reference.length();
        for (edge, side) in [(c.right_edge, -1.0), (c.left_edge, 1.0)] {
            let depth = CAR_PARK_SETBACK_M + rows_hi as f64 * (BAY_DEPTH_M + AISLE_M);
            // An intersection arm's reference starts at its stop line: keep the parks out of
            // the corner, where the cross street's parks would be.
            let mut s = if family == Family::Intersection {
                edge.abs() + depth + 5.0
            } else {
                rng.gen_range(0.0..10.0)
            };
            while s < len - 5.0 {
                let stretch = rng.gen_range(20.0..60.0f64).min(len - 5.0 - s);
                if rng.gen_bool(cfg.car_park_share) {
                    let rows = rng.gen_range(rows_lo..=rows_hi);
                    for row in 0..rows {
                        let lat = CAR_PARK_SETBACK_M
                            + BAY_DEPTH_M / 2.0
                            + row as f64 * (BAY_DEPTH_M + AISLE_M);
                        let mut b = s + BAY_WIDTH_M / 2.0;
                        while b < s + stretch - BAY_WIDTH_M / 2.0 {
                            let at = b;
                            b += BAY_WIDTH_M;
                            let occupied = rng.gen_bool(cfg.car_park_occupancy);
                            let size = car_size(rng);
                            let nose_in = rng.gen_bool(0.5);
                            if !occupied {
                                continue;
                            }
                            let (rp, _) = c.reference.eval(at);
                            let (x, y) = rp.offset(0.0, edge + side * lat);
                            if near(&taken, x, y, CAR_CLEARANCE_M)
                                || near(&road_points, x, y, ROAD_CLEARANCE_M)
                            {
                                continue;
                            }
                            let across = rp.h + side * std::f64::consts::FRAC_PI_2;
                            let heading = if nose_in {
                                across
                            } else {
                                across + std::f64::consts::PI
                            };
                            taken.push((x, y));
                            agents.push(parked_car(
                                map,
                                c.forward_lanes[0],
                                size,
                                Pose::new(x, y, crate::geom::wrap(heading)),
                            ));
                        }
                    }
                }
                s += stretch;
            }
        }
    }
}
