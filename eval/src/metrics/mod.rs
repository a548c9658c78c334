//! The two metric protocols, computed on one finished episode.
//!
//! - [`waymax`]: collision and off-road from Waymax's own per-step overlap and offroad
//!   metrics of the SDC; the rest are this project's definitions (method §9).
//! - [`study`]: the study's reference-code definitions, quirks included
//!   (`study-protocol.md`).
//!
//! Both return the nine metrics of the published table per episode ([`MetricValues`]),
//! episode flags as 0 or 1, plus per-step flags for the rollout logs and whether the SDC
//! is at fault for its first collision ([`attribution`]). Steps 11..=90 are scored; step
//! 10 is the reset step copied from the log.

pub mod attribution;
pub mod kinematics;
pub mod study;
pub mod waymax;

use serde::{Deserialize, Serialize};
use sim::state::{Scene, Trajectory};

use crate::map::MapInfo;

/// Which metric protocol a record or a table row follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Protocol {
    /// Waymax's collision/off-road plus the project's definitions, means over all episodes.
    Waymax,
    /// The study's reference-code definitions, conditional means over successful episodes.
    Study,
}

impl Protocol {
    /// Both protocols, in table order.
    pub const ALL: [Protocol; 2] = [Protocol::Waymax, Protocol::Study];

    /// The name written in CSV files (`waymax`, `study`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Waymax => "waymax",
            Self::Study => "study",
        }
    }

    /// Parses [`Protocol::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == s)
    }

    /// Whether the non-rate metrics are averaged over successful episodes only.
    pub fn success_conditional(self) -> bool {
        self == Self::Study
    }
}

/// The nine metrics of the published table, in its column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// The SDC collides with another object at a scored step (episode flag; % in tables).
    CollisionRate,
    /// The SDC leaves the road at a scored step (episode flag; % in tables).
    OffroadRate,
    /// Neither collision nor off-road, and no failure (episode flag; % in tables).
    SuccessRate,
    /// How far the SDC got from its t = 10 position (m): along its logged path under `waymax`,
    /// in a straight line under `study`.
    Progression,
    /// Distance from the SDC's final position to its last logged position (m).
    DistToGoal,
    /// Mean distance from the SDC to its logged path over the scored steps (m).
    RouteAdherence,
    /// Largest |jerk| of the SDC's speed over the scored steps (m/s³).
    MaxJerk,
    /// Largest lateral acceleration over the scored steps (m/s²).
    MaxLatAccel,
    /// The SDC runs a red light (episode flag; % in tables).
    RedLightViolation,
}

impl Metric {
    /// All nine, in the published column order.
    pub const ALL: [Metric; 9] = [
        Metric::CollisionRate,
        Metric::OffroadRate,
        Metric::SuccessRate,
        Metric::Progression,
        Metric::DistToGoal,
        Metric::RouteAdherence,
        Metric::MaxJerk,
        Metric::MaxLatAccel,
        Metric::RedLightViolation,
    ];

    /// Position in [`Metric::ALL`] and in [`MetricValues`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The column name of `paper-results.csv`.
    pub fn column(self) -> &'static str {
        match self {
            Self::CollisionRate => "collision_rate_pct",
            Self::OffroadRate => "offroad_rate_pct",
            Self::SuccessRate => "success_rate_pct",
            Self::Progression => "progression_m",
            Self::DistToGoal => "dist_to_goal_m",
            Self::RouteAdherence => "route_adherence_m",
            Self::MaxJerk => "max_jerk_mps3",
            Self::MaxLatAccel => "max_lat_accel_mps2",
            Self::RedLightViolation => "red_light_violation_pct",
        }
    }

    /// The column name of the per-episode CSV (flags are per episode, not rates).
    pub fn episode_column(self) -> &'static str {
        match self {
            Self::CollisionRate => "collision",
            Self::OffroadRate => "offroad",
            Self::SuccessRate => "success",
            Self::Progression => "progression_m",
            Self::DistToGoal => "dist_to_goal_m",
            Self::RouteAdherence => "route_adherence_m",
            Self::MaxJerk => "max_jerk_mps3",
            Self::MaxLatAccel => "max_lat_accel_mps2",
            Self::RedLightViolation => "red_light_violation",
        }
    }

    /// A short human label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Self::CollisionRate => "Collision (%)",
            Self::OffroadRate => "Off-road (%)",
            Self::SuccessRate => "Success (%)",
            Self::Progression => "Progression (m)",
            Self::DistToGoal => "Dist. to goal (m)",
            Self::RouteAdherence => "Route adherence (m)",
            Self::MaxJerk => "Max jerk (m/s³)",
            Self::MaxLatAccel => "Max lat. accel (m/s²)",
            Self::RedLightViolation => "Red light (%)",
        }
    }

    /// An episode flag aggregated as a percentage (rather than a mean of a value).
    pub fn is_rate(self) -> bool {
        matches!(
            self,
            Self::CollisionRate | Self::OffroadRate | Self::SuccessRate | Self::RedLightViolation
        )
    }

    /// Whether larger is better (success, progression); everything else is a cost.
    pub fn higher_is_better(self) -> bool {
        matches!(self, Self::SuccessRate | Self::Progression)
    }

    /// Whether the study protocol averages this metric over successful episodes only.
    pub fn conditional_in_study(self) -> bool {
        !self.is_rate()
    }

    /// Parses [`Metric::column`].
    pub fn from_column(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.column() == s)
    }
}

/// One episode's nine metric values, indexed by [`Metric::index`]: flags are 0 or 1,
/// `None` where the metric is undefined for the episode (e.g. no valid log position).
pub type MetricValues = [Option<f64>; 9];

/// A finished (or partly simulated) episode as the metrics read it.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeView<'a> {
    /// The scene the episode ran on: objects, roadgraph, signals and the log.
    pub scene: &'a Scene,
    /// The simulated trajectory `[N, T]`, steps 0..=10 copied from the log.
    pub sim: &'a Trajectory,
    /// The scenario's map as the metrics read it.
    pub map: &'a MapInfo,
}

impl EpisodeView<'_> {
    /// The reset step (10): the last step copied from the log.
    pub fn reset_step(&self) -> usize {
        sim::env::INIT_STEPS.saturating_sub(1)
    }

    /// The scored steps, 11..=90.
    pub fn scored_steps(&self) -> std::ops::Range<usize> {
        sim::env::INIT_STEPS.min(self.sim.num_steps)..self.sim.num_steps
    }

    /// The SDC's simulated state at `t`, `None` where invalid.
    pub fn sdc(&self, t: usize) -> Option<sim::KinematicState> {
        let s = self.sim.kinematic(self.scene.sdc_index(), t);
        s.valid.then_some(s)
    }

    /// The SDC's logged state at `t`, `None` where invalid.
    pub fn sdc_log(&self, t: usize) -> Option<sim::KinematicState> {
        if t >= self.scene.log.num_steps {
            return None;
        }
        let s = self.scene.log.kinematic(self.scene.sdc_index(), t);
        s.valid.then_some(s)
    }
}

/// Per-step flags of one protocol (index = timestep; false outside the scored steps).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepFlags {
    /// Whether the protocol flags a collision of the SDC at each step.
    pub collision: Vec<bool>,
    /// Whether the protocol flags the SDC off-road at each step.
    pub offroad: Vec<bool>,
    /// Whether the protocol flags a red-light violation at each step.
    pub red_light: Vec<bool>,
}

impl StepFlags {
    /// All-false flags over `num_steps` steps.
    pub fn new(num_steps: usize) -> Self {
        Self {
            collision: vec![false; num_steps],
            offroad: vec![false; num_steps],
            red_light: vec![false; num_steps],
        }
    }
}

/// The first step at which each clause of the study protocol's off-road rule fired (`None`:
/// never). The rule flags a step when any clause holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OffroadClauses {
    /// (a) the nearest lane-centre point is farther than 5 m from the SDC's centre.
    pub lane_far: Option<u32>,
    /// (b) a road-edge or solid-line point is nearer than 0.5 m to the SDC's centre.
    pub edge_near: Option<u32>,
    /// (c) some corner of the SDC's box is farther than 2.5 m from every lane-centre point.
    pub corner_far: Option<u32>,
}

impl OffroadClauses {
    /// The clauses' names, in field order (the `episodes.csv` columns add `offroad_…_step`).
    pub const NAMES: [&'static str; 3] = ["lane_far", "edge_near", "corner_far"];

    /// The first steps, in [`NAMES`](Self::NAMES) order.
    pub fn first_steps(&self) -> [Option<u32>; 3] {
        [self.lane_far, self.edge_near, self.corner_far]
    }

    /// Records that the clauses flagged (in `NAMES` order) hold at step `t`.
    pub(crate) fn note(&mut self, t: usize, fired: [bool; 3]) {
        for (slot, f) in [
            &mut self.lane_far,
            &mut self.edge_near,
            &mut self.corner_far,
        ]
        .into_iter()
        .zip(fired)
        {
            if f && slot.is_none() {
                *slot = Some(t as u32);
            }
        }
    }
}

/// One protocol's result on one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolResult {
    /// The nine metric values of the episode under this protocol.
    pub values: MetricValues,
    /// The per-step flags (for the rollout logs).
    pub steps: StepFlags,
    /// Whether the SDC is at fault for its first collision ([`attribution`]); `None`
    /// without a collision.
    pub collision_at_fault: Option<bool>,
    /// Which off-road clause fired first when (the study protocol; `None` under Waymax's,
    /// which has one rule).
    pub offroad_clauses: Option<OffroadClauses>,
}

/// What a protocol found in one episode, before it becomes the nine table values.
pub(crate) struct Findings {
    pub collision: bool,
    /// The attribution of the first collision (`None` without one).
    pub collision_at_fault: Option<bool>,
    pub offroad: bool,
    pub offroad_clauses: Option<OffroadClauses>,
    pub red_light: bool,
    pub progression: Option<f64>,
    pub dist_to_goal: Option<f64>,
    /// Per-step distances to the logged route (their mean is route adherence).
    pub deviations: Vec<f64>,
    pub jerk_seed: kinematics::JerkSeed,
}

impl Findings {
    /// The nine metrics, in the table's order; the kinematic ones come from the episode itself.
    pub(crate) fn into_result(self, ep: &EpisodeView, steps: StepFlags) -> ProtocolResult {
        let d = &self.deviations;
        let mut values: MetricValues = [None; 9];
        values[Metric::CollisionRate.index()] = flag(self.collision);
        values[Metric::OffroadRate.index()] = flag(self.offroad);
        values[Metric::SuccessRate.index()] = flag(!self.collision && !self.offroad);
        values[Metric::Progression.index()] = self.progression;
        values[Metric::DistToGoal.index()] = self.dist_to_goal;
        values[Metric::RouteAdherence.index()] =
            (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64);
        values[Metric::MaxJerk.index()] = kinematics::max_abs_jerk(ep, self.jerk_seed);
        values[Metric::MaxLatAccel.index()] = kinematics::max_abs_lat_accel(ep);
        values[Metric::RedLightViolation.index()] = flag(self.red_light);
        ProtocolResult {
            values,
            steps,
            collision_at_fault: self.collision_at_fault,
            offroad_clauses: self.offroad_clauses,
        }
    }
}

pub(crate) fn flag(b: bool) -> Option<f64> {
    Some(if b { 1.0 } else { 0.0 })
}

pub(crate) fn xy(s: &sim::KinematicState) -> [f64; 2] {
    [s.x as f64, s.y as f64]
}

pub(crate) fn speed(s: &sim::KinematicState) -> f64 {
    (s.vel_x as f64).hypot(s.vel_y as f64)
}
