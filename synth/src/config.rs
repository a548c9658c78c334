//! Generator configuration: corpus size, seed, sharding, the event mix and the map-family mix.

use crate::error::{Result, SynthError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The critical events the generator can inject, at most one per scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Event {
    /// Mundane scenario, no injected event.
    None,
    /// The SDC's leader brakes hard.
    LeadHardBrake,
    /// A car in the adjacent lane changes in just ahead of the SDC.
    CutIn,
    /// A slower car merges from the acceleration lane just ahead of the SDC.
    MergeConflict,
    /// A pedestrian runs across the road ahead of the SDC.
    PedestrianStepOut,
    /// A cross-street car runs its red light into the SDC's path.
    RedLightRunner,
    /// A stopped car, hidden by a lead that cuts out late.
    StalledVehicle,
}

impl Event {
    /// Every injectable event (excludes `None`), in the order of the config fields.
    pub const ALL: [Event; 6] = [
        Event::LeadHardBrake,
        Event::CutIn,
        Event::MergeConflict,
        Event::PedestrianStepOut,
        Event::RedLightRunner,
        Event::StalledVehicle,
    ];

    /// Snake-case label, as written to `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Event::None => "none",
            Event::LeadHardBrake => "lead_hard_brake",
            Event::CutIn => "cut_in",
            Event::MergeConflict => "merge_conflict",
            Event::PedestrianStepOut => "pedestrian_step_out",
            Event::RedLightRunner => "red_light_runner",
            Event::StalledVehicle => "stalled_vehicle",
        }
    }

    /// Map families on which the event can be staged.
    pub fn families(self) -> &'static [Family] {
        use Family::*;
        match self {
            Event::None | Event::LeadHardBrake => &[Straight, Curved, Merge, Intersection],
            Event::CutIn | Event::StalledVehicle => &[Straight, Curved, Merge],
            Event::MergeConflict => &[Merge],
            Event::PedestrianStepOut => &[Straight, Curved, Intersection],
            Event::RedLightRunner => &[Intersection],
        }
    }
}

/// Procedural map families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Straight two-way multi-lane surface street.
    Straight,
    /// Two-way multi-lane road along a line-arc-line or S-curve.
    Curved,
    /// One-way freeway with an on-ramp, acceleration lane and taper.
    Merge,
    /// Signalised four-way intersection with stop lines and crosswalks.
    Intersection,
}

impl Family {
    /// Every family, in config order.
    pub const ALL: [Family; 4] = [
        Family::Straight,
        Family::Curved,
        Family::Merge,
        Family::Intersection,
    ];

    /// The name written in configs and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Family::Straight => "straight",
            Family::Curved => "curved",
            Family::Merge => "merge",
            Family::Intersection => "intersection",
        }
    }
}

/// Probability of each critical event per scenario; the remainder is mundane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventMix {
    /// [`Event::LeadHardBrake`].
    pub lead_hard_brake: f64,
    /// [`Event::CutIn`].
    pub cut_in: f64,
    /// [`Event::MergeConflict`].
    pub merge_conflict: f64,
    /// [`Event::PedestrianStepOut`].
    pub pedestrian_step_out: f64,
    /// [`Event::RedLightRunner`].
    pub red_light_runner: f64,
    /// [`Event::StalledVehicle`].
    pub stalled_vehicle: f64,
}

impl Default for EventMix {
    /// 8 % of scenarios hold an event.
    fn default() -> Self {
        Self {
            lead_hard_brake: 0.02,
            cut_in: 0.015,
            merge_conflict: 0.01,
            pedestrian_step_out: 0.012,
            red_light_runner: 0.01,
            stalled_vehicle: 0.013,
        }
    }
}

impl EventMix {
    /// No events at all (a purely mundane corpus).
    pub fn none() -> Self {
        Self {
            lead_hard_brake: 0.0,
            cut_in: 0.0,
            merge_conflict: 0.0,
            pedestrian_step_out: 0.0,
            red_light_runner: 0.0,
            stalled_vehicle: 0.0,
        }
    }
    /// Probability of one event.
    pub fn probability(&self, e: Event) -> f64 {
        match e {
            Event::None => 1.0 - self.total(),
            Event::LeadHardBrake => self.lead_hard_brake,
            Event::CutIn => self.cut_in,
            Event::MergeConflict => self.merge_conflict,
            Event::PedestrianStepOut => self.pedestrian_step_out,
            Event::RedLightRunner => self.red_light_runner,
            Event::StalledVehicle => self.stalled_vehicle,
        }
    }
    /// Sum over the injectable events.
    pub fn total(&self) -> f64 {
        Event::ALL.iter().map(|e| self.probability(*e)).sum()
    }
}

/// Relative weights of the map families (they need not sum to one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FamilyMix {
    /// [`Family::Straight`].
    pub straight: f64,
    /// [`Family::Curved`].
    pub curved: f64,
    /// [`Family::Merge`].
    pub merge: f64,
    /// [`Family::Intersection`].
    pub intersection: f64,
}

impl Default for FamilyMix {
    fn default() -> Self {
        Self {
            straight: 0.25,
            curved: 0.25,
            merge: 0.2,
            intersection: 0.3,
        }
    }
}

impl FamilyMix {
    /// The weight of `f`.
    pub fn weight(&self, f: Family) -> f64 {
        match f {
            Family::Straight => self.straight,
            Family::Curved => self.curved,
            Family::Merge => self.merge,
            Family::Intersection => self.intersection,
        }
    }
}

/// Every named share of a config section lies in [0, 1].
fn check_shares(field: &'static str, shares: &[(&str, f64)]) -> Result<()> {
    match shares.iter().find(|(_, p)| !(0.0..=1.0).contains(p)) {
        Some((name, p)) => Err(SynthError::Config {
            field,
            reason: format!("{name} is {p}, outside [0, 1]"),
        }),
        None => Ok(()),
    }
}

/// How the SDC drives in mundane scenarios (event scenarios stage their own SDC): shares of
/// the slow behaviours that WOMD's logs are full of and a free-flowing SDC never shows; the
/// rest cruise at the road's speed. Defaults: calibrated against real WOMD (docs/synth.md,
/// "Realism report").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SdcMix {
    /// Share parked in its lane for the whole log (urban streets and intersection
    /// approaches; on freeways the scenario is congested instead).
    pub parked: f64,
    /// Share stopped at the start that pulls away after a delay drawn from
    /// `depart_after_s` (pick-up / drop-off, a stop sign; urban only, else congested).
    pub waiting: f64,
    /// Share in congested traffic: the desired speed of the SDC and of every background
    /// vehicle is the limit times a factor drawn from `congested_speed_factor`, at shorter gaps.
    pub congested: f64,
    /// Range (s after log step 0) of a waiting SDC's departure.
    pub depart_after_s: [f64; 2],
    /// Range of the congested desired-speed factor (of the speed limit).
    pub congested_speed_factor: [f64; 2],
    /// Share of mundane intersection scenarios whose SDC approach turns green at the start
    /// (the rest take a uniform signal-cycle offset, so most approach on red).
    pub intersection_green: f64,
}

impl Default for SdcMix {
    fn default() -> Self {
        Self {
            parked: 0.15,
            waiting: 0.25,
            congested: 0.35,
            depart_after_s: [1.0, 8.0],
            congested_speed_factor: [0.08, 0.35],
            intersection_green: 0.2,
        }
    }
}

impl SdcMix {
    /// Every SDC cruises (the generator before calibration, except for its random draws).
    pub fn cruise_only() -> Self {
        Self {
            parked: 0.0,
            waiting: 0.0,
            congested: 0.0,
            intersection_green: 0.5,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let err = |reason: String| {
            Err(SynthError::Config {
                field: "sdc",
                reason,
            })
        };
        check_shares(
            "sdc",
            &[
                ("parked", self.parked),
                ("waiting", self.waiting),
                ("congested", self.congested),
                ("intersection_green", self.intersection_green),
            ],
        )?;
        let total = self.parked + self.waiting + self.congested;
        if total > 1.0 + 1e-9 {
            return err(format!("parked + waiting + congested = {total} > 1"));
        }
        for (name, [lo, hi], min) in [
            ("depart_after_s", self.depart_after_s, 0.0),
            ("congested_speed_factor", self.congested_speed_factor, 0.01),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo >= min && lo < hi) {
                return err(format!("{name} [{lo}, {hi}] must satisfy {min} <= lo < hi"));
            }
        }
        Ok(())
    }
}

/// Objects that stay out of every path: off-street car parks beyond the sidewalks of urban
/// streets and pedestrians on the walkways. They make up most of a real WOMD scene's tracks
/// (parked and waiting cars, people on the pavement). Defaults: calibrated against the track
/// counts of real WOMD (docs/synth.md, "Realism report").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Background {
    /// Share of the stretches of an urban street side (20–60 m each) that carry a car park.
    pub car_park_share: f64,
    /// Rows of perpendicular bays per car park, [lo, hi] inclusive.
    pub car_park_rows: [usize; 2],
    /// Share of the bays that hold a car.
    pub car_park_occupancy: f64,
    /// Pedestrians placed on the walkways of a map that has them, [lo, hi] inclusive.
    pub pedestrians: [usize; 2],
}

impl Default for Background {
    fn default() -> Self {
        Self {
            car_park_share: 0.45,
            car_park_rows: [1, 3],
            car_park_occupancy: 0.65,
            pedestrians: [6, 32],
        }
    }
}

impl Background {
    /// No car parks and the generator's earlier 2–16 pedestrians.
    pub fn sparse() -> Self {
        Self {
            car_park_share: 0.0,
            pedestrians: [2, 16],
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let err = |reason: String| {
            Err(SynthError::Config {
                field: "background",
                reason,
            })
        };
        check_shares(
            "background",
            &[
                ("car_park_share", self.car_park_share),
                ("car_park_occupancy", self.car_park_occupancy),
            ],
        )?;
        for (name, [lo, hi]) in [
            ("car_park_rows", self.car_park_rows),
            ("pedestrians", self.pedestrians),
        ] {
            if lo > hi {
                return err(format!("{name} [{lo}, {hi}] must satisfy lo <= hi"));
            }
        }
        if self.car_park_rows[1] > MAX_CAR_PARK_ROWS {
            return err(format!(
                "car_park_rows reaches {}, more than {MAX_CAR_PARK_ROWS}",
                self.car_park_rows[1]
            ));
        }
        Ok(())
    }
}

/// Car parks deeper than this would reach the next street of a synthetic map.
pub const MAX_CAR_PARK_ROWS: usize = 4;

/// Everything that determines a synthetic corpus; two runs with equal configs write identical bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthConfig {
    /// Number of scenarios to write.
    pub scenarios: usize,
    /// Master seed; scenario `i` draws from a generator seeded by (seed, i, attempt).
    pub seed: u64,
    /// Scenarios per TFRecord shard.
    pub shard_size: usize,
    /// Per-scenario probability of each critical event.
    pub events: EventMix,
    /// Relative weights of the map families.
    pub families: FamilyMix,
    /// How the SDC drives in mundane scenarios.
    pub sdc: SdcMix,
    /// Car parks and pedestrians off the roads.
    pub background: Background,
    /// Attempts per scenario before generation fails (each rejected expert log costs one).
    pub max_attempts: usize,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self {
            scenarios: 1000,
            seed: 0,
            shard_size: 250,
            events: EventMix::default(),
            families: FamilyMix::default(),
            sdc: SdcMix::default(),
            background: Background::default(),
            max_attempts: 64,
        }
    }
}

impl SynthConfig {
    /// Parses a YAML (or JSON) config; `path` only labels errors. Unknown fields are an error.
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Self> {
        let cfg: Self = yaml_serde::from_str(text).map_err(|e| SynthError::ConfigParse {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Cross-field checks: probabilities in [0, 1] summing to at most 1, every event placeable, sizes positive.
    pub fn validate(&self) -> Result<()> {
        if self.scenarios == 0 {
            return Err(SynthError::Config {
                field: "scenarios",
                reason: "must be at least 1 (an empty corpus has no shard to write)".into(),
            });
        }
        if self.shard_size == 0 {
            return Err(SynthError::Config {
                field: "shard_size",
                reason: "must be at least 1".into(),
            });
        }
        if self.max_attempts == 0 {
            return Err(SynthError::Config {
                field: "max_attempts",
                reason: "must be at least 1".into(),
            });
        }
        for e in Event::ALL {
            let p = self.events.probability(e);
            if !(0.0..=1.0).contains(&p) || !p.is_finite() {
                return Err(SynthError::Config {
                    field: "events",
                    reason: format!("probability of {} is {p}, outside [0, 1]", e.name()),
                });
            }
            if p > 0.0 && !e.families().iter().any(|f| self.families.weight(*f) > 0.0) {
                return Err(SynthError::NoFamilyForEvent { event: e.name() });
            }
        }
        if self.events.total() > 1.0 + 1e-9 {
            return Err(SynthError::Config {
                field: "events",
                reason: format!("probabilities sum to {} > 1", self.events.total()),
            });
        }
        for f in Family::ALL {
            let w = self.families.weight(f);
            if !(w >= 0.0 && w.is_finite()) {
                return Err(SynthError::Config {
                    field: "families",
                    reason: format!("weight of {} is {w}", f.name()),
                });
            }
        }
        self.sdc.validate()?;
        self.background.validate()?;
        if self.events.probability(Event::None) > 0.0
            && Family::ALL.iter().all(|f| self.families.weight(*f) <= 0.0)
        {
            return Err(SynthError::Config {
                field: "families",
                reason: "all family weights are zero".into(),
            });
        }
        Ok(())
    }

    /// Number of shards the corpus is split into.
    pub fn num_shards(&self) -> usize {
        self.scenarios.div_ceil(self.shard_size).max(1)
    }
}
