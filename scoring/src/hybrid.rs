//! The hybrid score (method §6.7, beyond the study): a weighted combination of the
//! heuristic, ensemble and rarity scores, at timestep level (CQL-HY from CQL-H, CQL-E,
//! CQL-AR) and scenario level (CQL-HYS from CQL-HS, CQL-ES, CQL-ARS).
//!
//! - `mean` (default): Σ_f w_f·s_f / Σ_f w_f of the families' scores, which are all
//!   already normalised to [0, 1].
//! - `rank_mean`: each family's score is first mapped through its mid-rank empirical CDF
//!   over the training keys (so every family contributes a uniform [0, 1] rank whatever
//!   its distribution's shape; the rarity score, for instance, saturates at 1 for ≈ 1 % of
//!   transitions while the heuristic rarely does), then averaged with the same weights.

use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};
use crate::keys::TransitionKeys;
use crate::scoreset::{ScenarioRow, ScoreKind, ScoreSet, TimestepTable};
use crate::stats::{clip01, MidRankCdf};

/// How the families are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HybridMethod {
    /// Weighted mean of the families' scores as they are.
    Mean,
    /// Weighted mean of each family's mid-rank CDF value over the training keys.
    RankMean,
}

/// Weight of each family (0 leaves it out, e.g. when no scouts were trained).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridWeights {
    /// Weight of the heuristic score (CQL-H / CQL-HS); default 1.
    pub heuristic: f64,
    /// Weight of the ensemble score (CQL-E / CQL-ES); default 1.
    pub ensemble: f64,
    /// Weight of the rarity score (CQL-AR / CQL-ARS); default 1.
    pub rarity: f64,
}

impl Default for HybridWeights {
    fn default() -> Self {
        Self {
            heuristic: 1.0,
            ensemble: 1.0,
            rarity: 1.0,
        }
    }
}

/// Hybrid configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridConfig {
    /// How the families are combined (default `mean`).
    pub method: HybridMethod,
    /// Weight of each family.
    pub weights: HybridWeights,
}

impl Default for HybridConfig {
    fn default() -> Self {
        Self {
            method: HybridMethod::Mean,
            weights: HybridWeights::default(),
        }
    }
}

const FAMILIES: [ScoreKind; 3] = [ScoreKind::Heuristic, ScoreKind::Ensemble, ScoreKind::Rarity];

impl HybridConfig {
    fn weight(&self, k: ScoreKind) -> f64 {
        match k {
            ScoreKind::Heuristic => self.weights.heuristic,
            ScoreKind::Ensemble => self.weights.ensemble,
            ScoreKind::Rarity => self.weights.rarity,
            ScoreKind::Hybrid => 0.0,
        }
    }
    /// Non-negative finite weights, at least one positive.
    pub fn validate(&self) -> Result<()> {
        let w = FAMILIES.map(|k| self.weight(k));
        if w.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || w.iter().all(|w| *w == 0.0) {
            return Err(ScoringError::Config {
                field: "hybrid.weights".into(),
                reason: format!("{w:?}: need finite weights >= 0, at least one > 0"),
            });
        }
        Ok(())
    }
}

/// CQL-HY and CQL-HYS from the family score sets (each scored on `keys`; families with
/// weight 0 may be absent).
pub fn score_hybrid(
    parts: &[&ScoreSet],
    keys: &TransitionKeys,
    cfg: &HybridConfig,
) -> Result<ScoreSet> {
    cfg.validate()?;
    let ctx = "hybrid inputs";
    let fp = keys.fingerprint();
    let mut used: Vec<(&ScoreSet, f64)> = Vec::new();
    for kind in FAMILIES {
        let w = cfg.weight(kind);
        let found: Vec<&&ScoreSet> = parts.iter().filter(|p| p.kind == kind).collect();
        if found.len() > 1 {
            return Err(ScoringError::Incompatible {
                context: ctx.into(),
                reason: format!("{} score sets of kind {}", found.len(), kind.name()),
            });
        }
        if w == 0.0 {
            continue;
        }
        let set = *found.first().ok_or_else(|| ScoringError::Incompatible {
            context: ctx.into(),
            reason: format!("weight {w} for {} but no such score set", kind.name()),
        })?;
        if set.source_fingerprint != fp {
            return Err(ScoringError::Incompatible {
                context: ctx.into(),
                reason: format!(
                    "{} scores were made from keys {} but the dataset's are {fp}",
                    kind.name(),
                    set.source_fingerprint
                ),
            });
        }
        keys.check_sorted_timestep(set.timestep.keys(), ctx)?;
        keys.check_sorted_scenarios(set.scenario.iter().map(|r| r.scenario_id.as_str()), ctx)?;
        used.push((*set, w));
    }
    let wsum: f64 = used.iter().map(|u| u.1).sum();
    // Rows of every set are sorted by key and cover the same keys, so they align by position.
    let n = keys.num_transitions();
    let train_t: Vec<bool> = keys.transitions().map(|(_, _, tr)| tr).collect();
    let train_s: Vec<bool> = keys.iter().map(|(_, e)| e.train).collect();
    let transform = |values: Vec<f64>, train: &[bool]| -> Result<Vec<f64>> {
        match cfg.method {
            HybridMethod::Mean => Ok(values),
            HybridMethod::RankMean => {
                let reference: Vec<f64> = values
                    .iter()
                    .zip(train)
                    .filter(|(_, t)| **t)
                    .map(|(v, _)| *v)
                    .collect();
                let cdf = MidRankCdf::new(&reference).ok_or_else(|| ScoringError::Empty {
                    context: ctx.into(),
                    what: "the training ranks".into(),
                })?;
                Ok(values.iter().map(|v| cdf.eval(*v)).collect())
            }
        }
    };
    let mut ts_parts = Vec::new();
    let mut sc_parts = Vec::new();
    for (set, _) in &used {
        ts_parts.push(transform(
            set.timestep.scores().iter().map(|&s| s as f64).collect(),
            &train_t,
        )?);
        sc_parts.push(transform(
            set.scenario.iter().map(|r| r.score as f64).collect(),
            &train_s,
        )?);
    }
    let combine = |parts: &[Vec<f64>], i: usize| -> f64 {
        clip01(
            parts
                .iter()
                .zip(&used)
                .map(|(p, (_, w))| p[i] * w)
                .sum::<f64>()
                / wsum,
        )
    };
    let mut timestep = TimestepTable::with_capacity(ts_parts.len(), n);
    let mut components = Vec::with_capacity(ts_parts.len());
    for (i, (id, t, _)) in keys.transitions().enumerate() {
        components.clear();
        components.extend(ts_parts.iter().map(|p| p[i] as f32));
        timestep.push(id, t, combine(&ts_parts, i) as f32, &components);
    }
    debug_assert_eq!(timestep.len(), n);
    let scenario: Vec<ScenarioRow> = keys
        .iter()
        .enumerate()
        .map(|(i, (id, _))| ScenarioRow {
            scenario_id: id.to_string(),
            score: combine(&sc_parts, i) as f32,
            components: sc_parts.iter().map(|p| p[i] as f32).collect(),
        })
        .collect();
    let names: Vec<String> = used
        .iter()
        .map(|(s, _)| s.kind.name().to_string())
        .collect();
    ScoreSet {
        kind: ScoreKind::Hybrid,
        config: crate::to_json(cfg)?,
        seed: None,
        source_fingerprint: fp,
        derived: serde_json::json!({ "families": names }),
        timestep_components: names.clone(),
        scenario_components: names,
        timestep,
        scenario,
    }
    .finish(Some(keys))
}
