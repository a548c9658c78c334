//! Hand-built scenarios for tests and benchmarks: a small builder over [`womd::Scenario`]
//! and a seeded multi-lane road scene. Not used by the pipeline itself.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use womd::{
    FeatureKind, Lane, MapFeature, ObjectType, Objects, Payload, Scenario, SignalState, Signals,
};

/// A logged object state (x, y, yaw, vel_x, vel_y).
pub type Pose = (f64, f64, f32, f32, f32);
/// A signal's state and stop point at one step (`None` = not reported).
pub type SignalStep = Option<(SignalState, [f64; 2])>;

/// Builds a [`Scenario`] object by object, lane by lane.
#[derive(Debug, Clone)]
pub struct SceneBuilder {
    id: String,
    num_steps: usize,
    payload: Payload,
    objects: Vec<(ObjectType, f32, f32, Vec<Option<Pose>>)>,
    sdc: usize,
    lanes: Vec<(i64, Vec<[f64; 2]>, Vec<i64>)>,
    signals: Vec<(i64, Vec<SignalStep>)>,
}

impl SceneBuilder {
    /// An empty scene of `num_steps` steps (Scenario payload, so lanes carry connectivity).
    pub fn new(id: &str, num_steps: usize) -> Self {
        Self {
            id: id.to_string(),
            num_steps,
            payload: Payload::Scenario,
            objects: Vec::new(),
            sdc: 0,
            lanes: Vec::new(),
            signals: Vec::new(),
        }
    }
    /// Marks the scene as decoded from a tf.Example (no lane connectivity).
    pub fn tf_example(mut self) -> Self {
        self.payload = Payload::TfExample;
        self
    }
    /// Adds an object with a constant box and per-step states (`None` = invalid); returns its row.
    pub fn object(
        &mut self,
        ty: ObjectType,
        length: f32,
        width: f32,
        states: Vec<Option<Pose>>,
    ) -> usize {
        assert_eq!(states.len(), self.num_steps, "one state per step");
        self.objects.push((ty, length, width, states));
        self.objects.len() - 1
    }
    /// Adds an object valid at every step with the same state.
    pub fn static_object(&mut self, ty: ObjectType, length: f32, width: f32, pose: Pose) -> usize {
        let n = self.num_steps;
        self.object(ty, length, width, vec![Some(pose); n])
    }
    /// Chooses the self-driving car.
    pub fn sdc(&mut self, row: usize) -> &mut Self {
        self.sdc = row;
        self
    }
    /// Adds a lane centreline with its exit lanes.
    pub fn lane(&mut self, id: i64, points: Vec<[f64; 2]>, exits: Vec<i64>) -> &mut Self {
        self.lanes.push((id, points, exits));
        self
    }
    /// Adds a signal controlling `lane_id`, one entry per step (`None` = not reported).
    pub fn signal(
        &mut self,
        lane_id: i64,
        states: Vec<Option<(SignalState, [f64; 2])>>,
    ) -> &mut Self {
        assert_eq!(states.len(), self.num_steps, "one state per step");
        self.signals.push((lane_id, states));
        self
    }
    /// The scenario.
    pub fn build(&self) -> Scenario {
        let (a, t) = (self.objects.len(), self.num_steps);
        let mut o = Objects {
            num_objects: a,
            num_steps: t,
            id: (0..a as i64).map(|i| 100 + i).collect(),
            object_type: self.objects.iter().map(|x| x.0).collect(),
            ..Default::default()
        };
        for (_, length, width, states) in &self.objects {
            for s in states {
                let (x, y, yaw, vx, vy) = s.unwrap_or((-1.0, -1.0, -1.0, -1.0, -1.0));
                o.x.push(x);
                o.y.push(y);
                o.z.push(0.0);
                o.yaw.push(yaw);
                o.vel_x.push(vx);
                o.vel_y.push(vy);
                let ok = s.is_some();
                o.length.push(if ok { *length } else { -1.0 });
                o.width.push(if ok { *width } else { -1.0 });
                o.height.push(if ok { 1.5 } else { -1.0 });
                o.valid.push(ok);
            }
        }
        let connectivity = self.payload == Payload::Scenario;
        let map_features = self
            .lanes
            .iter()
            .map(|(id, pts, exits)| MapFeature {
                id: *id,
                kind: FeatureKind::Lane(Lane {
                    lane_type: 2,
                    speed_limit_mph: connectivity.then_some(25.0),
                    interpolating: false,
                    entry_lanes: connectivity.then(Vec::new),
                    exit_lanes: connectivity.then(|| exits.clone()),
                    left_neighbors: Vec::new(),
                    right_neighbors: Vec::new(),
                    left_boundaries: Vec::new(),
                    right_boundaries: Vec::new(),
                }),
                points: pts.iter().map(|p| [p[0], p[1], 0.0]).collect(),
            })
            .collect();
        let mut signals = Signals {
            num_steps: t,
            ..Default::default()
        };
        for (lane_id, states) in &self.signals {
            signals.lane_ids.push(*lane_id);
            for s in states {
                let (state, p) = s.unwrap_or((SignalState::Unknown, [0.0, 0.0]));
                signals.state.push(state);
                signals.stop_point.push([p[0], p[1], 0.0]);
                signals.valid.push(s.is_some());
            }
        }
        Scenario {
            id: self.id.clone(),
            payload: self.payload,
            timestamps_seconds: (0..t).map(|k| k as f64 * 0.1).collect(),
            current_time_index: 10.min(t.saturating_sub(1)),
            sdc_index: self.sdc,
            objects: o,
            tracks_to_predict: Vec::new(),
            objects_of_interest: Vec::new(),
            map_features,
            roadgraph_samples: None,
            signals,
        }
    }
}

/// A seeded 91-step scene: a curved multi-lane road with `num_lanes` parallel lanes chained
/// into successors, the SDC accelerating and braking along lane 0, `num_agents` other
/// objects, a signal ahead cycling green → red, and an SDC gap of `gap` steps (0 = none).
pub fn road_scene(
    id: &str,
    seed: u64,
    num_agents: usize,
    num_lanes: usize,
    gap: usize,
) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t_len = 91;
    let mut b = SceneBuilder::new(id, t_len);
    let (x0, y0) = (
        rng.gen_range(-2000.0..2000.0),
        rng.gen_range(-2000.0..2000.0),
    );
    // SDC: speed profile with a braking phase; heading along +x with a gentle curve.
    let mut states = Vec::with_capacity(t_len);
    let (mut x, mut y, mut yaw, mut v) = (x0, y0, 0.0f64, rng.gen_range(5.0..12.0));
    let kappa = rng.gen_range(-0.004..0.004);
    for t in 0..t_len {
        let a = if (40..55).contains(&t) { -3.0 } else { 0.8 };
        states.push(Some((
            x,
            y,
            yaw as f32,
            (v * yaw.cos()) as f32,
            (v * yaw.sin()) as f32,
        )));
        x += v * yaw.cos() * 0.1;
        y += v * yaw.sin() * 0.1;
        yaw += kappa * v * 0.1;
        v = (v + a * 0.1).max(0.0);
    }
    if gap > 0 {
        for s in states.iter_mut().skip(30).take(gap) {
            *s = None;
        }
    }
    let sdc = b.object(ObjectType::Vehicle, 4.8, 2.0, states);
    b.sdc(sdc);
    for k in 0..num_agents {
        let ty = match k % 5 {
            0 => ObjectType::Pedestrian,
            1 => ObjectType::Cyclist,
            _ => ObjectType::Vehicle,
        };
        let (ax, ay) = (
            x0 + rng.gen_range(-60.0..160.0),
            y0 + rng.gen_range(-30.0..30.0),
        );
        let (ayaw, av) = (rng.gen_range(-3.1f32..3.1), rng.gen_range(0.0f32..10.0));
        let appear = rng.gen_range(0..30);
        let states = (0..t_len)
            .map(|t| {
                (t >= appear).then(|| {
                    let d = av as f64 * 0.1 * t as f64;
                    (
                        ax + d * (ayaw as f64).cos(),
                        ay + d * (ayaw as f64).sin(),
                        ayaw,
                        av * ayaw.cos(),
                        av * ayaw.sin(),
                    )
                })
            })
            .collect();
        let (l, w) = if ty == ObjectType::Vehicle {
            (4.5, 1.9)
        } else {
            (0.8, 0.8)
        };
        b.object(ty, l, w, states);
    }
    // Lanes: chains of 30 m segments at 0.5 m spacing, offset 3.7 m laterally.
    for lane in 0..num_lanes {
        let off = y0 + 3.7 * lane as f64;
        for seg in 0..12i64 {
            let id = 1000 * lane as i64 + seg;
            let xs = x0 - 60.0 + 30.0 * seg as f64;
            let pts = (0..=60).map(|k| [xs + 0.5 * k as f64, off]).collect();
            b.lane(id, pts, if seg < 11 { vec![id + 1] } else { vec![] });
        }
    }
    let stop = [x0 + 90.0, y0];
    let lane_id = 5; // segment 5 of lane 0 starts at x0 + 90
    b.signal(
        lane_id,
        (0..t_len)
            .map(|t| {
                Some((
                    if t < 50 {
                        SignalState::Go
                    } else {
                        SignalState::Stop
                    },
                    stop,
                ))
            })
            .collect(),
    );
    b.build()
}

/// `rel` under the shared data directory (`$WOMD_SHARED`, else `../shared` beside the
/// workspace), or `None` after printing a `SKIPPED` line when it is absent. Tests of every
/// crate locate the real WOMD records and golden files through this one function.
pub fn shared_file(rel: &str) -> Option<std::path::PathBuf> {
    let root = std::env::var_os("WOMD_SHARED")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared")
        });
    let path = root.join(rel);
    if path.exists() {
        Some(path)
    } else {
        println!("SKIPPED: {rel} not found at {}", path.display());
        None
    }
}

/// Every scenario of a file (panics on a read error: for tests).
pub fn read_all(path: &std::path::Path) -> Vec<Scenario> {
    womd::read_scenarios(&[path.to_path_buf()], womd::ReadOptions::default())
        .map(|r| r.unwrap_or_else(|e| panic!("{}: {e}", path.display())).1)
        .collect()
}

/// The single scenario of a one-record file (panics otherwise: for tests).
pub fn read_one(path: &std::path::Path) -> Scenario {
    let mut all = read_all(path);
    assert_eq!(all.len(), 1, "{}", path.display());
    all.remove(0)
}
