//! Why an episode failed, one cause per failed episode and protocol, from the episode and
//! its scene (`docs/evaluation.md`, "Why episodes fail"). A failure is a collision, an
//! off-road or a red-light violation the protocol flags; the cause is the first that
//! applies of
//!
//! 1. the log itself: the logged SDC barely moves over the scored steps (`stationary_log`)
//!    or moves backwards (`reversed_log`), so any driver that moves is compared with a
//!    human who did not;
//! 2. `ran_red_light`: a red-light violation at or before the first collision or off-road
//!    step (or the only flag);
//! 3. a collision first (or at the same step as the off-road): by the object the SDC's box
//!    overlaps at the first collision step (the lowest index when several): a pedestrian or
//!    cyclist (`hit_vulnerable_road_user`); else by its heading against the SDC's and where
//!    it is: within 45° and ahead (`rear_ended_leader`) or behind (`struck_from_behind`),
//!    beyond 135° (`head_on`), between (`side_impact`), by the protocol's own contact
//!    test (the study's also needs the centres within 10 m); `collision_other` is defensive
//!    (both rules flag only where such an object exists);
//! 4. an off-road first: `left_road_in_turn` when the log turns (its heading changes by
//!    more than 30° over the scored steps), else `left_road_on_straight`.

use crate::geom::{dist, wrap};
use crate::metrics::attribution::RearEnd;
use crate::metrics::{study, waymax, EpisodeView, ProtocolResult};
use crate::Protocol;

/// Net movement (m) of the logged SDC over the scored steps below which its log is stationary.
pub const STATIONARY_LOG_M: f64 = 1.0;
/// Displacement (m) against the logged SDC's initial heading beyond which its log reverses.
pub const REVERSED_LOG_M: f64 = 1.0;
/// Change of the logged heading (rad) over the scored steps above which the log turns (30°).
pub const TURN_RAD: f64 = std::f64::consts::PI / 6.0;
/// Heading difference (rad) within which a collider drives the SDC's way (45°).
const SAME_WAY_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Heading difference (rad) beyond which a collider comes the other way (135°).
const OPPOSITE_RAD: f64 = 3.0 * std::f64::consts::FRAC_PI_4;

/// The cause of a failed episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Cause {
    /// The logged SDC barely moves.
    StationaryLog,
    /// The logged SDC moves backwards.
    ReversedLog,
    /// A red-light violation first.
    RanRedLight,
    /// Ran into an object ahead going the same way.
    RearEndedLeader,
    /// An object going the same way ran into the SDC from behind.
    StruckFromBehind,
    /// An object crossing the SDC's heading.
    SideImpact,
    /// An object coming the other way.
    HeadOn,
    /// A pedestrian or cyclist.
    HitVulnerableRoadUser,
    /// A collision whose object the protocol's contact test does not find (defensive).
    CollisionOther,
    /// Off the road where the log turns.
    LeftRoadInTurn,
    /// Off the road where the log goes straight.
    LeftRoadOnStraight,
}

impl Cause {
    /// Every cause, in the order above.
    pub const ALL: [Cause; 11] = [
        Cause::StationaryLog,
        Cause::ReversedLog,
        Cause::RanRedLight,
        Cause::RearEndedLeader,
        Cause::StruckFromBehind,
        Cause::SideImpact,
        Cause::HeadOn,
        Cause::HitVulnerableRoadUser,
        Cause::CollisionOther,
        Cause::LeftRoadInTurn,
        Cause::LeftRoadOnStraight,
    ];

    /// The name in `episodes.csv` and the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::StationaryLog => "stationary_log",
            Self::ReversedLog => "reversed_log",
            Self::RanRedLight => "ran_red_light",
            Self::RearEndedLeader => "rear_ended_leader",
            Self::StruckFromBehind => "struck_from_behind",
            Self::SideImpact => "side_impact",
            Self::HeadOn => "head_on",
            Self::HitVulnerableRoadUser => "hit_vulnerable_road_user",
            Self::CollisionOther => "collision_other",
            Self::LeftRoadInTurn => "left_road_in_turn",
            Self::LeftRoadOnStraight => "left_road_on_straight",
        }
    }

    /// Parses [`Cause::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// What the log of the SDC does over the scored steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LogShape {
    /// It moves less than [`STATIONARY_LOG_M`].
    pub stationary: bool,
    /// It ends more than [`REVERSED_LOG_M`] behind where it started, along its initial heading.
    pub reversed: bool,
    /// Its heading changes by more than [`TURN_RAD`].
    pub turns: bool,
}

impl LogShape {
    /// The shape of the episode's logged SDC from the reset step to its last valid step.
    pub fn of(ep: &EpisodeView) -> Self {
        let reset = ep.reset_step();
        let Some(start) = ep.sdc_log(reset) else {
            return Self::default();
        };
        let Some(end) = (reset..ep.scene.log.num_steps)
            .rev()
            .find_map(|t| ep.sdc_log(t))
        else {
            return Self::default();
        };
        let (p0, p1) = (
            [start.x as f64, start.y as f64],
            [end.x as f64, end.y as f64],
        );
        let yaw = start.yaw as f64;
        let along = (p1[0] - p0[0]) * yaw.cos() + (p1[1] - p0[1]) * yaw.sin();
        let moved = dist(p0, p1);
        Self {
            stationary: moved < STATIONARY_LOG_M,
            reversed: along < -REVERSED_LOG_M,
            turns: moved >= STATIONARY_LOG_M && wrap(end.yaw as f64 - yaw).abs() > TURN_RAD,
        }
    }
}

/// The cause of the episode's failure under `protocol`, whose result is `r`; `None` when it
/// flags no collision, off-road or red-light violation.
pub fn cause(ep: &EpisodeView, protocol: Protocol, r: &ProtocolResult) -> Option<Cause> {
    let first = |flags: &[bool]| flags.iter().position(|&f| f);
    let (collision, offroad, red) = (
        first(&r.steps.collision),
        first(&r.steps.offroad),
        first(&r.steps.red_light),
    );
    if collision.is_none() && offroad.is_none() && red.is_none() {
        return None;
    }
    let shape = LogShape::of(ep);
    if shape.stationary {
        return Some(Cause::StationaryLog);
    }
    if shape.reversed {
        return Some(Cause::ReversedLog);
    }
    let other = collision.into_iter().chain(offroad).min();
    if let Some(t) = red {
        if other.is_none_or(|o| t <= o) {
            return Some(Cause::RanRedLight);
        }
    }
    match (collision, offroad) {
        (Some(c), o) if o.is_none_or(|o| c <= o) => Some(collision_cause(ep, protocol, c)),
        _ if shape.turns => Some(Cause::LeftRoadInTurn),
        _ => Some(Cause::LeftRoadOnStraight),
    }
}

fn collision_cause(ep: &EpisodeView, protocol: Protocol, t: usize) -> Cause {
    // The protocol's own contact test (the study's: centres within 10 m as well).
    let first = match protocol {
        Protocol::Waymax => waymax::sdc_colliders(ep, t).next(),
        Protocol::Study => study::sdc_colliders(ep, t).next(),
    };
    let Some(other) = first else {
        return Cause::CollisionOther;
    };
    if matches!(ep.scene.metadata.object_type[other], 2 | 3) {
        return Cause::HitVulnerableRoadUser;
    }
    let rel = RearEnd::at(ep.sim, ep.scene.sdc_index(), other, t);
    let turned = rel.heading_diff.abs();
    if turned <= SAME_WAY_RAD {
        if rel.lon > 0.0 {
            Cause::RearEndedLeader
        } else {
            Cause::StruckFromBehind
        }
    } else if turned >= OPPOSITE_RAD {
        Cause::HeadOn
    } else {
        Cause::SideImpact
    }
}

/// The report's table of causes: per driver, its failed episodes under `protocol` (pooled
/// over seeds) by cause, as counts and shares.
pub fn breakdown_markdown(records: &[crate::EpisodeRecord], protocol: crate::Protocol) -> String {
    use std::collections::BTreeMap;
    use std::fmt::Write as _;
    let mut order: Vec<&str> = Vec::new();
    let mut counts: BTreeMap<&str, BTreeMap<Cause, usize>> = BTreeMap::new();
    let mut episodes: BTreeMap<&str, usize> = BTreeMap::new();
    let mut unknown: BTreeMap<&str, usize> = BTreeMap::new();
    for r in records.iter().filter(|r| r.protocol == protocol) {
        if !order.contains(&r.agent.as_str()) {
            order.push(&r.agent);
        }
        *episodes.entry(&r.agent).or_default() += 1;
        match r.failure_cause.as_deref().map(Cause::from_name) {
            Some(Some(c)) => *counts.entry(&r.agent).or_default().entry(c).or_default() += 1,
            Some(None) => *unknown.entry(&r.agent).or_default() += 1,
            None => {}
        }
    }
    let used: Vec<Cause> = Cause::ALL
        .into_iter()
        .filter(|c| counts.values().any(|m| m.contains_key(c)))
        .collect();
    let mut s = format!(
        "Each failed episode (a collision, off-road or red-light violation under the `{}` protocol) \
         by its first cause (`eval::cause`; `docs/evaluation.md`, \"Why episodes fail\"), pooled over \
         seeds: count (share of the driver's failed episodes).\n\n| driver | episodes | failed |",
        protocol.name()
    );
    for c in &used {
        let _ = write!(s, " {} |", c.name());
    }
    s.push('\n');
    s.push_str(&"|---".repeat(3 + used.len()));
    s.push_str("|\n");
    for agent in order {
        let by = counts.get(agent);
        let failed: usize = by.map_or(0, |m| m.values().sum());
        let _ = write!(s, "| {agent} | {} | {failed} |", episodes[agent]);
        for c in &used {
            let k = by.and_then(|m| m.get(c)).copied().unwrap_or(0);
            if k == 0 {
                s.push_str(" 0 |");
            } else {
                let _ = write!(s, " {k} ({:.0} %) |", 100.0 * k as f64 / failed as f64);
            }
        }
        s.push('\n');
    }
    if !unknown.is_empty() {
        let _ = writeln!(
            s,
            "\n{} record(s) name a cause this build does not know.",
            unknown.values().sum::<usize>()
        );
    }
    s
}
