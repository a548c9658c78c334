//! The simulator's datatypes, after Waymax's `datatypes`: object trajectories
//! `[N objects, T steps]`, object metadata, roadgraph points and traffic lights, the
//! static [`Scene`] they form and the [`SimState`] a rollout advances.
//!
//! Every float is `f32` as in Waymax (jax x64 off); invalid steps hold −1.

use std::sync::{Arc, OnceLock};

use crate::error::{Result, SimError};
use crate::geometry::Box2;
use crate::spatial::NearestEdgeIndex;

/// Waymax map element id of `ROAD_EDGE_BOUNDARY`.
pub const ROAD_EDGE_BOUNDARY: i32 = 15;
/// Waymax map element id of `ROAD_EDGE_MEDIAN`.
pub const ROAD_EDGE_MEDIAN: i32 = 16;

/// Object trajectories, row-major `[object * num_steps + step]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Number of objects N (padding included).
    pub num_objects: usize,
    /// Number of steps T per object.
    pub num_steps: usize,
    /// Box centre x, metres, in the scenario's global frame.
    pub x: Vec<f32>,
    /// Box centre y, metres, in the scenario's global frame.
    pub y: Vec<f32>,
    /// Box centre z, metres.
    pub z: Vec<f32>,
    /// Box heading, wrapped to [−π, π) with Waymax's float32 formula.
    pub yaw: Vec<f32>,
    /// Velocity x component, m/s.
    pub vel_x: Vec<f32>,
    /// Velocity y component, m/s.
    pub vel_y: Vec<f32>,
    /// Box length along the heading, metres: per object, the mean over its valid steps,
    /// repeated at every step.
    pub length: Vec<f32>,
    /// Box width across the heading, metres (per-object mean, as `length`).
    pub width: Vec<f32>,
    /// Box height, metres (per-object mean, as `length`).
    pub height: Vec<f32>,
    /// Whether the object is observed at the step; its pose and velocity are −1 where not.
    pub valid: Vec<bool>,
}

/// The pose and velocity of one object at one step: what the dynamics model reads and writes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicState {
    /// Box centre x, metres.
    pub x: f32,
    /// Box centre y, metres.
    pub y: f32,
    /// Box heading, radians.
    pub yaw: f32,
    /// Velocity x component, m/s.
    pub vel_x: f32,
    /// Velocity y component, m/s.
    pub vel_y: f32,
    /// Whether the object exists at this step.
    pub valid: bool,
}

impl KinematicState {
    /// Speed ‖(vel_x, vel_y)‖ in float32, as Waymax's compiled code computes it
    /// (`sqrt(fma(vx, vx, vy·vy))`; this order matches the golden inverse actions bit for bit).
    #[inline]
    pub fn speed(&self) -> f32 {
        self.vel_x
            .mul_add(self.vel_x, self.vel_y * self.vel_y)
            .sqrt()
    }
}

impl Trajectory {
    /// A trajectory with every float −1 and every step invalid (Waymax's `fill_invalid_trajectory`).
    pub fn filled_invalid(num_objects: usize, num_steps: usize) -> Self {
        let n = num_objects * num_steps;
        Self {
            num_objects,
            num_steps,
            x: vec![-1.0; n],
            y: vec![-1.0; n],
            z: vec![-1.0; n],
            yaw: vec![-1.0; n],
            vel_x: vec![-1.0; n],
            vel_y: vec![-1.0; n],
            length: vec![-1.0; n],
            width: vec![-1.0; n],
            height: vec![-1.0; n],
            valid: vec![false; n],
        }
    }

    /// Flat index of (object, step).
    #[inline]
    pub fn idx(&self, object: usize, step: usize) -> usize {
        object * self.num_steps + step
    }

    /// Checks that every array has `num_objects * num_steps` entries.
    pub fn validate(&self) -> Result<()> {
        let n = self.num_objects * self.num_steps;
        let fields: [(&str, usize); 10] = [
            ("x", self.x.len()),
            ("y", self.y.len()),
            ("z", self.z.len()),
            ("yaw", self.yaw.len()),
            ("vel_x", self.vel_x.len()),
            ("vel_y", self.vel_y.len()),
            ("length", self.length.len()),
            ("width", self.width.len()),
            ("height", self.height.len()),
            ("valid", self.valid.len()),
        ];
        for (name, len) in fields {
            if len != n {
                return Err(SimError::Shape {
                    what: format!("trajectory.{name}"),
                    expected: n,
                    got: len,
                });
            }
        }
        Ok(())
    }

    /// Kinematic state of `object` at `step`.
    #[inline]
    pub fn kinematic(&self, object: usize, step: usize) -> KinematicState {
        let i = self.idx(object, step);
        KinematicState {
            x: self.x[i],
            y: self.y[i],
            yaw: self.yaw[i],
            vel_x: self.vel_x[i],
            vel_y: self.vel_y[i],
            valid: self.valid[i],
        }
    }

    /// Writes the pose, velocity and validity of `object` at `step`.
    #[inline]
    pub fn set_kinematic(&mut self, object: usize, step: usize, s: &KinematicState) {
        let i = self.idx(object, step);
        self.x[i] = s.x;
        self.y[i] = s.y;
        self.yaw[i] = s.yaw;
        self.vel_x[i] = s.vel_x;
        self.vel_y[i] = s.vel_y;
        self.valid[i] = s.valid;
    }

    /// The 2-D box of `object` at `step`.
    #[inline]
    pub fn box_at(&self, object: usize, step: usize) -> Box2 {
        let i = self.idx(object, step);
        Box2 {
            x: self.x[i],
            y: self.y[i],
            yaw: self.yaw[i],
            length: self.length[i],
            width: self.width[i],
        }
    }

    /// Copies every field of `object` at `step` from `src` (same shape).
    #[inline]
    pub fn copy_entry_from(&mut self, src: &Trajectory, object: usize, step: usize) {
        let i = self.idx(object, step);
        let j = src.idx(object, step);
        self.x[i] = src.x[j];
        self.y[i] = src.y[j];
        self.z[i] = src.z[j];
        self.yaw[i] = src.yaw[j];
        self.vel_x[i] = src.vel_x[j];
        self.vel_y[i] = src.vel_y[j];
        self.length[i] = src.length[j];
        self.width[i] = src.width[j];
        self.height[i] = src.height[j];
        self.valid[i] = src.valid[j];
    }
}

/// Per-object metadata `[N]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectMetadata {
    /// Track id, −1 for padding.
    pub id: Vec<i64>,
    /// WOMD object type: 1 vehicle, 2 pedestrian, 3 cyclist, 4 other, 0 unset, −1 padding.
    pub object_type: Vec<i32>,
    /// Whether the object is the self-driving car.
    pub is_sdc: Vec<bool>,
    /// A real track (not padding).
    pub is_valid: Vec<bool>,
    /// A required prediction (`tracks_to_predict`).
    pub is_modeled: Vec<bool>,
    /// Listed in the scenario's `objects_of_interest`.
    pub objects_of_interest: Vec<bool>,
    /// Index of the self-driving car.
    pub sdc_index: usize,
}

/// Roadgraph points `[P]` in `RoadgraphPoints` field order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RoadgraphPoints {
    /// Point x, metres.
    pub x: Vec<f32>,
    /// Point y, metres.
    pub y: Vec<f32>,
    /// Point z, metres.
    pub z: Vec<f32>,
    /// x of the unit vector to the next point of the same polyline (0 at a polyline's last point).
    pub dir_x: Vec<f32>,
    /// y of the unit vector to the next point (0 at a polyline's last point).
    pub dir_y: Vec<f32>,
    /// z of the unit vector to the next point (0 at a polyline's last point).
    pub dir_z: Vec<f32>,
    /// Waymax `MapElementIds` (−1 for padding; 20 for WOMD driveways).
    pub kind: Vec<i32>,
    /// Map feature id, −1 for padding.
    pub id: Vec<i64>,
    /// A real point (not padding).
    pub valid: Vec<bool>,
}

impl RoadgraphPoints {
    /// Number of points, padding included.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no points at all.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Whether point `i` is a valid road edge (boundary or median): an offroad candidate.
    #[inline]
    pub fn is_valid_road_edge(&self, i: usize) -> bool {
        self.valid[i] && (self.kind[i] == ROAD_EDGE_BOUNDARY || self.kind[i] == ROAD_EDGE_MEDIAN)
    }

    /// Appends `n` padding points (xyz = dir = −1, type −1, id −1, invalid).
    pub fn pad(&mut self, n: usize) {
        for v in [
            &mut self.x,
            &mut self.y,
            &mut self.z,
            &mut self.dir_x,
            &mut self.dir_y,
            &mut self.dir_z,
        ] {
            v.resize(v.len() + n, -1.0);
        }
        let len = self.kind.len() + n;
        self.kind.resize(len, -1);
        self.id.resize(self.id.len() + n, -1);
        self.valid.resize(self.valid.len() + n, false);
    }

    /// Checks that every array has the same length.
    pub fn validate(&self) -> Result<()> {
        let n = self.x.len();
        let lens = [
            ("y", self.y.len()),
            ("z", self.z.len()),
            ("dir_x", self.dir_x.len()),
            ("dir_y", self.dir_y.len()),
            ("dir_z", self.dir_z.len()),
            ("type", self.kind.len()),
            ("id", self.id.len()),
            ("valid", self.valid.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(SimError::Shape {
                    what: format!("roadgraph.{name}"),
                    expected: n,
                    got: len,
                });
            }
        }
        Ok(())
    }
}

/// Traffic lights `[L, T]`, row-major `[light * num_steps + step]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrafficLights {
    /// Number of light slots L.
    pub num_lights: usize,
    /// Number of steps T per slot.
    pub num_steps: usize,
    /// Controlled lane id, −1 in unused slots.
    pub lane_id: Vec<i64>,
    /// `TrafficLightStates` int (0 unknown … 8 flashing caution), −1 in unused slots.
    pub state: Vec<i32>,
    /// Stop point x, metres.
    pub stop_x: Vec<f32>,
    /// Stop point y, metres.
    pub stop_y: Vec<f32>,
    /// Stop point z, metres.
    pub stop_z: Vec<f32>,
    /// Whether the slot holds a signal at the step.
    pub valid: Vec<bool>,
}

impl TrafficLights {
    /// `num_lights` unused slots over `num_steps` steps.
    pub fn empty(num_lights: usize, num_steps: usize) -> Self {
        let n = num_lights * num_steps;
        Self {
            num_lights,
            num_steps,
            lane_id: vec![-1; n],
            state: vec![-1; n],
            stop_x: vec![-1.0; n],
            stop_y: vec![-1.0; n],
            stop_z: vec![-1.0; n],
            valid: vec![false; n],
        }
    }

    /// Flat index of (light, step).
    #[inline]
    pub fn idx(&self, light: usize, step: usize) -> usize {
        light * self.num_steps + step
    }
}

/// The static part of a scenario: log, metadata, map, lights and the road-edge index.
/// Shared (behind an `Arc`) by every episode simulated on it.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scenario's id.
    pub scenario_id: String,
    /// Logged trajectory `[N, T]`: the expert replay and the source of uncontrolled objects.
    pub log: Trajectory,
    /// Object metadata `[N]`.
    pub metadata: ObjectMetadata,
    /// Roadgraph points `[P]`, padding included.
    pub roadgraph: RoadgraphPoints,
    /// Traffic lights `[L, T]` (no metric reads them).
    pub traffic_lights: TrafficLights,
    /// Nearest-road-edge index over `roadgraph` (exactly the brute-force argmin).
    pub road_edges: NearestEdgeIndex,
    /// [`Scene::overlapping_at_start`], computed on first use (IDM asks every step).
    overlapping_at_start: OnceLock<Vec<bool>>,
}

impl Scene {
    /// Validates shapes and builds the road-edge index.
    pub fn new(
        scenario_id: String,
        log: Trajectory,
        metadata: ObjectMetadata,
        roadgraph: RoadgraphPoints,
        traffic_lights: TrafficLights,
    ) -> Result<Self> {
        log.validate()?;
        roadgraph.validate()?;
        let n = log.num_objects;
        for (name, len) in [
            ("metadata.id", metadata.id.len()),
            ("metadata.object_type", metadata.object_type.len()),
            ("metadata.is_sdc", metadata.is_sdc.len()),
            ("metadata.is_valid", metadata.is_valid.len()),
            ("metadata.is_modeled", metadata.is_modeled.len()),
            (
                "metadata.objects_of_interest",
                metadata.objects_of_interest.len(),
            ),
        ] {
            if len != n {
                return Err(SimError::Shape {
                    what: name.to_string(),
                    expected: n,
                    got: len,
                });
            }
        }
        if metadata.sdc_index >= n {
            return Err(SimError::Scenario {
                scenario_id,
                reason: format!("sdc index {} out of {} objects", metadata.sdc_index, n),
            });
        }
        let road_edges = NearestEdgeIndex::build(&roadgraph);
        Ok(Self {
            scenario_id,
            log,
            metadata,
            roadgraph,
            traffic_lights,
            road_edges,
            overlapping_at_start: OnceLock::new(),
        })
    }

    /// Per object: whether its logged box at step 0 overlaps another object's (`[N]`).
    pub fn overlapping_at_start(&self) -> &[bool] {
        self.overlapping_at_start
            .get_or_init(|| crate::agents::idm::overlapping_at_start(&self.log))
    }

    /// Number of objects N, padding included.
    pub fn num_objects(&self) -> usize {
        self.log.num_objects
    }

    /// Number of steps T in the log.
    pub fn num_steps(&self) -> usize {
        self.log.num_steps
    }

    /// Index of the self-driving car in `[N]`.
    pub fn sdc_index(&self) -> usize {
        self.metadata.sdc_index
    }
}

/// A simulation in progress: the scene, the simulated trajectory and the current step.
#[derive(Debug, Clone)]
pub struct SimState {
    /// The static scene being simulated.
    pub scene: Arc<Scene>,
    /// Simulated trajectory `[N, T]`; steps after `timestep` are −1/invalid.
    pub sim: Trajectory,
    /// Current step index.
    pub timestep: usize,
}

impl SimState {
    /// A state whose simulated trajectory is the log itself, at `timestep`
    /// (what Waymax's `run_metrics` on the log sees).
    pub fn on_log(scene: Arc<Scene>, timestep: usize) -> Self {
        let sim = scene.log.clone();
        Self {
            scene,
            sim,
            timestep,
        }
    }

    /// The log trajectory.
    pub fn log(&self) -> &Trajectory {
        &self.scene.log
    }

    /// The SDC's current kinematic state.
    pub fn sdc(&self) -> KinematicState {
        self.sim.kinematic(self.scene.sdc_index(), self.timestep)
    }

    /// Whether the episode has reached the last logged step.
    pub fn is_done(&self) -> bool {
        self.timestep + 1 >= self.sim.num_steps
    }
}
