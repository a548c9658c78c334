//! Runs a staged world for the 91 logged steps and writes what a sensor log would hold
//! into a [`womd::Scenario`]: tracks with ids, types, per-step states and valid flags
//! (invalid states zero-filled), signals per step, the SDC, tracks to predict and objects
//! of interest.

use crate::config::Event;
use crate::scene::Staged;
use crate::world::World;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use womd::{Objects, Payload, RequiredPrediction, Scenario, Signals};

/// WOMD's step count at 10 Hz.
pub const NUM_STEPS: usize = 91;
/// WOMD's current step.
pub const CURRENT_INDEX: usize = 10;
/// Objects farther than this from the SDC are not logged at that step (sensor range).
pub const SENSOR_RANGE_M: f64 = 90.0;

/// One logged state.
#[derive(Debug, Clone, Copy)]
struct State {
    x: f64,
    y: f64,
    yaw: f64,
    v: f64,
}

/// A finished run: the scenario, and per object whether its log must pass the checks.
pub struct Recorded {
    pub scenario: Scenario,
    /// Per scenario object: a moving road vehicle (checked for overlap and off-road).
    pub checked: Vec<bool>,
    /// Log step at which the event fired, if any.
    pub event_step: Option<i64>,
    /// Scenario object index of the event agent.
    pub event_object: Option<usize>,
}

fn run_world(world: &mut World) -> Vec<Vec<Option<State>>> {
    while world.step < 0 {
        world.advance();
    }
    let mut log: Vec<Vec<Option<State>>> = Vec::new();
    for t in 0..NUM_STEPS {
        world.snapshot();
        while log.len() < world.agents.len() {
            log.push(vec![None; NUM_STEPS]);
        }
        let sdc = world.pose_of(world.sdc);
        for (i, a) in world.agents.iter().enumerate() {
            if !a.active {
                continue;
            }
            let p = world.pose_of(i);
            if (p.x - sdc.x).hypot(p.y - sdc.y) > SENSOR_RANGE_M {
                continue;
            }
            let moving = a.fixed.is_none() && !a.stalled;
            log[i][t] = Some(State {
                x: p.x,
                y: p.y,
                yaw: p.h,
                v: if moving { a.v } else { 0.0 },
            });
        }
        if t + 1 < NUM_STEPS {
            world.advance();
        }
    }
    log
}

/// Tracks to predict (the event agent first, then the nearest movers valid now and at the
/// end, then the SDC) and the objects of interest: the SDC and the object it interacts
/// with (the event agent, else the first mover that comes within 10 m of it).
fn tracks_and_interest(
    obj: &Objects,
    sdc_index: usize,
    event_object: Option<usize>,
) -> (Vec<RequiredPrediction>, Vec<i64>) {
    let (a_n, t_n) = (obj.num_objects, obj.num_steps);
    let valid = |o: usize, t: usize| obj.valid[o * t_n + t];
    let dist_now = |o: usize| {
        let (k, s) = (o * t_n + CURRENT_INDEX, sdc_index * t_n + CURRENT_INDEX);
        (obj.x[k] - obj.x[s]).hypot(obj.y[k] - obj.y[s])
    };
    let mut candidates: Vec<usize> = (0..a_n)
        .filter(|&o| o != sdc_index && valid(o, CURRENT_INDEX) && valid(o, t_n - 1))
        .filter(|&o| {
            let (k0, k1) = (o * t_n + CURRENT_INDEX, o * t_n + t_n - 1);
            (obj.x[k1] - obj.x[k0]).hypot(obj.y[k1] - obj.y[k0]) > 2.0
        })
        .collect();
    candidates.sort_by(|&a, &b| dist_now(a).total_cmp(&dist_now(b)).then(a.cmp(&b)));
    let mut ttp: Vec<RequiredPrediction> = Vec::new();
    if let Some(e) = event_object.filter(|&e| valid(e, CURRENT_INDEX)) {
        ttp.push(RequiredPrediction {
            track_index: e,
            difficulty: 2,
        });
    }
    for &o in &candidates {
        if ttp.len() >= 4 {
            break;
        }
        if !ttp.iter().any(|r| r.track_index == o) {
            ttp.push(RequiredPrediction {
                track_index: o,
                difficulty: 1,
            });
        }
    }
    ttp.push(RequiredPrediction {
        track_index: sdc_index,
        difficulty: 1,
    });
    let mut ooi = Vec::new();
    let partner = event_object.or_else(|| {
        candidates.iter().copied().find(|&o| {
            (0..t_n).any(|t| {
                let (k, s) = (o * t_n + t, sdc_index * t_n + t);
                obj.valid[k] && (obj.x[k] - obj.x[s]).hypot(obj.y[k] - obj.y[s]) < 10.0
            })
        })
    });
    if let Some(p) = partner {
        ooi = vec![obj.id[sdc_index], obj.id[p]];
    }
    (ttp, ooi)
}

/// The signals: one per connector lane, matched by lane id, every step valid.
fn signals(world: &World) -> Signals {
    let t_n = NUM_STEPS;
    let mut signals = Signals {
        num_steps: t_n,
        ..Default::default()
    };
    if let Some(plan) = world.map.signals.as_ref() {
        let heads: Vec<_> = world
            .map
            .lanes
            .iter()
            .filter_map(|l| l.signal.map(|s| (l, s)))
            .collect();
        for (lane, head) in heads {
            signals.lane_ids.push(lane.id);
            let p = lane.path.start();
            for t in 0..t_n {
                let light = plan.light(head.approach, t as f64 * 0.1);
                signals.state.push(light.womd_state(head.left_turn));
                signals.stop_point.push([p.x, p.y, 0.0]);
                signals.valid.push(true);
            }
        }
    }
    signals
}

/// Runs the staged world and builds the scenario.
pub fn record(mut staged: Staged, scenario_id: String, rng: &mut ChaCha8Rng) -> Recorded {
    let log = run_world(&mut staged.world);
    let world = &staged.world;
    // Objects that were logged at least once, in a shuffled order (the SDC is not always first).
    let mut order: Vec<usize> = (0..log.len())
        .filter(|&i| log[i].iter().any(Option::is_some))
        .collect();
    order.shuffle(rng);
    let a_n = order.len();
    let t_n = NUM_STEPS;
    let id_base: i64 = rng.gen_range(1..2000);
    let mut obj = Objects {
        num_objects: a_n,
        num_steps: t_n,
        id: (0..a_n as i64)
            .map(|k| id_base + k * 3 + rng.gen_range(0..3))
            .collect(),
        object_type: order
            .iter()
            .map(|&i| world.agents[i].kind.object_type())
            .collect(),
        x: vec![0.0; a_n * t_n],
        y: vec![0.0; a_n * t_n],
        z: vec![0.0; a_n * t_n],
        yaw: vec![0.0; a_n * t_n],
        length: vec![0.0; a_n * t_n],
        width: vec![0.0; a_n * t_n],
        height: vec![0.0; a_n * t_n],
        vel_x: vec![0.0; a_n * t_n],
        vel_y: vec![0.0; a_n * t_n],
        valid: vec![false; a_n * t_n],
    };
    for (o, &i) in order.iter().enumerate() {
        let a = &world.agents[i];
        for (t, st) in log[i].iter().enumerate() {
            let Some(st) = st else { continue };
            let k = o * t_n + t;
            obj.x[k] = st.x;
            obj.y[k] = st.y;
            obj.z[k] = a.height / 2.0;
            obj.yaw[k] = womd::wrap_angle_f32(crate::geom::wrap(st.yaw) as f32);
            obj.length[k] = a.length as f32;
            obj.width[k] = a.width as f32;
            obj.height[k] = a.height as f32;
            obj.vel_x[k] = (st.v * st.yaw.cos()) as f32;
            obj.vel_y[k] = (st.v * st.yaw.sin()) as f32;
            obj.valid[k] = true;
        }
    }
    let sdc_index = order.iter().position(|&i| i == world.sdc).unwrap_or(0);
    let event_object = staged
        .event_agent
        .and_then(|e| order.iter().position(|&i| i == e));
    let event_step = staged.event_agent.and_then(|e| world.agents[e].fired_at);
    let checked: Vec<bool> = order
        .iter()
        .map(|&i| world.agents[i].is_checked())
        .collect();

    let (ttp, ooi) = tracks_and_interest(&obj, sdc_index, event_object);
    let signals = signals(world);
    let scenario = Scenario {
        id: scenario_id,
        payload: Payload::Scenario,
        timestamps_seconds: (0..t_n).map(|t| t as f64 / 10.0).collect(),
        current_time_index: CURRENT_INDEX,
        sdc_index,
        objects: obj,
        tracks_to_predict: ttp,
        objects_of_interest: ooi,
        map_features: world.map.to_features(),
        roadgraph_samples: None,
        signals,
    };
    Recorded {
        scenario,
        checked,
        event_step: if staged.event == Event::None {
            None
        } else {
            event_step
        },
        event_object,
    }
}
