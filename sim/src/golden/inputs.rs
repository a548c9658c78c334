//! Builds simulator states from a golden file's `inputs` (no `womd` needed), exactly as
//! the generator's verifier rebuilt Waymax states from them.

use super::json::Field;
use crate::error::Result;
use crate::state::{ObjectMetadata, RoadgraphPoints, Scene, TrafficLights, Trajectory};

/// The log trajectory of `inputs.objects`.
pub fn trajectory(objects: &Field<'_>) -> Result<Trajectory> {
    let n = objects.get("num_objects")?.as_usize()?;
    let t = objects.get("num_timesteps")?.as_usize()?;
    let shape = [n, t];
    let f = |k: &str| objects.get(k)?.f32s(&shape);
    Ok(Trajectory {
        num_objects: n,
        num_steps: t,
        x: f("x")?,
        y: f("y")?,
        z: f("z")?,
        yaw: f("yaw")?,
        vel_x: f("vel_x")?,
        vel_y: f("vel_y")?,
        length: f("length")?,
        width: f("width")?,
        height: f("height")?,
        valid: objects.get("valid")?.bools(&shape)?,
    })
}

/// Object metadata of `inputs.objects`.
pub fn metadata(objects: &Field<'_>) -> Result<ObjectMetadata> {
    let n = objects.get("num_objects")?.as_usize()?;
    let shape = [n];
    Ok(ObjectMetadata {
        id: objects.get("id")?.i64s(&shape)?,
        object_type: objects
            .get("object_type")?
            .i64s(&shape)?
            .into_iter()
            .map(|v| v as i32)
            .collect(),
        is_sdc: objects.get("is_sdc")?.bools(&shape)?,
        is_valid: objects.get("is_valid")?.bools(&shape)?,
        is_modeled: objects.get("is_modeled")?.bools(&shape)?,
        objects_of_interest: objects.get("objects_of_interest")?.bools(&shape)?,
        sdc_index: objects.get("sdc_index")?.as_usize()?,
    })
}

/// Roadgraph points of a `{x, y, z, dir_*, type, id, valid}` object.
pub fn roadgraph(rg: &Field<'_>) -> Result<RoadgraphPoints> {
    let p = rg.get("x")?.array_len()?;
    let shape = [p];
    let f = |k: &str| rg.get(k)?.f32s(&shape);
    Ok(RoadgraphPoints {
        x: f("x")?,
        y: f("y")?,
        z: f("z")?,
        dir_x: f("dir_x")?,
        dir_y: f("dir_y")?,
        dir_z: f("dir_z")?,
        kind: rg
            .get("type")?
            .i64s(&shape)?
            .into_iter()
            .map(|v| v as i32)
            .collect(),
        id: rg.get("id")?.i64s(&shape)?,
        valid: rg.get("valid")?.bools(&shape)?,
    })
}

/// Traffic lights of `inputs.traffic_lights`.
pub fn traffic_lights(tl: &Field<'_>, num_steps: usize) -> Result<TrafficLights> {
    let l = tl.get("num_lights")?.as_usize()?;
    let shape = [l, num_steps];
    let f = |k: &str| tl.get(k)?.f32s(&shape);
    Ok(TrafficLights {
        num_lights: l,
        num_steps,
        lane_id: tl.get("lane_id")?.i64s(&shape)?,
        state: tl
            .get("state")?
            .i64s(&shape)?
            .into_iter()
            .map(|v| v as i32)
            .collect(),
        stop_x: f("stop_x")?,
        stop_y: f("stop_y")?,
        stop_z: f("stop_z")?,
        valid: tl.get("valid")?.bools(&shape)?,
    })
}

/// The scene of a case file's `inputs`.
pub fn scene(inputs: &Field<'_>, scenario_id: &str) -> Result<Scene> {
    let objects = inputs.get("objects")?;
    let log = trajectory(&objects)?;
    let t = log.num_steps;
    Scene::new(
        scenario_id.to_string(),
        log,
        metadata(&objects)?,
        roadgraph(&inputs.get("roadgraph")?)?,
        traffic_lights(&inputs.get("traffic_lights")?, t)?,
    )
}

/// Reads a golden case file and builds the scene of its `inputs`.
pub fn scene_from_golden_file(path: &std::path::Path) -> Result<Scene> {
    let value = super::read_json(path)?;
    let file = path.display().to_string();
    let root = super::json::root(&file, &value);
    let case = root.get("case")?.as_str()?.to_string();
    scene(&root.get("inputs")?, &case)
}
