//! Waymax's per-step metrics on a simulated state, one file per metric family. Each
//! returns a value and a valid flag per object at the state's current step; time
//! aggregation belongs to the rollout.

pub mod kinematics;
pub mod log_divergence;
pub mod overlap;
pub mod roadgraph;

use crate::dynamics::Action;
use crate::state::SimState;

/// A metric's value and validity per object `[N]` at one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MetricResult {
    /// The metric per object (1.0/0.0 for the binary metrics, metres for log divergence).
    pub value: Vec<f32>,
    /// Whether the value counts, by the metric's own rule (offroad's is always true).
    pub valid: Vec<bool>,
}

/// The per-step metrics, by Waymax's names (`metrics/metric_factory.py`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SimMetric {
    /// `log_divergence`: xy distance to the logged position, metres.
    LogDivergence,
    /// `overlap`: 1 if the object's box overlaps another valid object's box.
    Overlap,
    /// `offroad`: 1 if a box corner lies to the right of its nearest road edge.
    Offroad,
    /// `kinematic_infeasibility`: 1 if the unclipped inverse action of t−1 → t exceeds the bounds.
    KinematicInfeasibility,
}

impl SimMetric {
    /// Every metric, in Waymax's order.
    pub const ALL: [SimMetric; 4] = [
        SimMetric::LogDivergence,
        SimMetric::Overlap,
        SimMetric::Offroad,
        SimMetric::KinematicInfeasibility,
    ];

    /// Waymax's name of the metric.
    pub const fn name(self) -> &'static str {
        match self {
            Self::LogDivergence => "log_divergence",
            Self::Overlap => "overlap",
            Self::Offroad => "offroad",
            Self::KinematicInfeasibility => "kinematic_infeasibility",
        }
    }

    /// Parses [`SimMetric::name`]; `None` for any other name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    const fn index(self) -> usize {
        self as usize
    }
}

/// Which metrics to compute at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricSet([bool; 4]);

impl MetricSet {
    /// All four Waymax metrics.
    pub const ALL: Self = Self([true; 4]);
    /// No metrics.
    pub const NONE: Self = Self([false; 4]);

    /// Exactly `metrics`.
    pub const fn of(metrics: &[SimMetric]) -> Self {
        let mut set = [false; 4];
        let mut i = 0;
        while i < metrics.len() {
            set[metrics[i].index()] = true;
            i += 1;
        }
        Self(set)
    }

    /// Whether `m` is in the set.
    pub const fn contains(self, m: SimMetric) -> bool {
        self.0[m.index()]
    }

    /// The metrics of the set, in Waymax's order.
    pub fn iter(self) -> impl Iterator<Item = SimMetric> {
        SimMetric::ALL
            .into_iter()
            .filter(move |m| self.contains(*m))
    }
}

/// The metrics of every object at one step, indexed by [`SimMetric`] (`None` where the
/// metric was not computed).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepMetrics {
    /// The step the metrics were computed at.
    pub timestep: usize,
    results: [Option<MetricResult>; 4],
    /// The unclipped inverse actions kinematic_infeasibility tested, `[N]`.
    pub kinematic_action: Option<Vec<Action>>,
}

impl StepMetrics {
    /// No metric computed yet at `timestep`.
    pub fn at(timestep: usize) -> Self {
        Self {
            timestep,
            ..Self::default()
        }
    }
}

impl std::ops::Index<SimMetric> for StepMetrics {
    type Output = Option<MetricResult>;
    fn index(&self, m: SimMetric) -> &Self::Output {
        &self.results[m.index()]
    }
}

impl std::ops::IndexMut<SimMetric> for StepMetrics {
    fn index_mut(&mut self, m: SimMetric) -> &mut Self::Output {
        &mut self.results[m.index()]
    }
}

/// Computes the chosen metrics at `state.timestep` on `state.sim` (Waymax `run_metrics`).
pub fn compute_metrics(state: &SimState, set: MetricSet) -> StepMetrics {
    let (t, sim) = (state.timestep, &state.sim);
    let mut out = StepMetrics::at(t);
    for m in set.iter() {
        out[m] = Some(match m {
            SimMetric::LogDivergence => log_divergence::log_divergence(sim, &state.scene.log, t),
            SimMetric::Overlap => overlap::overlap(sim, t),
            SimMetric::Offroad => {
                roadgraph::offroad(sim, t, &state.scene.roadgraph, &state.scene.road_edges)
            }
            SimMetric::KinematicInfeasibility => {
                let (r, a) = kinematics::kinematic_infeasibility(sim, t);
                out.kinematic_action = Some(a);
                r
            }
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_names_round_trip_and_unknown_names_are_none() {
        for m in SimMetric::ALL {
            assert_eq!(SimMetric::from_name(m.name()), Some(m));
        }
        assert_eq!(SimMetric::from_name("collision"), None);
        let set = MetricSet::of(&[SimMetric::Offroad, SimMetric::Overlap]);
        assert_eq!(
            set.iter().collect::<Vec<_>>(),
            vec![SimMetric::Overlap, SimMetric::Offroad]
        );
        assert!(MetricSet::ALL.iter().eq(SimMetric::ALL));
        assert_eq!(MetricSet::NONE.iter().count(), 0);
    }
}
