//! Heuristic score configuration: component weights and normalisers, defaults from the
//! study's appendix (method §6.1).

use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};

/// Weights of the five components in the combined score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeuristicWeights {
    /// Weight of volatility (SDC jerk and yaw acceleration); default 0.40.
    pub volatility: f64,
    /// Weight of interaction with other agents; default 0.05.
    pub interaction: f64,
    /// Weight of off-road proximity; default 0.05.
    pub offroad: f64,
    /// Weight of lane deviation; default 0.47.
    pub lane: f64,
    /// Weight of agent density; default 0.03.
    pub density: f64,
}

impl Default for HeuristicWeights {
    fn default() -> Self {
        Self {
            volatility: 0.40,
            interaction: 0.05,
            offroad: 0.05,
            lane: 0.47,
            density: 0.03,
        }
    }
}

impl HeuristicWeights {
    /// In component order (volatility, interaction, offroad, lane, density).
    pub fn as_array(&self) -> [f64; 5] {
        [
            self.volatility,
            self.interaction,
            self.offroad,
            self.lane,
            self.density,
        ]
    }
}

/// Everything the heuristic scores depend on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeuristicConfig {
    /// Component weights of CQL-H and CQL-HS.
    pub weights: HeuristicWeights,
    /// Jerk normaliser j_n (m/s³).
    pub jerk_norm_mps3: f64,
    /// Yaw-acceleration normaliser α_n (rad/s²).
    pub yaw_accel_norm_radps2: f64,
    /// Interaction normaliser I_n (m²/s, the unit of Δp·Δv).
    pub interaction_norm_m2ps: f64,
    /// Off-road proximity threshold d_t (m).
    pub offroad_threshold_m: f64,
    /// Lane-deviation normaliser d_n (m).
    pub lane_norm_m: f64,
    /// Density normaliser N_n (agents).
    pub density_norm_agents: f64,
    /// Scenario-level quantile of volatility, interaction and off-road (P99).
    pub scenario_quantile: f64,
    /// Grid cell size for nearest-segment queries (m); affects speed only.
    pub grid_cell_m: f64,
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        Self {
            weights: HeuristicWeights::default(),
            jerk_norm_mps3: 8.0,
            yaw_accel_norm_radps2: 3.0,
            interaction_norm_m2ps: 200.0,
            offroad_threshold_m: 2.0,
            lane_norm_m: 1.5,
            density_norm_agents: 20.0,
            scenario_quantile: 0.99,
            grid_cell_m: 5.0,
        }
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ScoringError::Config {
            field: format!("heuristic.{field}"),
            reason: format!("{v} must be finite and > 0"),
        })
    }
}

impl HeuristicConfig {
    /// Range checks: positive normalisers, non-negative finite weights, a quantile in [0, 1].
    pub fn validate(&self) -> Result<()> {
        positive("jerk_norm_mps3", self.jerk_norm_mps3)?;
        positive("yaw_accel_norm_radps2", self.yaw_accel_norm_radps2)?;
        positive("interaction_norm_m2ps", self.interaction_norm_m2ps)?;
        positive("offroad_threshold_m", self.offroad_threshold_m)?;
        positive("lane_norm_m", self.lane_norm_m)?;
        positive("density_norm_agents", self.density_norm_agents)?;
        positive("grid_cell_m", self.grid_cell_m)?;
        for (name, w) in super::COMPONENTS.iter().zip(self.weights.as_array()) {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ScoringError::Config {
                    field: format!("heuristic.weights.{name}"),
                    reason: format!("{w} must be finite and >= 0"),
                });
            }
        }
        if !(0.0..=1.0).contains(&self.scenario_quantile) {
            return Err(ScoringError::Config {
                field: "heuristic.scenario_quantile".into(),
                reason: format!("{} outside [0, 1]", self.scenario_quantile),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_appendix_and_unknown_fields_fail() {
        let c: HeuristicConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(c, HeuristicConfig::default());
        assert_eq!(c.weights.as_array(), [0.40, 0.05, 0.05, 0.47, 0.03]);
        assert_eq!(
            (
                c.jerk_norm_mps3,
                c.yaw_accel_norm_radps2,
                c.interaction_norm_m2ps
            ),
            (8.0, 3.0, 200.0)
        );
        assert_eq!(
            (c.offroad_threshold_m, c.lane_norm_m, c.density_norm_agents),
            (2.0, 1.5, 20.0)
        );
        assert!(serde_json::from_str::<HeuristicConfig>(r#"{"jerk_norm": 3}"#).is_err());
        let bad = HeuristicConfig {
            lane_norm_m: 0.0,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        c.validate().unwrap();
    }
}
