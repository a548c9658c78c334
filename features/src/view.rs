//! A read-only view of "the world at step t": what the extractor needs of every object.
//!
//! The same extractor runs on logged scenarios (training, via [`LogView`]) and on
//! simulator states (closed-loop evaluation, via [`crate::sim_view::SimView`]); only
//! the view differs.

use womd::{ObjectType, Scenario};

/// One object's state at one step, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// Box centre x (m).
    pub x: f64,
    /// Box centre y (m).
    pub y: f64,
    /// Box heading (rad).
    pub yaw: f64,
    /// Velocity x (m/s).
    pub vel_x: f64,
    /// Velocity y (m/s).
    pub vel_y: f64,
    /// Box length (m): the per-object mean over valid steps (Waymax's convention).
    pub length: f64,
    /// Box width (m), likewise.
    pub width: f64,
}

impl ObjectState {
    /// Speed ‖(vel_x, vel_y)‖.
    pub fn speed(&self) -> f64 {
        self.vel_x.hypot(self.vel_y)
    }
}

/// Per-object states over time, read at a chosen step.
pub trait WorldView {
    /// Number of objects (rows).
    fn num_objects(&self) -> usize;
    /// Number of steps the view covers.
    fn num_steps(&self) -> usize;
    /// Row of the self-driving car.
    fn sdc_index(&self) -> usize;
    /// The object's type.
    fn object_type(&self, object: usize) -> ObjectType;
    /// The object's state at `step`, `None` where it is not valid (or `step` is past the end).
    fn state(&self, object: usize, step: usize) -> Option<ObjectState>;
}

/// The logged trajectories of a [`Scenario`] in the simulator's float32 convention, with
/// box sizes averaged over valid steps.
#[derive(Debug, Clone)]
pub struct LogView<'a> {
    scenario: &'a Scenario,
    mean_length: Vec<f64>,
    mean_width: Vec<f64>,
}

impl<'a> LogView<'a> {
    /// Precomputes per-object mean sizes. The caller has checked the scenario with
    /// [`crate::SceneContext::new`], which validates array lengths.
    pub fn new(scenario: &'a Scenario) -> Self {
        let o = &scenario.objects;
        let mean_length = (0..o.num_objects)
            .map(|i| o.mean_over_valid(&o.length, i) as f64)
            .collect();
        let mean_width = (0..o.num_objects)
            .map(|i| o.mean_over_valid(&o.width, i) as f64)
            .collect();
        Self {
            scenario,
            mean_length,
            mean_width,
        }
    }
    /// The scenario viewed.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }
}

impl WorldView for LogView<'_> {
    fn num_objects(&self) -> usize {
        self.scenario.objects.num_objects
    }
    fn num_steps(&self) -> usize {
        self.scenario.objects.num_steps
    }
    fn sdc_index(&self) -> usize {
        self.scenario.sdc_index
    }
    fn object_type(&self, object: usize) -> ObjectType {
        self.scenario.objects.object_type[object]
    }
    fn state(&self, object: usize, step: usize) -> Option<ObjectState> {
        let o = &self.scenario.objects;
        if object >= o.num_objects || step >= o.num_steps {
            return None;
        }
        let i = o.idx(object, step);
        if !o.valid[i] {
            return None;
        }
        // Positions pass through f32 and yaw through the simulator's float32 wrap — the
        // simulator's own conversion — so a simulator state replaying the log featurizes
        // bit-identically to the log itself.
        Some(ObjectState {
            x: o.x[i] as f32 as f64,
            y: o.y[i] as f32 as f64,
            yaw: sim::geometry::wrap_yaw(o.yaw[i]) as f64,
            vel_x: o.vel_x[i] as f64,
            vel_y: o.vel_y[i] as f64,
            length: self.mean_length[object],
            width: self.mean_width[object],
        })
    }
}
