//! The scoring stage's one config: a section per family, unknown fields rejected.

use serde::{Deserialize, Serialize};

use crate::ensemble::EnsembleConfig;
use crate::error::Result;
use crate::heuristic::HeuristicConfig;
use crate::hybrid::HybridConfig;
use crate::rarity::RarityConfig;

/// Configuration of every score family (defaults: method §6 and the study's appendix).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScoringConfig {
    /// The heuristic scores (CQL-H / CQL-HS).
    pub heuristic: HeuristicConfig,
    /// The ensemble-disagreement scores (CQL-E / CQL-ES).
    pub ensemble: EnsembleConfig,
    /// The action-rarity scores (CQL-AR / CQL-ARS).
    pub rarity: RarityConfig,
    /// The hybrid combination of the three.
    pub hybrid: HybridConfig,
}

impl ScoringConfig {
    /// Checks every section.
    pub fn validate(&self) -> Result<()> {
        self.heuristic.validate()?;
        self.ensemble.validate()?;
        self.rarity.validate()?;
        self.hybrid.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_sections_and_rejects_unknown() {
        let c: ScoringConfig = serde_json::from_str(
            r#"{"heuristic": {"lane_norm_m": 2.0}, "hybrid": {"method": "rank_mean"}}"#,
        )
        .unwrap();
        assert_eq!(c.heuristic.lane_norm_m, 2.0);
        assert_eq!(c.hybrid.method, crate::hybrid::HybridMethod::RankMean);
        c.validate().unwrap();
        assert!(serde_json::from_str::<ScoringConfig>(r#"{"heurstic": {}}"#).is_err());
        assert!(serde_json::from_str::<ScoringConfig>(r#"{"rarity": {"k": 2}}"#).is_err());
    }
}
