//! Scout-ensemble disagreement (method §6.3–6.4): CQL-E per transition, CQL-ES per
//! scenario, as pure functions of K scouts' predicted actions (`K × N × 2` plain floats;
//! the scouts themselves are trained elsewhere) and, for the out-of-fold option, of the
//! table of which scout trained on which scenario.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};
use crate::folds::{kfold_splits, random_subset_splits, ScoutMembership, ScoutSplit, SubsetMethod};
use crate::keys::TransitionKeys;
use crate::scoreset::{ScenarioRow, ScoreKind, ScoreSet, TimestepTable};
use crate::stats::{clip01, quantile};

/// Width of the action box per dimension: acceleration 12 m/s² (−6…6), curvature 0.6 1/m.
pub const ACTION_BOX_WIDTH: [f64; 2] = [12.0, 0.6];

/// Timestep component names.
pub const COMPONENTS: [&str; 2] = ["disagreement", "voters"];
/// Scenario component names.
pub const SCENARIO_COMPONENTS: [&str; 2] = ["mean_e", "max_e"];

/// Who votes on a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoteMode {
    /// Every scout scores every scenario (the study's way; scouts trained by K-fold).
    InFold,
    /// Only scouts that did not train on the scenario vote (scouts trained on random subsets).
    OutOfFold,
}

/// What to do with a scenario that has fewer than `min_voters` out-of-fold scouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoterFallback {
    /// Fail, naming the scenario (the default).
    Error,
    /// Let every scout vote on that scenario (in-fold for it); the count is recorded in
    /// the score file's `derived.fallback_scenarios`.
    AllScouts,
}

/// Ensemble scoring and scout-split configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnsembleConfig {
    /// Who votes on a transition (the study: in-fold).
    pub mode: VoteMode,
    /// Scouts K.
    pub num_scouts: usize,
    /// Seed of the scout split.
    pub split_seed: u64,
    /// Out-of-fold only: share of training scenarios each scout trains on.
    pub train_fraction: f64,
    /// Out-of-fold only: how the subsets are drawn.
    pub subset_method: SubsetMethod,
    /// Out-of-fold only: fewest voters allowed per scenario (≥ 2 for a variance).
    pub min_voters: usize,
    /// What to do when a scenario has fewer than `min_voters` out-of-fold scouts.
    pub fallback: VoterFallback,
    /// u is divided by this quantile of u over training transitions (P99).
    pub normalise_quantile: f64,
    /// CQL-ES = this quantile of the scenario's e_t (P99).
    pub scenario_quantile: f64,
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        Self {
            mode: VoteMode::InFold,
            num_scouts: 5,
            split_seed: 0,
            train_fraction: 0.6,
            subset_method: SubsetMethod::Balanced,
            min_voters: 2,
            fallback: VoterFallback::Error,
            normalise_quantile: 0.99,
            scenario_quantile: 0.99,
        }
    }
}

impl EnsembleConfig {
    /// Range checks.
    pub fn validate(&self) -> Result<()> {
        let err = |field: &str, reason: String| {
            Err(ScoringError::Config {
                field: format!("ensemble.{field}"),
                reason,
            })
        };
        if self.num_scouts < 2 {
            return err("num_scouts", format!("{} < 2", self.num_scouts));
        }
        if self.min_voters < 2 {
            return err(
                "min_voters",
                format!("{} < 2: a variance needs two votes", self.min_voters),
            );
        }
        for (f, q) in [
            ("normalise_quantile", self.normalise_quantile),
            ("scenario_quantile", self.scenario_quantile),
        ] {
            if !(0.0..=1.0).contains(&q) {
                return err(f, format!("{q} outside [0, 1]"));
            }
        }
        if self.mode == VoteMode::OutOfFold
            && !(self.train_fraction > 0.0 && self.train_fraction < 1.0)
        {
            return err(
                "train_fraction",
                format!("{} outside (0, 1)", self.train_fraction),
            );
        }
        Ok(())
    }

    /// The scouts' splits of the training scenarios for this mode: K-fold for in-fold,
    /// random subsets for out-of-fold.
    pub fn scout_splits(&self, train_ids: &[String]) -> Result<Vec<ScoutSplit>> {
        self.validate()?;
        match self.mode {
            VoteMode::InFold => kfold_splits(train_ids, self.num_scouts, self.split_seed),
            VoteMode::OutOfFold => random_subset_splits(
                train_ids,
                self.num_scouts,
                self.train_fraction,
                self.split_seed,
                self.subset_method,
            ),
        }
    }
}

/// K scouts' predicted actions for N transitions.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoutPredictions {
    /// (scenario id, t) of each of the N rows.
    pub rows: Vec<(String, usize)>,
    /// Number of scouts K.
    pub num_scouts: usize,
    /// `[K, N, 2]` row-major: scout k, row i, dimension d at `(k·N + i)·2 + d`.
    pub actions: Vec<f32>,
}

impl ScoutPredictions {
    /// Prediction of scout `k` for row `i`.
    #[inline]
    pub fn get(&self, k: usize, i: usize) -> [f32; 2] {
        let o = (k * self.rows.len() + i) * 2;
        [self.actions[o], self.actions[o + 1]]
    }
}

/// u = trace of the unbiased covariance of the votes, each dimension divided by its box
/// width first (Σ_d var_d(a_d / w_d), variance with n − 1); 0 with fewer than two votes.
pub fn disagreement(votes: &[[f32; 2]]) -> f64 {
    let n = votes.len();
    if n < 2 {
        return 0.0;
    }
    (0..2)
        .map(|d| {
            let x: Vec<f64> = votes
                .iter()
                .map(|v| v[d] as f64 / ACTION_BOX_WIDTH[d])
                .collect();
            let m = x.iter().sum::<f64>() / n as f64;
            x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1) as f64
        })
        .sum()
}

/// e = clip(u / p); when p = 0 (at least 99 % of training transitions agree exactly),
/// e = 0 for u = 0 and 1 for any u > 0.
pub fn normalise(u: f64, p: f64) -> f64 {
    if p > 0.0 {
        clip01(u / p)
    } else if u > 0.0 {
        1.0
    } else {
        0.0
    }
}

/// CQL-E and CQL-ES for every key of `keys`. `membership` is required for
/// [`VoteMode::OutOfFold`] (ignored in-fold). Prediction rows may come in any order but must
/// be exactly the keys' transitions, each once.
pub fn score_ensemble(
    preds: &ScoutPredictions,
    keys: &TransitionKeys,
    membership: Option<&ScoutMembership>,
    cfg: &EnsembleConfig,
) -> Result<ScoreSet> {
    cfg.validate()?;
    let (k, n) = (preds.num_scouts, preds.rows.len());
    let ctx = "ensemble predictions";
    if k < 2 || preds.actions.len() != k * n * 2 {
        return Err(ScoringError::Shape {
            context: ctx.into(),
            reason: format!(
                "{} values for {k} scouts × {n} rows × 2 (need at least 2 scouts)",
                preds.actions.len()
            ),
        });
    }
    if let Some(bad) = preds.actions.iter().position(|v| !v.is_finite()) {
        let (id, t) = &preds.rows[(bad / 2) % n];
        return Err(ScoringError::NonFinite {
            value: preds.actions[bad] as f64,
            scenario: id.clone(),
            t: Some(*t),
            context: format!("{ctx} (scout {})", bad / 2 / n),
        });
    }
    let membership = match cfg.mode {
        VoteMode::InFold => None,
        VoteMode::OutOfFold => {
            let m = membership.ok_or_else(|| ScoringError::Config {
                field: "ensemble.mode".into(),
                reason: "out_of_fold needs the scouts' training membership".into(),
            })?;
            if m.num_scouts() != k {
                return Err(ScoringError::Shape {
                    context: ctx.into(),
                    reason: format!("{k} scouts predicted, membership lists {}", m.num_scouts()),
                });
            }
            Some(m)
        }
    };
    // Voters per scenario.
    let mut voters: HashMap<&str, Vec<usize>> = HashMap::new();
    let mut fallback = 0usize;
    for (id, _) in keys.iter() {
        let v = match membership {
            None => (0..k).collect(),
            Some(m) => {
                let v = m.out_of_fold(id);
                if v.len() >= cfg.min_voters {
                    v
                } else {
                    match cfg.fallback {
                        VoterFallback::Error => {
                            return Err(ScoringError::TooFewVoters {
                                scenario: id.to_string(),
                                voters: v.len(),
                                required: cfg.min_voters,
                            })
                        }
                        VoterFallback::AllScouts => {
                            fallback += 1;
                            (0..k).collect()
                        }
                    }
                }
            }
        };
        voters.insert(id, v);
    }
    // Disagreement per row, rows checked against the keys.
    let mut timestep = TimestepTable::with_capacity(COMPONENTS.len(), n);
    let mut train_u = Vec::new();
    let mut votes = Vec::with_capacity(k);
    for (i, (id, t)) in preds.rows.iter().enumerate() {
        if !keys.contains(id, *t) {
            return Err(ScoringError::UnknownKey {
                scenario: id.clone(),
                t: Some(*t),
                context: ctx.into(),
            });
        }
        let v = &voters[id.as_str()];
        votes.clear();
        votes.extend(v.iter().map(|&s| preds.get(s, i)));
        let u = disagreement(&votes);
        if keys.get(id).is_some_and(|e| e.train) {
            train_u.push(u);
        }
        timestep.push(id, *t, 0.0, &[u as f32, v.len() as f32]);
    }
    let p = quantile(&train_u, cfg.normalise_quantile).ok_or_else(|| ScoringError::Empty {
        context: ctx.into(),
        what: "the P99 of u over training transitions".into(),
    })?;
    let normalised: Vec<f32> = timestep
        .iter()
        .map(|r| normalise(r.components[0] as f64, p) as f32)
        .collect();
    timestep.scores_mut().copy_from_slice(&normalised);
    let set = ScoreSet {
        kind: ScoreKind::Ensemble,
        config: crate::to_json(cfg)?,
        seed: Some(cfg.split_seed),
        source_fingerprint: keys.fingerprint(),
        derived: serde_json::json!({
            "num_scouts": k,
            "u_normaliser": p,
            "fallback_scenarios": fallback,
        }),
        timestep_components: COMPONENTS.iter().map(|s| s.to_string()).collect(),
        scenario_components: SCENARIO_COMPONENTS.iter().map(|s| s.to_string()).collect(),
        timestep,
        scenario: Vec::new(),
    };
    // Sort and check rows first (duplicates, coverage), then aggregate per scenario.
    let mut set = set.finish_timestep(keys)?;
    set.scenario = scenario_rows(&set, keys, cfg.scenario_quantile);
    set.finish(Some(keys))
}

/// Scenario rows: quantile `q` of each scenario's timestep scores, with mean and max;
/// 0 for a scenario without transitions.
pub(crate) fn scenario_rows(set: &ScoreSet, keys: &TransitionKeys, q: f64) -> Vec<ScenarioRow> {
    let by = set.timestep.scenario_scores();
    keys.iter()
        .map(|(id, _)| {
            let e: Vec<f64> = by
                .get(id)
                .map(|scores| scores.iter().map(|&s| s as f64).collect())
                .unwrap_or_default();
            let max = e.iter().copied().fold(0.0, f64::max);
            ScenarioRow {
                scenario_id: id.to_string(),
                score: clip01(quantile(&e, q).unwrap_or(0.0)) as f32,
                components: vec![crate::stats::mean(&e).unwrap_or(0.0) as f32, max as f32],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::folds::kfold_splits;

    fn keys() -> TransitionKeys {
        let mut k = TransitionKeys::new();
        k.insert("a", true, vec![0, 1]).unwrap();
        k.insert("b", true, vec![5]).unwrap();
        k.insert("c", false, vec![2]).unwrap();
        k
    }

    #[test]
    fn hand_computed_variance() {
        // Accelerations 0, 6, 12 → /12 = 0, 0.5, 1: mean 0.5, unbiased var = (0.25+0+0.25)/2 = 0.25.
        // Curvatures 0, 0, 0.3 → /0.6 = 0, 0, 0.5: mean 1/6, var = ((1/6)²·2 + (1/3)²)/2 = 1/12.
        let u = disagreement(&[[0.0, 0.0], [6.0, 0.0], [12.0, 0.3]]);
        assert!((u - (0.25 + 1.0 / 12.0)).abs() < 1e-7, "{u}");
        assert_eq!(disagreement(&[[1.0, 0.1]]), 0.0);
    }

    #[test]
    fn identical_scouts_disagree_by_zero() {
        let rows: Vec<(String, usize)> = vec![
            ("a".into(), 0),
            ("a".into(), 1),
            ("b".into(), 5),
            ("c".into(), 2),
        ];
        let one = [[1.5f32, 0.02], [-3.0, 0.1], [0.0, 0.0], [5.0, -0.3]];
        let actions: Vec<f32> = (0..5).flat_map(|_| one.iter().flatten().copied()).collect();
        let p = ScoutPredictions {
            rows,
            num_scouts: 5,
            actions,
        };
        let s = score_ensemble(&p, &keys(), None, &EnsembleConfig::default()).unwrap();
        assert!(s
            .timestep
            .iter()
            .all(|r| r.score == 0.0 && r.components[0] == 0.0));
        assert!(s.scenario.iter().all(|r| r.score == 0.0));
    }

    #[test]
    fn normalised_by_train_p99_and_aligned_by_key() {
        // Two scouts; row order shuffled relative to the keys.
        let rows: Vec<(String, usize)> = vec![
            ("c".into(), 2),
            ("b".into(), 5),
            ("a".into(), 1),
            ("a".into(), 0),
        ];
        // Scout 0 predicts zeros; scout 1 predicts acceleration offsets d → u = (d/12)²/2·… :
        // for two votes x, y the unbiased variance is (x − y)²/2.
        let d = [24.0f32, 12.0, 6.0, 0.0];
        let mut actions = vec![0.0f32; 8];
        for di in d {
            actions.extend([di, 0.0]);
        }
        let p = ScoutPredictions {
            rows,
            num_scouts: 2,
            actions,
        };
        let s = score_ensemble(&p, &keys(), None, &EnsembleConfig::default()).unwrap();
        let u = |di: f64| (di / 12.0).powi(2) / 2.0;
        // Training u: a/0 → 0, a/1 → u(6) = 0.125, b/5 → u(12) = 0.5; P99 = 0.125 + 0.98·0.375 = 0.4925.
        let p99 = 0.125 + 0.98 * 0.375;
        let ts = s.timestep_scores();
        assert_eq!(ts[&("a".to_string(), 0)], 0.0);
        assert!((ts[&("a".to_string(), 1)] as f64 - u(6.0) / p99).abs() < 1e-6);
        assert_eq!(ts[&("b".to_string(), 5)], 1.0);
        // The held-out scenario's u(24) = 2 exceeds the training P99: clipped to 1.
        assert_eq!(ts[&("c".to_string(), 2)], 1.0);
        // Scenario a: P99 of [0, 0.2538] = 0.99 · 0.2538.
        let sa = s.scenario_scores()["a"] as f64;
        assert!((sa - 0.99 * u(6.0) / p99).abs() < 1e-6, "{sa}");
    }

    #[test]
    fn out_of_fold_voters_and_errors() {
        let mut keys = TransitionKeys::new();
        let ids: Vec<String> = (0..10).map(|i| format!("s{i}")).collect();
        for id in &ids {
            keys.insert(id, true, vec![0]).unwrap();
        }
        let rows: Vec<(String, usize)> = ids.iter().map(|id| (id.clone(), 0)).collect();
        // K-fold leaves one voter per scenario: an error, or all scouts with the fallback.
        let splits = kfold_splits(&ids, 5, 1).unwrap();
        let m = ScoutMembership::from_splits(&splits);
        // Scout k predicts k·1.2 for every row.
        let actions: Vec<f32> = (0..5)
            .flat_map(|k| (0..10).flat_map(move |_| [k as f32 * 1.2, 0.0]))
            .collect();
        let p = ScoutPredictions {
            rows,
            num_scouts: 5,
            actions,
        };
        let cfg = EnsembleConfig {
            mode: VoteMode::OutOfFold,
            ..Default::default()
        };
        assert!(matches!(
            score_ensemble(&p, &keys, Some(&m), &cfg),
            Err(ScoringError::TooFewVoters {
                voters: 1,
                required: 2,
                ..
            })
        ));
        assert!(score_ensemble(&p, &keys, None, &cfg).is_err());
        let fb = EnsembleConfig {
            fallback: VoterFallback::AllScouts,
            ..cfg.clone()
        };
        let s = score_ensemble(&p, &keys, Some(&m), &fb).unwrap();
        assert_eq!(s.derived["fallback_scenarios"], 10);
        assert!(s.timestep.iter().all(|r| r.components[1] == 5.0));
        // Balanced 60 % subsets: exactly the 2 unseen scouts vote; u = ((k1 − k2)·0.1)²/2.
        let splits = cfg.scout_splits(&ids).unwrap();
        let m = ScoutMembership::from_splits(&splits);
        let s = score_ensemble(&p, &keys, Some(&m), &cfg).unwrap();
        for r in s.timestep.iter() {
            let v = m.out_of_fold(r.scenario_id);
            assert_eq!(v.len(), 2);
            let want = ((v[0] as f64 - v[1] as f64) * 0.1).powi(2) / 2.0;
            assert!((r.components[0] as f64 - want).abs() < 1e-7);
        }
    }

    #[test]
    fn bad_shapes_and_keys_fail() {
        let p = ScoutPredictions {
            rows: vec![("a".into(), 0)],
            num_scouts: 2,
            actions: vec![0.0; 3],
        };
        assert!(matches!(
            score_ensemble(&p, &keys(), None, &EnsembleConfig::default()),
            Err(ScoringError::Shape { .. })
        ));
        let p = ScoutPredictions {
            rows: vec![
                ("a".into(), 0),
                ("a".into(), 0),
                ("a".into(), 1),
                ("b".into(), 5),
                ("c".into(), 2),
            ],
            num_scouts: 2,
            actions: vec![0.0; 20],
        };
        assert!(matches!(
            score_ensemble(&p, &keys(), None, &EnsembleConfig::default()),
            Err(ScoringError::DuplicateKey { .. })
        ));
        let p = ScoutPredictions {
            rows: vec![("a".into(), 0), ("a".into(), 1), ("b".into(), 5)],
            num_scouts: 2,
            actions: vec![0.0; 12],
        };
        assert!(matches!(
            score_ensemble(&p, &keys(), None, &EnsembleConfig::default()),
            Err(ScoringError::MissingKeys { .. })
        ));
    }
}
