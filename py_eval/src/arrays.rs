//! The orchestrator's scenes as the arrays of a batched Waymax `SimulatorState`.
//!
//! Input: converted [`Scene`]s (`sim::convert::scene_from_scenario`, the same ones the
//! native backend steps). Output: one flat, C-ordered buffer per Waymax dataclass field,
//! batch first, in Waymax's dtypes with jax x64 off (float32, int32, bool):
//!
//! | field | shape | dtype |
//! |---|---|---|
//! | `log_trajectory.{x,y,z,vel_x,vel_y,yaw,length,width,height}` | [B, N, T] | float32 |
//! | `log_trajectory.valid` | [B, N, T] | bool |
//! | `log_trajectory.timestamp_micros` | [B, N, T] | int32 |
//! | `object_metadata.{ids,object_types}` | [B, N] | int32 |
//! | `object_metadata.{is_sdc,is_modeled,is_valid,objects_of_interest}` | [B, N] | bool |
//! | `roadgraph_points.{x,y,z,dir_x,dir_y,dir_z}` | [B, P] | float32 |
//! | `roadgraph_points.{types,ids}` | [B, P] | int32 |
//! | `roadgraph_points.valid` | [B, P] | bool |
//! | `log_traffic_light.{x,y,z}` | [B, L, T] | float32 |
//! | `log_traffic_light.{state,lane_ids}` | [B, L, T] | int32 |
//! | `log_traffic_light.valid` | [B, L, T] | bool |
//!
//! Padding is the converter's (−1 floats and ids, type −1, invalid). A scene does not
//! hold timestamps: `timestamp_micros` is the step index × 100 000 µs at valid steps
//! and −1 elsewhere, the 0.1 s grid the logs are sampled on (a real record's own
//! timestamps jitter around it by tens of µs). No Waymax code path used here
//! (dynamics, environment, metrics) reads it.

use std::sync::Arc;

use sim::state::Scene;

use crate::error::{PyEvalError, Result};

/// Microseconds per simulation step.
pub const STEP_MICROS: i64 = 100_000;

/// The values of one field.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// float32 values.
    F32(Vec<f32>),
    /// int32 values.
    I32(Vec<i32>),
    /// bool values.
    Bool(Vec<bool>),
}

impl Column {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Self::F32(v) => v.len(),
            Self::I32(v) => v.len(),
            Self::Bool(v) => v.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The numpy dtype name.
    pub fn dtype(&self) -> &'static str {
        match self {
            Self::F32(_) => "float32",
            Self::I32(_) => "int32",
            Self::Bool(_) => "bool",
        }
    }
}

/// One Waymax field: its dotted name (`log_trajectory.x`), shape (batch first) and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Waymax's dotted name.
    pub name: &'static str,
    /// Its shape, batch first.
    pub shape: Vec<usize>,
    /// Its values, C order.
    pub data: Column,
}

/// Every field of a batch, in the order of the module table.
#[derive(Debug, Clone, PartialEq)]
pub struct StateArrays {
    /// Scenes in the batch.
    pub batch: usize,
    /// The fields.
    pub fields: Vec<Field>,
}

impl StateArrays {
    /// The field named `name`.
    pub fn get(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }
}

fn to_i32(scene: &Scene, field: &str, v: i64) -> Result<i32> {
    i32::try_from(v).map_err(|_| PyEvalError::Array {
        scenario_id: scene.scenario_id.clone(),
        field: field.to_string(),
        reason: format!("{v} does not fit Waymax's int32"),
    })
}

/// The padded sizes (N, T, P, L) every scene of the batch shares, or an error naming the
/// first scene that differs from the first one.
fn batch_sizes(scenes: &[Arc<Scene>]) -> Result<(usize, usize, usize, usize)> {
    let first = scenes.first().ok_or_else(|| PyEvalError::Array {
        scenario_id: String::new(),
        field: "batch".into(),
        reason: "no scenes".into(),
    })?;
    let (n, t) = (first.num_objects(), first.num_steps());
    let p = first.roadgraph.len();
    let l = first.traffic_lights.num_lights;
    for s in scenes {
        let got = [
            ("objects", s.num_objects(), n),
            ("steps", s.num_steps(), t),
            ("roadgraph points", s.roadgraph.len(), p),
            ("traffic-light slots", s.traffic_lights.num_lights, l),
            ("traffic-light steps", s.traffic_lights.num_steps, t),
        ];
        for (what, have, want) in got {
            if have != want {
                return Err(PyEvalError::Array {
                    scenario_id: s.scenario_id.clone(),
                    field: what.to_string(),
                    reason: format!(
                        "{have}, but the batch's first scene `{}` has {want}; a Waymax batch needs one padded size",
                        first.scenario_id
                    ),
                });
            }
        }
    }
    Ok((n, t, p, l))
}

/// Builds the arrays of `scenes`, which must share N, T, P and L (the converter pads
/// every scene to the same sizes).
pub fn state_arrays(scenes: &[Arc<Scene>]) -> Result<StateArrays> {
    let (n, t, p, l) = batch_sizes(scenes)?;
    let b = scenes.len();
    let mut fields = Vec::new();
    let obj_steps = vec![b, n, t];
    let f32_field = |name, shape: &Vec<usize>, get: &dyn Fn(&Scene) -> &[f32]| Field {
        name,
        shape: shape.clone(),
        data: Column::F32(scenes.iter().flat_map(|s| get(s).iter().copied()).collect()),
    };
    let bool_field = |name, shape: &Vec<usize>, get: &dyn Fn(&Scene) -> &[bool]| Field {
        name,
        shape: shape.clone(),
        data: Column::Bool(scenes.iter().flat_map(|s| get(s).iter().copied()).collect()),
    };
    let i32_field = |name: &'static str,
                     shape: &Vec<usize>,
                     get: &dyn Fn(&Scene) -> Vec<i64>|
     -> Result<Field> {
        let mut v = Vec::with_capacity(shape.iter().product());
        for s in scenes {
            for x in get(s) {
                v.push(to_i32(s, name, x)?);
            }
        }
        Ok(Field {
            name,
            shape: shape.clone(),
            data: Column::I32(v),
        })
    };
    // Trajectory, in Waymax's `Trajectory` field order.
    fields.push(f32_field("log_trajectory.x", &obj_steps, &|s| &s.log.x));
    fields.push(f32_field("log_trajectory.y", &obj_steps, &|s| &s.log.y));
    fields.push(f32_field("log_trajectory.z", &obj_steps, &|s| &s.log.z));
    fields.push(f32_field("log_trajectory.vel_x", &obj_steps, &|s| {
        &s.log.vel_x
    }));
    fields.push(f32_field("log_trajectory.vel_y", &obj_steps, &|s| {
        &s.log.vel_y
    }));
    fields.push(f32_field("log_trajectory.yaw", &obj_steps, &|s| &s.log.yaw));
    fields.push(bool_field("log_trajectory.valid", &obj_steps, &|s| {
        &s.log.valid
    }));
    fields.push(i32_field(
        "log_trajectory.timestamp_micros",
        &obj_steps,
        &|s| {
            s.log
                .valid
                .iter()
                .enumerate()
                .map(|(i, &v)| if v { (i % t) as i64 * STEP_MICROS } else { -1 })
                .collect()
        },
    )?);
    fields.push(f32_field("log_trajectory.length", &obj_steps, &|s| {
        &s.log.length
    }));
    fields.push(f32_field("log_trajectory.width", &obj_steps, &|s| {
        &s.log.width
    }));
    fields.push(f32_field("log_trajectory.height", &obj_steps, &|s| {
        &s.log.height
    }));
    // Object metadata.
    let objs = vec![b, n];
    fields.push(i32_field("object_metadata.ids", &objs, &|s| {
        s.metadata.id.clone()
    })?);
    fields.push(i32_field("object_metadata.object_types", &objs, &|s| {
        s.metadata.object_type.iter().map(|&k| k as i64).collect()
    })?);
    fields.push(bool_field("object_metadata.is_sdc", &objs, &|s| {
        &s.metadata.is_sdc
    }));
    fields.push(bool_field("object_metadata.is_modeled", &objs, &|s| {
        &s.metadata.is_modeled
    }));
    fields.push(bool_field("object_metadata.is_valid", &objs, &|s| {
        &s.metadata.is_valid
    }));
    fields.push(bool_field(
        "object_metadata.objects_of_interest",
        &objs,
        &|s| &s.metadata.objects_of_interest,
    ));
    // Roadgraph points.
    let pts = vec![b, p];
    fields.push(f32_field("roadgraph_points.x", &pts, &|s| &s.roadgraph.x));
    fields.push(f32_field("roadgraph_points.y", &pts, &|s| &s.roadgraph.y));
    fields.push(f32_field("roadgraph_points.z", &pts, &|s| &s.roadgraph.z));
    fields.push(f32_field("roadgraph_points.dir_x", &pts, &|s| {
        &s.roadgraph.dir_x
    }));
    fields.push(f32_field("roadgraph_points.dir_y", &pts, &|s| {
        &s.roadgraph.dir_y
    }));
    fields.push(f32_field("roadgraph_points.dir_z", &pts, &|s| {
        &s.roadgraph.dir_z
    }));
    fields.push(i32_field("roadgraph_points.types", &pts, &|s| {
        s.roadgraph.kind.iter().map(|&k| k as i64).collect()
    })?);
    fields.push(i32_field("roadgraph_points.ids", &pts, &|s| {
        s.roadgraph.id.clone()
    })?);
    fields.push(bool_field("roadgraph_points.valid", &pts, &|s| {
        &s.roadgraph.valid
    }));
    // Traffic lights.
    let lights = vec![b, l, t];
    fields.push(f32_field("log_traffic_light.x", &lights, &|s| {
        &s.traffic_lights.stop_x
    }));
    fields.push(f32_field("log_traffic_light.y", &lights, &|s| {
        &s.traffic_lights.stop_y
    }));
    fields.push(f32_field("log_traffic_light.z", &lights, &|s| {
        &s.traffic_lights.stop_z
    }));
    fields.push(i32_field("log_traffic_light.state", &lights, &|s| {
        s.traffic_lights.state.iter().map(|&k| k as i64).collect()
    })?);
    fields.push(i32_field("log_traffic_light.lane_ids", &lights, &|s| {
        s.traffic_lights.lane_id.clone()
    })?);
    fields.push(bool_field("log_traffic_light.valid", &lights, &|s| {
        &s.traffic_lights.valid
    }));
    Ok(StateArrays { batch: b, fields })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::state::{ObjectMetadata, RoadgraphPoints, TrafficLights, Trajectory};

    /// Two objects over three steps; object 1 is padding. Three roadgraph points, one light slot.
    fn tiny_scene(id: &str, p: usize) -> Arc<Scene> {
        let mut log = Trajectory::filled_invalid(2, 3);
        for t in 0..3 {
            let i = log.idx(0, t);
            log.x[i] = t as f32;
            log.y[i] = 10.0;
            log.yaw[i] = 0.5;
            log.length[i] = 4.0;
            log.width[i] = 2.0;
            log.height[i] = 1.5;
            log.valid[i] = t != 1;
        }
        let meta = ObjectMetadata {
            id: vec![42, -1],
            object_type: vec![1, -1],
            is_sdc: vec![true, false],
            is_valid: vec![true, false],
            is_modeled: vec![true, false],
            objects_of_interest: vec![false, false],
            sdc_index: 0,
        };
        let mut rg = RoadgraphPoints {
            x: vec![0.0, 1.0],
            y: vec![0.0, 0.0],
            z: vec![0.0, 0.0],
            dir_x: vec![1.0, 0.0],
            dir_y: vec![0.0, 0.0],
            dir_z: vec![0.0, 0.0],
            kind: vec![15, 15],
            id: vec![7, 7],
            valid: vec![true, true],
        };
        rg.pad(p - 2);
        let mut tl = TrafficLights::empty(1, 3);
        tl.lane_id[0] = 99;
        tl.state[0] = 4;
        tl.valid[0] = true;
        Arc::new(Scene::new(id.to_string(), log, meta, rg, tl).unwrap())
    }

    #[test]
    fn shapes_dtypes_padding_and_order() {
        let a = state_arrays(&[tiny_scene("a", 3), tiny_scene("b", 3)]).unwrap();
        assert_eq!(a.batch, 2);
        assert_eq!(a.fields.len(), 32);
        let x = a.get("log_trajectory.x").unwrap();
        assert_eq!(
            (x.shape.clone(), x.data.dtype()),
            (vec![2, 2, 3], "float32")
        );
        // Row-major [b][n][t]: scene b's object 0 at step 2 is element 1*6 + 0*3 + 2.
        let Column::F32(xs) = &x.data else { panic!() };
        assert_eq!((xs[8], xs[3]), (2.0, -1.0));
        let ts = a.get("log_trajectory.timestamp_micros").unwrap();
        assert_eq!(ts.data, Column::I32([0, -1, 200_000, -1, -1, -1].repeat(2)));
        let ids = a.get("object_metadata.ids").unwrap();
        assert_eq!(
            (ids.shape.clone(), &ids.data),
            (vec![2, 2], &Column::I32(vec![42, -1, 42, -1]))
        );
        let types = a.get("roadgraph_points.types").unwrap();
        assert_eq!(types.data, Column::I32(vec![15, 15, -1, 15, 15, -1]));
        let valid = a.get("roadgraph_points.valid").unwrap();
        assert_eq!(valid.data.dtype(), "bool");
        let lanes = a.get("log_traffic_light.lane_ids").unwrap();
        assert_eq!(lanes.shape, vec![2, 1, 3]);
        assert_eq!(lanes.data, Column::I32(vec![99, -1, -1, 99, -1, -1]));
        for f in &a.fields {
            assert_eq!(
                f.data.len(),
                f.shape.iter().product::<usize>(),
                "{}",
                f.name
            );
        }
    }

    #[test]
    fn mismatched_padding_names_the_scene() {
        let err = state_arrays(&[tiny_scene("a", 3), tiny_scene("b", 4)]).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("scenario b") && msg.contains("roadgraph points"),
            "{msg}"
        );
    }

    #[test]
    fn ids_beyond_int32_are_an_error() {
        let s = tiny_scene("big", 3);
        let mut scene = (*s).clone();
        scene.roadgraph.id[0] = 1 << 40;
        let err = state_arrays(&[Arc::new(scene)]).unwrap_err().to_string();
        assert!(
            err.contains("roadgraph_points.ids") && err.contains("int32"),
            "{err}"
        );
    }
}
