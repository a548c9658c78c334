//! The closed-loop summary the training curves record on the validation scenarios: the
//! collision, off-road and success rates of one protocol with the table's denominator
//! rules ([`Outcome::value`]), and the mean progression over every episode where it is
//! defined (not only the successful ones, so it does not move with the success rate).

use crate::episode::EpisodeRecord;
use crate::metrics::{Metric, Protocol};
use crate::outcome::Outcome;

/// Rates (% of episodes) and mean progression (m) of one driver's episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopSummary {
    /// Episodes of the protocol summarised.
    pub episodes: usize,
    /// Collision rate, % of episodes (NaN without episodes).
    pub collision_pct: f64,
    /// Off-road rate, % of episodes (NaN without episodes).
    pub offroad_pct: f64,
    /// Success rate, % of episodes (NaN without episodes).
    pub success_pct: f64,
    /// NaN when no episode has a progression.
    pub progression_m: f64,
}

impl ClosedLoopSummary {
    /// The summary of the `protocol` records among `records` (NaN everywhere without any).
    pub fn of(records: &[EpisodeRecord], protocol: Protocol) -> Self {
        let mine: Vec<&EpisodeRecord> = records.iter().filter(|r| r.protocol == protocol).collect();
        let rate = |m: Metric| {
            mean(
                mine.iter()
                    .filter_map(|r| Outcome::Metric(m).value(r, protocol)),
            ) * 100.0
        };
        Self {
            episodes: mine.len(),
            collision_pct: rate(Metric::CollisionRate),
            offroad_pct: rate(Metric::OffroadRate),
            success_pct: rate(Metric::SuccessRate),
            progression_m: mean(
                mine.iter()
                    .filter_map(|r| r.value(Metric::Progression).filter(|v| v.is_finite())),
            ),
        }
    }
}

/// The mean of `xs` (NaN when empty).
fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(
        protocol: Protocol,
        collision: f64,
        success: f64,
        progression: Option<f64>,
    ) -> EpisodeRecord {
        let mut values = [None; 9];
        values[Metric::CollisionRate.index()] = Some(collision);
        values[Metric::OffroadRate.index()] = Some(0.0);
        values[Metric::SuccessRate.index()] = Some(success);
        values[Metric::Progression.index()] = progression;
        EpisodeRecord {
            scenario_id: "s".into(),
            agent: "a".into(),
            seed: 0,
            protocol,
            values,
            failure: None,
            collision_at_fault: None,
            offroad_clauses: None,
            failure_cause: None,
        }
    }

    #[test]
    fn rates_count_every_episode_of_the_protocol_and_progression_every_defined_one() {
        let records = [
            record(Protocol::Study, 1.0, 0.0, Some(10.0)),
            record(Protocol::Study, 0.0, 1.0, Some(30.0)),
            record(Protocol::Study, 0.0, 1.0, None),
            record(Protocol::Study, 0.0, 0.0, Some(20.0)),
            record(Protocol::Waymax, 1.0, 0.0, Some(99.0)),
        ];
        let s = ClosedLoopSummary::of(&records, Protocol::Study);
        assert_eq!(s.episodes, 4);
        assert_eq!(s.collision_pct, 25.0);
        assert_eq!(s.offroad_pct, 0.0);
        assert_eq!(s.success_pct, 50.0);
        assert_eq!(s.progression_m, 20.0);
        assert!(ClosedLoopSummary::of(&[], Protocol::Study)
            .collision_pct
            .is_nan());
    }
}
