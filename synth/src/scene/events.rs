//! The event of a critical scenario (method §2): the agent that carries it, placed
//! relative to the SDC with its script, and the space kept clear so that nothing else
//! interferes. One function per event kind.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{agent, car_size, route_through, Draft, Reject, SdcStart, SDC};
use crate::agents::{Agent, AgentKind, Idm, Route, Script};
use crate::config::Event;
use crate::geom::Path;
use crate::map::LaneKind;
use crate::world::extend_route;

/// Adds the agent that carries the event and returns its index.
fn carrier(agents: &mut Vec<Agent>, a: Agent) -> usize {
    agents.push(a);
    agents.len() - 1
}

/// Stages `event` around the SDC and returns the index of the agent that carries it
/// (`None` for a mundane scenario).
pub(super) fn stage_event(
    d: &mut Draft,
    event: Event,
    sdc: &SdcStart,
    rng: &mut ChaCha8Rng,
) -> Result<Option<usize>, Reject> {
    if event == Event::None {
        return Ok(None);
    }
    d.agents[SDC].may_change_lanes = false;
    // No tailgater that could rear-end a hard-braking SDC.
    d.reserved.add_route(&sdc.route, sdc.s - 50.0, sdc.s);
    let carrier = match event {
        Event::None => return Ok(None),
        Event::LeadHardBrake => lead_hard_brake(d, sdc, rng)?,
        Event::CutIn | Event::MergeConflict => cut_in(d, event, sdc, rng)?,
        Event::StalledVehicle => stalled_vehicle(d, sdc, rng)?,
        Event::PedestrianStepOut => pedestrian_step_out(d, sdc, rng)?,
        Event::RedLightRunner => red_light_runner(d, sdc, rng)?,
    };
    Ok(Some(carrier))
}

/// The SDC's leader, 1.0–1.5 s ahead, brakes hard to a stop or a crawl.
fn lead_hard_brake(d: &mut Draft, sdc: &SdcStart, rng: &mut ChaCha8Rng) -> Result<usize, Reject> {
    let Draft {
        agents, reserved, ..
    } = d;
    let (sdc_route, sdc_s, sdc_v) = (&sdc.route, sdc.s, sdc.v);
    let size = car_size(rng);
    let gap = sdc_v * rng.gen_range(1.0..1.5) + 3.0;
    let s = sdc_s + gap + (4.8 + size.0) / 2.0;
    let idm = Idm {
        v0: sdc_v,
        headway_s: 1.2,
        min_gap_m: 2.0,
        accel: 1.2,
        decel: 2.0,
        max_decel: 9.5,
    };
    let mut lead = agent(AgentKind::Vehicle, size, sdc_route.clone(), s, sdc_v, idm);
    lead.may_change_lanes = false;
    lead.hazard = true;
    lead.script = Script::HardBrake {
        at_step: rng.gen_range(15..45),
        decel: rng.gen_range(6.5..9.0),
        until_speed: if rng.gen_bool(0.5) {
            0.0
        } else {
            sdc_v * rng.gen_range(0.2..0.5)
        },
    };
    reserved.add_route(sdc_route, sdc_s, s + 40.0);
    Ok(carrier(agents, lead))
}

/// A slower car from the adjacent lane (cut-in) or the acceleration lane (merge
/// conflict) changes in just ahead of the SDC.
fn cut_in(
    d: &mut Draft,
    event: Event,
    sdc: &SdcStart,
    rng: &mut ChaCha8Rng,
) -> Result<usize, Reject> {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let (sdc_lane, sdc_route, sdc_s, sdc_v) = (sdc.lane, &sdc.route, sdc.s, sdc.v);
    let target_lane = if event == Event::MergeConflict {
        map.acceleration_lane().ok_or("no acceleration lane")?
    } else {
        let side = map.neighbours(sdc_lane);
        side[rng.gen_range(0..side.len())]
    };
    let size = car_size(rng);
    let v = sdc_v * rng.gen_range(0.7..0.92);
    let g = rng.gen_range(2.0..7.0);
    let closing = (sdc_v - v) * rng.gen_range(2.5..4.5);
    let ahead = g + 3.0 + closing + (4.8 + size.0) / 2.0;
    let (p, _) = sdc_route.eval(map, sdc_s + ahead);
    let (s_t, _) = map.lanes[target_lane].path.project(p.x, p.y);
    let room = map.lanes[target_lane]
        .mandatory_merge_before
        .unwrap_or(map.lanes[target_lane].path.length() - 60.0);
    if s_t < 5.0 || s_t > room - 40.0 {
        return Err(format!("{} vehicle would start off its lane", event.name()));
    }
    let route = extend_route(map, target_lane, rng);
    let idm = Idm {
        v0: v,
        headway_s: 1.0,
        min_gap_m: 2.0,
        accel: 1.0,
        decel: 2.5,
        max_decel: 8.0,
    };
    let mut cutter = agent(AgentKind::Vehicle, size, route, s_t, v, idm);
    cutter.may_change_lanes = false;
    cutter.hazard = true;
    cutter.script = Script::CutInto {
        target: sdc_lane,
        gap_lo: g,
        gap_hi: g + 4.0,
        duration_s: rng.gen_range(1.6..2.4),
    };
    reserved.add_route(sdc_route, sdc_s, sdc_s + ahead + 60.0);
    reserved.add(target_lane, s_t - 45.0, s_t + 45.0);
    if event == Event::MergeConflict {
        reserved.add(target_lane, 0.0, f64::INFINITY);
    }
    Ok(carrier(agents, cutter))
}

/// A stopped car in the SDC's lane, hidden by a lead that cuts out late into a
/// neighbouring lane.
fn stalled_vehicle(d: &mut Draft, sdc: &SdcStart, rng: &mut ChaCha8Rng) -> Result<usize, Reject> {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let (sdc_lane, sdc_route, sdc_s, sdc_v) = (sdc.lane, &sdc.route, sdc.s, sdc.v);
    let side = map.neighbours(sdc_lane);
    let escape = side[rng.gen_range(0..side.len())];
    let d_stalled = sdc_v * rng.gen_range(5.5..8.0) + 40.0;
    let s_st = sdc_s + d_stalled;
    if s_st > sdc_route.length() - 30.0 {
        return Err("stalled vehicle would sit past the road's end".into());
    }
    let size = car_size(rng);
    let mut stalled = agent(
        AgentKind::Vehicle,
        size,
        sdc_route.clone(),
        s_st,
        0.0,
        Idm {
            v0: 0.0,
            ..agents[SDC].idm
        },
    );
    stalled.stalled = true;
    stalled.may_change_lanes = false;
    let lead_size = car_size(rng);
    let s_lead = sdc_s + sdc_v * rng.gen_range(1.0..1.4) + 6.0 + (4.8 + lead_size.0) / 2.0;
    let idm = Idm {
        v0: sdc_v,
        headway_s: 1.2,
        min_gap_m: 2.0,
        accel: 1.0,
        decel: 2.0,
        max_decel: 8.0,
    };
    let mut lead = agent(
        AgentKind::Vehicle,
        lead_size,
        sdc_route.clone(),
        s_lead,
        sdc_v,
        idm,
    );
    lead.may_change_lanes = false;
    lead.hazard = true;
    let stalled_idx = agents.len();
    let duration = rng.gen_range(1.8..2.6);
    lead.script = Script::CutOut {
        stalled: stalled_idx,
        target: escape,
        trigger_gap: 0.7 * sdc_v * duration + rng.gen_range(2.0..8.0),
        duration_s: duration,
    };
    agents.push(stalled);
    let event_agent = carrier(agents, lead);
    reserved.add_route(sdc_route, sdc_s, f64::INFINITY);
    let (p0, _) = sdc_route.eval(map, sdc_s - 60.0);
    let (p1, _) = sdc_route.eval(map, s_st + 60.0);
    let esc = &map.lanes[escape].path;
    reserved.add(escape, esc.project(p0.x, p0.y).0, esc.project(p1.x, p1.y).0);
    // The SDC may swerve into the other neighbour too: keep it clear near the stalled car.
    for &o in side.iter().filter(|&&o| o != escape) {
        let op = &map.lanes[o].path;
        reserved.add(o, op.project(p0.x, p0.y).0, op.project(p1.x, p1.y).0);
    }
    Ok(event_agent)
}

/// A pedestrian at the kerb runs across the road ahead of the SDC.
fn pedestrian_step_out(
    d: &mut Draft,
    sdc: &SdcStart,
    rng: &mut ChaCha8Rng,
) -> Result<usize, Reject> {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let (sdc_lane, sdc_route, sdc_s, sdc_v) = (sdc.lane, &sdc.route, sdc.s, sdc.v);
    let sdc_here = sdc_route.eval(map, sdc_s).0;
    let ci = map
        .corridors
        .iter()
        .position(|c| c.forward_lanes.contains(&sdc_lane) || c.backward_lanes.contains(&sdc_lane))
        .ok_or("SDC lane is on no corridor")?;
    let c = map.corridors[ci].clone();
    if !c.urban {
        return Err("pedestrian event on a rural road".into());
    }
    let forward = c.forward_lanes.contains(&sdc_lane);
    let (s_ref, _) = c.reference.project(sdc_here.x, sdc_here.y);
    let d = sdc_v * rng.gen_range(4.0..7.0) + 15.0;
    let s_c = if forward { s_ref + d } else { s_ref - d };
    if s_c < 3.0 || s_c > c.reference.length() - 10.0 {
        return Err("pedestrian crossing would fall off the corridor".into());
    }
    // Kerb on the SDC's right (70 %) or left, crossing to the far sidewalk.
    let right_of_sdc = rng.gen_bool(0.7);
    let on_ref_right = right_of_sdc == forward;
    let (from, to) = if on_ref_right {
        (c.right_edge - 0.6, c.left_edge + 2.5)
    } else {
        (c.left_edge + 0.6, c.right_edge - 2.5)
    };
    let (rp, _) = c.reference.eval(s_c);
    let a = rp.offset(0.0, from);
    let b = rp.offset(0.0, to);
    let walk = map.add_lane(Path::segment(a, b), LaneKind::Walk, 0.8);
    let size = (
        rng.gen_range(0.5..0.8),
        rng.gen_range(0.5..0.8),
        rng.gen_range(1.5..1.9),
    );
    let idm = Idm {
        v0: 0.0,
        headway_s: 0.5,
        min_gap_m: 0.3,
        accel: 3.0,
        decel: 2.0,
        max_decel: 4.0,
    };
    let mut ped = agent(
        AgentKind::Pedestrian,
        size,
        Route::new(map, vec![walk]),
        0.4,
        0.0,
        idm,
    );
    ped.hazard = true;
    ped.may_change_lanes = false;
    ped.script = Script::StepOut {
        tta_s: rng.gen_range(1.7..2.6),
        speed: rng.gen_range(1.8..2.8),
    };
    let sdc_to_cross = sdc_route.project(map, rp.x, rp.y, sdc_s, sdc_s + 200.0).0;
    reserved.add_route(sdc_route, sdc_s, sdc_to_cross + 40.0);
    Ok(carrier(agents, ped))
}

/// A cross-street car, timed to reach the conflict point with the SDC, runs its red light.
fn red_light_runner(d: &mut Draft, sdc: &SdcStart, rng: &mut ChaCha8Rng) -> Result<usize, Reject> {
    let Draft {
        map,
        agents,
        reserved,
    } = d;
    let (sdc_route, sdc_s, sdc_v) = (&sdc.route, sdc.s, sdc.v);
    let conn = sdc_route.lanes[1];
    let approach = map.lanes[conn]
        .signal
        .map(|s| s.approach)
        .ok_or("SDC route has no signal")?;
    let arm = if rng.gen_bool(0.5) {
        (approach + 1) % 4
    } else {
        (approach + 3) % 4
    };
    let inbound = map.corridors[arm].backward_lanes.clone();
    let r_lane = inbound[rng.gen_range(0..inbound.len())];
    let r_route = route_through(map, r_lane, 0).ok_or("runner has no straight connector")?;
    // Conflict point of the two connectors.
    let sp = &map.lanes[conn].path;
    let rp = &map.lanes[r_route.lanes[1]].path;
    let mut best = (f64::INFINITY, 0.0, 0.0);
    let n = (sp.length() / 0.25) as usize;
    for k in 0..=n {
        let u = sp.length() * k as f64 / n as f64;
        let (q, _) = sp.eval(u);
        let (ur, _) = rp.project(q.x, q.y);
        let (qr, _) = rp.eval(ur);
        let dist = (q.x - qr.x).hypot(q.y - qr.y);
        if dist < best.0 {
            best = (dist, u, ur);
        }
    }
    if best.0 > 1.0 {
        return Err("runner path does not cross the SDC path".into());
    }
    let s_conf = sdc_route.cum[1] + best.1;
    let t_sdc = (s_conf - sdc_s) / sdc_v;
    let v_r = rng.gen_range(11.0..16.0);
    let s_r_conf = r_route.cum[1] + best.2;
    let s_r0 = s_r_conf - v_r * (t_sdc + rng.gen_range(-0.6..0.4));
    if s_r0 < 5.0 {
        return Err("runner would start off the map".into());
    }
    let size = car_size(rng);
    let idm = Idm {
        v0: v_r,
        headway_s: 0.8,
        min_gap_m: 1.0,
        accel: 1.5,
        decel: 3.0,
        max_decel: 8.0,
    };
    let stop_line = r_route.cum[1];
    let mut runner = agent(AgentKind::Vehicle, size, r_route, s_r0, v_r, idm);
    runner.ignore_signals = true;
    runner.hazard = true;
    runner.may_change_lanes = false;
    runner.script = Script::Runner {
        stop_line_s: stop_line,
    };
    reserved.add(r_lane, s_r0 - 40.0, f64::INFINITY);
    reserved.add_route(sdc_route, sdc_s, f64::INFINITY);
    Ok(carrier(agents, runner))
}
