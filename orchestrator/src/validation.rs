//! Closed-loop validation during training: the current actor drives the SDC on (at most
//! `train.validation_rollouts` of) the validation scenarios, never the evaluation ones, on
//! the native simulator with evaluation's sim agents and metrics; the study protocol's
//! collision, off-road and success rates and the mean progression go into `curves.csv`.
//!
//! The rollouts infer under no gradient and draw from no generator, so a run trains the
//! same weights with or without them, and a resumed run recomputes the same values.

use std::collections::BTreeSet;

use eval::{ClosedLoopSummary, EvalConfig, ObservationPolicy, Protocol, SdcDriver};
use learn::train::{ClosedLoopValidation, ValidationError};
use womd::Scenario;

use crate::config::{EvalSection, TrainSection};
use crate::policy::CqlPolicy;
use crate::stages::data::{load_scenarios, Index};
use crate::stages::evaluate::eval_config;

/// The closed-loop columns of `curves.csv`, in the order [`ClosedLoopValidator`] fills them.
pub const COLUMNS: [&str; 4] = [
    "val_cl_collision_pct",
    "val_cl_offroad_pct",
    "val_cl_success_pct",
    "val_cl_progression_m",
];

/// The protocol whose rates the curves record.
const PROTOCOL: Protocol = Protocol::Study;

/// Decoded validation scenarios and the evaluation settings they are rolled out with.
pub struct ClosedLoopValidator {
    scenarios: Vec<Scenario>,
    cfg: EvalConfig,
}

impl ClosedLoopValidator {
    /// A validator on `scenarios`, rolled out as evaluation rolls them out (`section`: its
    /// sim agents and batch size; no rollouts kept).
    pub fn new(scenarios: Vec<Scenario>, section: &EvalSection) -> Self {
        Self {
            scenarios,
            cfg: eval_config(section, 0, &[]),
        }
    }

    /// The validator of a suite: the first `train.validation_rollouts` validation scenarios
    /// of `index` by sorted id (a seeded sample already), decoded once; `None` when there
    /// are none or the config turns closed-loop validation off.
    pub fn for_index(
        index: &Index,
        train: &TrainSection,
        eval: &EvalSection,
    ) -> anyhow::Result<Option<Self>> {
        let ids: BTreeSet<String> = index
            .validation
            .iter()
            .take(train.validation_rollouts)
            .cloned()
            .collect();
        if ids.is_empty() {
            return Ok(None);
        }
        let scenarios = load_scenarios(&index.files, &ids, index.read_options())?;
        Ok(Some(Self::new(scenarios, eval)))
    }

    /// How many scenarios each validation rolls out.
    pub fn rollouts(&self) -> usize {
        self.scenarios.len()
    }

    /// The closed-loop summary of `driver` on the validation scenarios.
    pub fn summary(&self, driver: SdcDriver<'_>) -> eval::Result<ClosedLoopSummary> {
        let out = eval::evaluate(&self.scenarios, driver, &self.cfg)?;
        Ok(ClosedLoopSummary::of(&out.records, PROTOCOL))
    }

    /// [`summary`](Self::summary) of a learned policy.
    pub fn policy_summary(
        &self,
        policy: &mut dyn ObservationPolicy,
    ) -> eval::Result<ClosedLoopSummary> {
        self.summary(SdcDriver::Policy(policy))
    }
}

/// The values of [`COLUMNS`] of a summary.
pub fn column_values(s: &ClosedLoopSummary) -> Vec<f64> {
    vec![
        s.collision_pct,
        s.offroad_pct,
        s.success_pct,
        s.progression_m,
    ]
}

impl ClosedLoopValidation for ClosedLoopValidator {
    fn columns(&self) -> Vec<String> {
        COLUMNS.iter().map(|c| c.to_string()).collect()
    }

    fn validate(&self, agent: &learn::Cql, _updates: u64) -> Result<Vec<f64>, ValidationError> {
        let mut policy = CqlPolicy::new(agent, "validation");
        Ok(column_values(&self.policy_summary(&mut policy)?))
    }

    /// The share of validation episodes that fail (collide, leave the road or miss the
    /// success criteria of the study protocol): 100 − success %.
    fn selection_score(&self, values: &[f64]) -> Option<f64> {
        let success = COLUMNS.iter().position(|c| *c == "val_cl_success_pct")?;
        values.get(success).map(|s| 100.0 - s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use eval::{BootstrapConfig, Metric, SeedLabel};
    use features::Observation;
    use sim::convert::{scene_from_scenario, ConvertOptions};
    use sim::env::{EPISODE_STEPS, INIT_STEPS};

    fn scenarios() -> Vec<Scenario> {
        let cfg = synth::SynthConfig {
            scenarios: 12,
            seed: 23,
            ..synth::SynthConfig::default()
        };
        (0..cfg.scenarios)
            .map(|i| synth::generate_scenario(&cfg, i).unwrap().scenario)
            .collect()
    }

    fn section(batch_size: usize) -> EvalSection {
        EvalSection {
            sim_agents: eval::SimAgentsChoice::LogReplay,
            batch_size,
            bootstrap_resamples: 10,
            log_episodes: 0,
            sensitivity_sim_agents: None,
            sensitivity_checkpoint: None,
            checkpoint: Default::default(),
            backend: eval::backend::BackendKind::Native,
        }
    }

    /// Returns, for the k-th call, row i's action of `actions[i][k]`: one episode per row in
    /// input order (all episodes live and in one batch), one call per simulator step.
    struct Scripted {
        actions: Vec<Vec<[f32; 2]>>,
        calls: usize,
    }

    impl ObservationPolicy for Scripted {
        fn act(&mut self, obs: &[&Observation]) -> Result<Vec<[f32; 2]>, eval::PolicyError> {
            let k = self.calls;
            self.calls += 1;
            Ok((0..obs.len())
                .map(|i| self.actions.get(i).map_or([0.0; 2], |a| a[k]))
                .collect())
        }
        fn name(&self) -> &str {
            "scripted"
        }
    }

    /// The expert action of every scenario's SDC at each simulated step (the inverse of its
    /// log transition t → t+1, as `SdcDriver::ExpertActions` takes it).
    fn expert_actions(scenarios: &[Scenario]) -> Vec<Vec<[f32; 2]>> {
        scenarios
            .iter()
            .map(|s| {
                let scene = scene_from_scenario(s, &ConvertOptions::default()).unwrap();
                (INIT_STEPS - 1..INIT_STEPS - 1 + EPISODE_STEPS)
                    .map(|t| {
                        let (a, _) =
                            sim::dynamics::inverse(&scene.log, scene.sdc_index(), t as i64);
                        [a.accel, a.curvature]
                    })
                    .collect()
            })
            .collect()
    }

    /// The study-protocol table rates of `driver` (what `table.csv` would say).
    fn table_rates(scenarios: &[Scenario], driver: SdcDriver<'_>) -> [f64; 3] {
        let records = eval::evaluate(scenarios, driver, &EvalConfig::default())
            .unwrap()
            .records;
        let rows = eval::aggregate(&records, &BootstrapConfig::default());
        let row = rows
            .iter()
            .find(|r| r.protocol == Protocol::Study && r.seed == SeedLabel::All)
            .unwrap();
        [
            Metric::CollisionRate,
            Metric::OffroadRate,
            Metric::SuccessRate,
        ]
        .map(|m| row.metric(m).value.unwrap())
    }

    /// Asserts the summary's rates are the table's (up to rounding of the two sums).
    fn assert_table_rates(s: &ClosedLoopSummary, table: [f64; 3]) {
        let got = [s.collision_pct, s.offroad_pct, s.success_pct];
        for (g, t) in got.iter().zip(table) {
            assert!(
                (g - t).abs() < 1e-9,
                "{got:?} against the table's {table:?}"
            );
        }
    }

    #[test]
    fn expert_and_zero_action_policies_give_the_reference_rows_rates() {
        let scenarios = scenarios();
        let v = ClosedLoopValidator::new(scenarios.clone(), &section(16));
        assert_eq!(v.rollouts(), 12);

        let mut expert = Scripted {
            actions: expert_actions(&scenarios),
            calls: 0,
        };
        let got = v.policy_summary(&mut expert).unwrap();
        assert_eq!(expert.calls, EPISODE_STEPS);
        let want = v.summary(SdcDriver::ExpertActions).unwrap();
        assert_eq!(got, want);
        assert_table_rates(&got, table_rates(&scenarios, SdcDriver::ExpertActions));

        let mut zero = Scripted {
            actions: Vec::new(),
            calls: 0,
        };
        let got = v.policy_summary(&mut zero).unwrap();
        let want = v.summary(SdcDriver::ConstantVelocity).unwrap();
        assert_eq!(got, want);
        assert_table_rates(&got, table_rates(&scenarios, SdcDriver::ConstantVelocity));
        // The two references differ on these scenarios, so the comparison can tell them apart.
        assert_ne!(
            v.summary(SdcDriver::ExpertActions).unwrap(),
            v.summary(SdcDriver::ConstantVelocity).unwrap()
        );
        assert!(got.progression_m.is_finite() && got.episodes == 12);
    }
}
