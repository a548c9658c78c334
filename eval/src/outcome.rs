//! What is summarised of an episode: the nine published metrics and the at-fault collision
//! rate, with the denominator rule every table and effect uses.
//!
//! Denominators: every rate counts every episode. A failed episode is never a success; an
//! episode that failed before it could be simulated has no collision, off-road or red-light
//! flag, and counts as flagged (a failure is never better than a collision), so its rate
//! never silently drops it; the `failures` column says how many there were. A simulated
//! episode whose flag is undefined (a data check: an off-road rule on a scene without road
//! edges) is left out of that rate and of the success rate, never counted as 0. Non-rate
//! metrics average the episodes where they are defined, and under the `study` protocol the
//! successful episodes only.

use crate::episode::EpisodeRecord;
use crate::metrics::{Metric, Protocol};

/// One summarised quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// One of the nine published metrics.
    Metric(Metric),
    /// Collisions the SDC is at fault for, % of episodes (`docs/evaluation.md`).
    AtFaultCollision,
}

impl Outcome {
    /// The nine metrics in published order, then the at-fault collision rate.
    pub const ALL: [Outcome; 10] = [
        Outcome::Metric(Metric::CollisionRate),
        Outcome::Metric(Metric::OffroadRate),
        Outcome::Metric(Metric::SuccessRate),
        Outcome::Metric(Metric::Progression),
        Outcome::Metric(Metric::DistToGoal),
        Outcome::Metric(Metric::RouteAdherence),
        Outcome::Metric(Metric::MaxJerk),
        Outcome::Metric(Metric::MaxLatAccel),
        Outcome::Metric(Metric::RedLightViolation),
        Outcome::AtFaultCollision,
    ];

    /// Position in [`Outcome::ALL`].
    pub fn index(self) -> usize {
        match self {
            Self::Metric(m) => m.index(),
            Self::AtFaultCollision => 9,
        }
    }

    /// The column name in `table.csv`, `summary.csv` and `effects.csv`.
    pub fn column(self) -> &'static str {
        match self {
            Self::Metric(m) => m.column(),
            Self::AtFaultCollision => "at_fault_collision_pct",
        }
    }

    /// Parses [`Outcome::column`].
    pub fn from_column(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.column() == s)
    }

    /// A short human label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Metric(m) => m.label(),
            Self::AtFaultCollision => "At-fault collision (%)",
        }
    }

    /// A percentage of episodes (rather than a mean of a value).
    pub fn is_rate(self) -> bool {
        match self {
            Self::Metric(m) => m.is_rate(),
            Self::AtFaultCollision => true,
        }
    }

    /// Whether a lower value is better.
    pub fn lower_is_better(self) -> bool {
        match self {
            Self::Metric(m) => !m.higher_is_better(),
            Self::AtFaultCollision => true,
        }
    }

    /// The episode's value (flags 0/1), `None` where it does not count (see the module docs).
    pub fn value(self, r: &EpisodeRecord, protocol: Protocol) -> Option<f64> {
        let unsimulated = r.failure.is_some();
        match self {
            // A simulated episode whose flag a data check left undefined (an off-road rule
            // on a scene without road edges) does not count; nor does its success.
            Self::Metric(Metric::SuccessRate)
                if !unsimulated && r.value(Metric::SuccessRate).is_none() =>
            {
                None
            }
            Self::Metric(Metric::SuccessRate) => Some(f64::from(u8::from(r.is_success()))),
            Self::Metric(m) if m.is_rate() => match r.value(m).filter(|v| v.is_finite()) {
                Some(v) => Some(v),
                None if unsimulated => Some(1.0),
                None => None,
            },
            Self::Metric(m) => {
                if protocol.success_conditional() && !r.is_success() {
                    return None;
                }
                r.value(m).filter(|v| v.is_finite())
            }
            // An unsimulated episode counts as flagged, like its collision flag; otherwise the
            // record's own at-fault flag (undefined for a collision without attribution).
            Self::AtFaultCollision => match r.value(Metric::CollisionRate) {
                None if unsimulated => Some(1.0),
                _ => r.at_fault_collision(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Failure;

    fn record(collided: Option<f64>, at_fault: Option<bool>, failed: bool) -> EpisodeRecord {
        let mut values = [Some(2.0); 9];
        values[Metric::CollisionRate.index()] = collided;
        values[Metric::SuccessRate.index()] = Some(f64::from(u8::from(collided == Some(0.0))));
        EpisodeRecord {
            scenario_id: "s".into(),
            agent: "A".into(),
            seed: 0,
            protocol: Protocol::Study,
            values,
            failure: failed.then(|| Failure {
                step: None,
                reason: "setup".into(),
            }),
            collision_at_fault: at_fault,
            offroad_clauses: None,
            failure_cause: None,
        }
    }

    #[test]
    fn denominators_follow_the_documented_rule() {
        let collision = Outcome::Metric(Metric::CollisionRate);
        let success = Outcome::Metric(Metric::SuccessRate);
        let progression = Outcome::Metric(Metric::Progression);
        let at_fault = Outcome::AtFaultCollision;
        // Failed before simulating: flagged, never a success, no conditional mean.
        let unsimulated = record(None, None, true);
        let p = Protocol::Study;
        assert_eq!(collision.value(&unsimulated, p), Some(1.0));
        assert_eq!(at_fault.value(&unsimulated, p), Some(1.0));
        assert_eq!(success.value(&unsimulated, p), Some(0.0));
        assert_eq!(progression.value(&unsimulated, p), None);
        // A collision the SDC is not at fault for, one without attribution, none at all.
        assert_eq!(
            at_fault.value(&record(Some(1.0), Some(false), false), p),
            Some(0.0)
        );
        assert_eq!(
            at_fault.value(&record(Some(1.0), Some(true), false), p),
            Some(1.0)
        );
        assert_eq!(at_fault.value(&record(Some(1.0), None, false), p), None);
        assert_eq!(
            at_fault.value(&record(Some(0.0), None, false), p),
            Some(0.0)
        );
        // Study means are over successes; waymax means over every defined episode.
        let clean = record(Some(0.0), None, false);
        let crashed = record(Some(1.0), Some(true), false);
        assert_eq!(progression.value(&clean, p), Some(2.0));
        assert_eq!(progression.value(&crashed, p), None);
        assert_eq!(progression.value(&crashed, Protocol::Waymax), Some(2.0));
    }

    #[test]
    fn a_flag_a_data_check_left_undefined_is_not_counted() {
        let offroad = Outcome::Metric(Metric::OffroadRate);
        let success = Outcome::Metric(Metric::SuccessRate);
        let mut no_edges = record(Some(0.0), None, false);
        no_edges.values[Metric::OffroadRate.index()] = None;
        no_edges.values[Metric::SuccessRate.index()] = None;
        for p in Protocol::ALL {
            assert_eq!(offroad.value(&no_edges, p), None);
            assert_eq!(success.value(&no_edges, p), None);
            assert_eq!(
                Outcome::Metric(Metric::CollisionRate).value(&no_edges, p),
                Some(0.0)
            );
        }
        // Failed before simulating still counts as flagged, never as absent.
        let mut unsimulated = record(None, None, true);
        unsimulated.values[Metric::OffroadRate.index()] = None;
        unsimulated.values[Metric::SuccessRate.index()] = None;
        assert_eq!(offroad.value(&unsimulated, Protocol::Study), Some(1.0));
        assert_eq!(success.value(&unsimulated, Protocol::Study), Some(0.0));
    }
}
