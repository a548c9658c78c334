//! Rollout logs in MCAP: JSON messages with JSON schemas, so Foxglove (or any MCAP
//! reader) can open and replay an episode.
//!
//! Topics (log time = timestep × 0.1 s):
//! - `/map` (`eval.Map`, once): every map feature as a polyline with its type;
//! - `/sdc` (`eval.SdcState`, per step): simulated SDC pose, speed, box and its logged pose;
//! - `/objects` (`eval.Objects`, per step): every other valid object's pose and box;
//! - `/traffic_lights` (`eval.TrafficLights`, per step): valid signals, state and stop point;
//! - `/flags` (`eval.StepFlags`, per step): both protocols' per-step collision, off-road
//!   and red-light flags;
//! - `/scene` (`foxglove.SceneUpdate`, per step): boxes as cubes and the map as line
//!   strips, for Foxglove's 3D panel;
//! - `/episode` (`eval.Episode`, once, at the end): the episode's metrics and failure.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use serde_json::{json, Value};

use crate::episode::Rollout;
use crate::error::{io_err, EvalError, Result};
use crate::metrics::{Metric, ProtocolResult};

/// Nanoseconds per simulation step.
const STEP_NS: u64 = 100_000_000;

fn schema(name: &str, properties: Value) -> Value {
    json!({"$schema": "http://json-schema.org/draft-07/schema#", "title": name, "type": "object", "properties": properties})
}

fn num_schema() -> Value {
    json!({"type": "number"})
}

/// A reduced JSON schema of `foxglove.SceneUpdate` covering the fields written here.
fn scene_update_schema() -> Value {
    let vec3 = json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
    let quat = json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}});
    let color = json!({"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}});
    let time = json!({"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}});
    let pose = json!({"type": "object", "properties": {"position": vec3, "orientation": quat}});
    let cube =
        json!({"type": "object", "properties": {"pose": pose, "size": vec3, "color": color}});
    let line = json!({"type": "object", "properties": {
        "type": {"type": "integer"}, "pose": pose, "thickness": {"type": "number"},
        "scale_invariant": {"type": "boolean"}, "points": {"type": "array", "items": vec3},
        "color": color, "colors": {"type": "array", "items": color},
        "indices": {"type": "array", "items": {"type": "integer"}}}});
    let any_array = json!({"type": "array", "items": {"type": "object"}});
    let entity = json!({"type": "object", "properties": {
        "timestamp": time, "frame_id": {"type": "string"}, "id": {"type": "string"},
        "lifetime": time, "frame_locked": {"type": "boolean"}, "metadata": any_array,
        "arrows": any_array, "cubes": {"type": "array", "items": cube}, "spheres": any_array,
        "cylinders": any_array, "lines": {"type": "array", "items": line}, "triangles": any_array,
        "texts": any_array, "models": any_array}});
    schema(
        "foxglove.SceneUpdate",
        json!({"deletions": {"type": "array", "items": {"type": "object"}}, "entities": {"type": "array", "items": entity}}),
    )
}

fn time_json(t: usize) -> Value {
    let ns = t as u64 * STEP_NS;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn pose_json(x: f64, y: f64, z: f64, yaw: f64) -> Value {
    json!({"position": {"x": x, "y": y, "z": z},
           "orientation": {"x": 0.0, "y": 0.0, "z": (yaw / 2.0).sin(), "w": (yaw / 2.0).cos()}})
}

fn entity(
    t: usize,
    id: &str,
    cubes: Vec<Value>,
    lines: Vec<Value>,
    lifetime_steps: usize,
) -> Value {
    json!({"timestamp": time_json(t), "frame_id": "map", "id": id, "lifetime": time_json(lifetime_steps),
           "frame_locked": false, "metadata": [], "arrows": [], "cubes": cubes, "spheres": [],
           "cylinders": [], "lines": lines, "triangles": [], "texts": [], "models": []})
}

fn colour_of_kind(kind: i32) -> Value {
    let (r, g, b) = match kind {
        0..=3 => (0.6, 0.6, 0.6),
        9..=13 => (0.9, 0.75, 0.1),
        5..=8 => (0.9, 0.9, 0.9),
        14..=16 => (0.1, 0.1, 0.1),
        _ => (0.4, 0.6, 0.9),
    };
    json!({"r": r, "g": g, "b": b, "a": 1.0})
}

/// The metric values of one protocol as a JSON object (null where undefined).
fn metrics_json(r: &ProtocolResult) -> Value {
    let mut m = serde_json::Map::new();
    for metric in Metric::ALL {
        m.insert(
            metric.episode_column().to_string(),
            r.values[metric.index()]
                .filter(|v| v.is_finite())
                .map_or(Value::Null, Value::from),
        );
    }
    Value::Object(m)
}

struct Log {
    w: Writer<BufWriter<File>>,
    seq: u32,
    path: std::path::PathBuf,
}

impl Log {
    fn mcap_err(&self, e: mcap::McapError) -> EvalError {
        EvalError::Mcap {
            path: self.path.clone(),
            reason: e.to_string(),
        }
    }

    fn channel(&mut self, topic: &str, schema_name: &str, schema: &Value) -> Result<u16> {
        let data = serde_json::to_vec(schema)?;
        let sid = self
            .w
            .add_schema(schema_name, "jsonschema", &data)
            .map_err(|e| self.mcap_err(e))?;
        self.w
            .add_channel(sid, topic, "json", &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))
    }

    fn write(&mut self, channel: u16, t: usize, msg: &Value) -> Result<()> {
        let data = serde_json::to_vec(msg)?;
        let time = t as u64 * STEP_NS;
        self.seq += 1;
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: time,
            publish_time: time,
        };
        self.w
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.mcap_err(e))
    }
}

/// The log's channels, one per topic.
struct Channels {
    map: u16,
    sdc: u16,
    objects: u16,
    lights: u16,
    flags: u16,
    scene: u16,
    episode: u16,
}

impl Log {
    /// Registers every topic with its JSON schema.
    fn channels(&mut self) -> Result<Channels> {
        let n = num_schema();
        let b = json!({"type": "boolean"});
        let i = json!({"type": "integer"});
        let map = self.channel(
            "/map",
            "eval.Map",
            &schema("eval.Map", json!({"scenario_id": {"type": "string"}, "polylines": {"type": "array", "items": {"type": "object", "properties": {
                "id": i, "kind": i, "points": {"type": "array", "items": {"type": "array", "items": n}}}}}})),
        )?;
        let sdc = self.channel(
            "/sdc",
            "eval.SdcState",
            &schema(
                "eval.SdcState",
                json!({"timestep": i, "x": n, "y": n, "yaw": n, "speed": n, "length": n, "width": n,
                "valid": b, "log_x": n, "log_y": n, "log_valid": b}),
            ),
        )?;
        let objects = self.channel(
            "/objects",
            "eval.Objects",
            &schema("eval.Objects", json!({"timestep": i, "objects": {"type": "array", "items": {"type": "object", "properties": {
                "index": i, "id": i, "object_type": i, "x": n, "y": n, "yaw": n, "speed": n, "length": n, "width": n}}}})),
        )?;
        let lights = self.channel(
            "/traffic_lights",
            "eval.TrafficLights",
            &schema("eval.TrafficLights", json!({"timestep": i, "lights": {"type": "array", "items": {"type": "object", "properties": {
                "lane_id": i, "state": i, "red": b, "x": n, "y": n}}}})),
        )?;
        let flags = self.channel(
            "/flags",
            "eval.StepFlags",
            &schema(
                "eval.StepFlags",
                json!({"timestep": i, "waymax_collision": b, "waymax_offroad": b, "waymax_red_light": b,
                "study_collision": b, "study_offroad": b, "study_red_light": b}),
            ),
        )?;
        let scene = self.channel("/scene", "foxglove.SceneUpdate", &scene_update_schema())?;
        let episode = self.channel(
            "/episode",
            "eval.Episode",
            &schema(
                "eval.Episode",
                json!({"scenario_id": {"type": "string"}, "agent": {"type": "string"}, "seed": i,
                "failure": {"type": ["string", "null"]}, "failure_step": {"type": ["integer", "null"]},
                "waymax": {"type": "object"}, "study": {"type": "object"}}),
            ),
        )?;
        Ok(Channels {
            map,
            sdc,
            objects,
            lights,
            flags,
            scene,
            episode,
        })
    }
}

/// Writes step `t`: the SDC, the other objects (also as scene cubes), the traffic lights
/// and the metric flags.
fn write_step(log: &mut Log, ch: &Channels, r: &Rollout, t: usize) -> Result<()> {
    let (scene, traj) = (&r.scene, &r.sim);
    let sdc = scene.sdc_index();
    let tl = &scene.traffic_lights;
    let s = traj.kinematic(sdc, t);
    let l = scene.log.kinematic(sdc, t);
    let k = traj.idx(sdc, t);
    log.write(
        ch.sdc,
        t,
        &json!({"timestep": t, "x": s.x, "y": s.y, "yaw": s.yaw, "speed": s.speed(), "length": traj.length[k],
                "width": traj.width[k], "valid": s.valid, "log_x": l.x, "log_y": l.y, "log_valid": l.valid}),
    )?;
    let mut objects = Vec::new();
    let mut cubes = Vec::new();
    for o in (0..traj.num_objects).filter(|&o| traj.valid[traj.idx(o, t)]) {
        let j = traj.idx(o, t);
        let st = traj.kinematic(o, t);
        if o != sdc {
            objects.push(json!({"index": o, "id": scene.metadata.id[o], "object_type": scene.metadata.object_type[o],
                "x": st.x, "y": st.y, "yaw": st.yaw, "speed": st.speed(), "length": traj.length[j], "width": traj.width[j]}));
        }
        let colour = if o == sdc {
            json!({"r": 0.85, "g": 0.1, "b": 0.1, "a": 1.0})
        } else {
            json!({"r": 0.1, "g": 0.4, "b": 0.85, "a": 0.8})
        };
        cubes.push(json!({"pose": pose_json(st.x as f64, st.y as f64, traj.height[j].max(0.0) as f64 / 2.0, st.yaw as f64),
            "size": {"x": traj.length[j], "y": traj.width[j], "z": traj.height[j].max(0.1)}, "color": colour}));
    }
    log.write(ch.objects, t, &json!({"timestep": t, "objects": objects}))?;
    log.write(
        ch.scene,
        t,
        &json!({"deletions": [], "entities": [entity(t, "objects", cubes, Vec::new(), 1)]}),
    )?;
    let lights: Vec<Value> = (0..tl.num_lights)
        .map(|l| tl.idx(l, t))
        .filter(|&i| t < tl.num_steps && tl.valid[i])
        .map(|i| {
            json!({"lane_id": tl.lane_id[i], "state": tl.state[i],
                   "red": womd::SignalState::from_i32(tl.state[i]).is_red(), "x": tl.stop_x[i], "y": tl.stop_y[i]})
        })
        .collect();
    log.write(ch.lights, t, &json!({"timestep": t, "lights": lights}))?;
    let (w, st) = (&r.waymax.steps, &r.study.steps);
    let at = |v: &Vec<bool>| v.get(t).copied().unwrap_or(false);
    log.write(
        ch.flags,
        t,
        &json!({"timestep": t, "waymax_collision": at(&w.collision), "waymax_offroad": at(&w.offroad),
                "waymax_red_light": at(&w.red_light), "study_collision": at(&st.collision),
                "study_offroad": at(&st.offroad), "study_red_light": at(&st.red_light)}),
    )?;
    Ok(())
}

/// Writes the MCAP log of one kept rollout.
pub fn write_rollout_mcap(path: &Path, r: &Rollout) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let file = File::create(path).map_err(io_err(path))?;
    // zstd chunks: the JSON messages of a real scene's episode shrink from ~4.5 MB; one
    // compression thread keeps the bytes the same from run to run.
    let w = WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(|e| EvalError::Mcap {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    let mut log = Log {
        w,
        seq: 0,
        path: path.to_path_buf(),
    };
    let ch = log.channels()?;
    let traj = &r.sim;
    let polylines: Vec<Value> = r
        .map
        .polylines
        .iter()
        .map(|p| json!({"id": p.id, "kind": p.kind, "points": p.points}))
        .collect();
    log.write(
        ch.map,
        0,
        &json!({"scenario_id": r.scenario_id, "polylines": polylines}),
    )?;
    let map_lines: Vec<Value> = r
        .map
        .polylines
        .iter()
        .filter(|p| p.points.len() >= 2)
        .map(|p| {
            let pts: Vec<Value> = p.points.iter().map(|q| json!({"x": q[0], "y": q[1], "z": 0.0})).collect();
            json!({"type": 0, "pose": pose_json(0.0, 0.0, 0.0, 0.0), "thickness": 0.15, "scale_invariant": false,
                   "points": pts, "color": colour_of_kind(p.kind), "colors": [], "indices": []})
        })
        .collect();
    // Lifetime 0: the map entity persists for the whole replay.
    log.write(
        ch.scene,
        0,
        &json!({"deletions": [], "entities": [entity(0, "map", Vec::new(), map_lines, 0)]}),
    )?;

    for t in 0..traj.num_steps {
        write_step(&mut log, &ch, r, t)?;
    }
    let end = traj.num_steps.saturating_sub(1);
    log.write(
        ch.episode,
        end,
        &json!({"scenario_id": r.scenario_id, "agent": r.agent, "seed": r.seed,
                "failure": r.failure.as_ref().map(|f| f.reason.clone()),
                "failure_step": r.failure.as_ref().and_then(|f| f.step),
                "waymax": metrics_json(&r.waymax), "study": metrics_json(&r.study)}),
    )?;
    log.w.finish().map_err(|e| log.mcap_err(e))?;
    Ok(())
}
