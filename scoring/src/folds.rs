//! Which scout trains on which scenarios (method §6.3): the K-fold split by scenario id
//! (in-fold scoring, the study's way) and random 60 % subsets (out-of-fold scoring).
//! Deterministic for a seed: ids are sorted first, then drawn with `ChaCha8Rng`.

use std::collections::HashSet;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, ScoringError};

/// One scout's scenarios: it trains on `train` and picks its checkpoint on `validation`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScoutSplit {
    /// Sorted ids.
    pub train: Vec<String>,
    /// Sorted ids (the training scenarios it does not train on).
    pub validation: Vec<String>,
}

fn sorted_unique(ids: &[String]) -> Result<Vec<String>> {
    let mut v = ids.to_vec();
    v.sort();
    if let Some(w) = v.windows(2).find(|w| w[0] == w[1]) {
        return Err(ScoringError::DuplicateScenario {
            scenario: w[0].clone(),
            context: "scout split input".into(),
        });
    }
    Ok(v)
}

fn config_err(field: &str, reason: String) -> ScoringError {
    ScoringError::Config {
        field: format!("ensemble.{field}"),
        reason,
    }
}

/// K-fold by scenario: sort the ids, shuffle them with `ChaCha8Rng::seed_from_u64(seed)`,
/// put shuffled position p in fold p mod k; scout j trains on every fold but j (≈ 80 % for
/// k = 5) and validates on fold j. Needs 2 ≤ k ≤ number of ids.
pub fn kfold_splits(ids: &[String], k: usize, seed: u64) -> Result<Vec<ScoutSplit>> {
    let ids = sorted_unique(ids)?;
    if k < 2 || k > ids.len() {
        return Err(config_err(
            "num_scouts",
            format!(
                "k-fold needs 2 <= k <= {} scenarios, got k = {k}",
                ids.len()
            ),
        ));
    }
    let mut order = ids.clone();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut splits = vec![
        ScoutSplit {
            train: Vec::new(),
            validation: Vec::new()
        };
        k
    ];
    for (p, id) in order.iter().enumerate() {
        for (j, s) in splits.iter_mut().enumerate() {
            if p % k == j {
                s.validation.push(id.clone());
            } else {
                s.train.push(id.clone());
            }
        }
    }
    for s in &mut splits {
        s.train.sort();
        s.validation.sort();
    }
    Ok(splits)
}

/// How the random subsets are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubsetMethod {
    /// Each scenario is given to exactly round(fraction·k) scouts chosen at random, so
    /// each scout sees ≈ fraction of the scenarios and every scenario has exactly
    /// k − round(fraction·k) out-of-fold voters (2 for k = 5, 60 %). The default.
    Balanced,
    /// Each scout draws its own round(fraction·n) scenarios independently (the literal
    /// reading); some scenarios then have fewer than 2 out-of-fold voters (≈ 34 % for
    /// k = 5, 60 %), which the voter rule must handle.
    Independent,
}

/// K scouts on random subsets of about `fraction` of the ids (method §6.3's out-of-fold option).
pub fn random_subset_splits(
    ids: &[String],
    k: usize,
    fraction: f64,
    seed: u64,
    method: SubsetMethod,
) -> Result<Vec<ScoutSplit>> {
    let ids = sorted_unique(ids)?;
    if k < 2 {
        return Err(config_err("num_scouts", format!("needs k >= 2, got {k}")));
    }
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(config_err(
            "train_fraction",
            format!("{fraction} outside (0, 1)"),
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut train: Vec<HashSet<usize>> = vec![HashSet::new(); k];
    match method {
        SubsetMethod::Balanced => {
            let m = (fraction * k as f64).round() as usize;
            if m == 0 || m >= k {
                return Err(config_err(
                    "train_fraction",
                    format!("round({fraction} · {k}) = {m} scouts per scenario; need 1..{k}"),
                ));
            }
            let scouts: Vec<usize> = (0..k).collect();
            for i in 0..ids.len() {
                for &j in scouts.choose_multiple(&mut rng, m) {
                    train[j].insert(i);
                }
            }
        }
        SubsetMethod::Independent => {
            let n_train = ((fraction * ids.len() as f64).round() as usize).clamp(1, ids.len());
            let all: Vec<usize> = (0..ids.len()).collect();
            for t in train.iter_mut() {
                t.extend(all.choose_multiple(&mut rng, n_train).copied());
            }
        }
    }
    Ok(train
        .into_iter()
        .map(|set| {
            let (mut tr, mut va) = (Vec::new(), Vec::new());
            for (i, id) in ids.iter().enumerate() {
                if set.contains(&i) {
                    tr.push(id.clone());
                } else {
                    va.push(id.clone());
                }
            }
            tr.sort();
            va.sort();
            ScoutSplit {
                train: tr,
                validation: va,
            }
        })
        .collect())
}

/// Which scouts saw which scenario in training (the "who may vote" table).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScoutMembership {
    trained_on: Vec<HashSet<String>>,
}

impl ScoutMembership {
    /// From the scouts' splits, in scout order.
    pub fn from_splits(splits: &[ScoutSplit]) -> Self {
        Self {
            trained_on: splits
                .iter()
                .map(|s| s.train.iter().cloned().collect())
                .collect(),
        }
    }
    /// Number of scouts.
    pub fn num_scouts(&self) -> usize {
        self.trained_on.len()
    }
    /// Whether scout `k` trained on scenario `id`.
    pub fn saw(&self, k: usize, id: &str) -> bool {
        self.trained_on.get(k).is_some_and(|s| s.contains(id))
    }
    /// The scouts that did not train on `id` (all of them for held-out scenarios).
    pub fn out_of_fold(&self, id: &str) -> Vec<usize> {
        (0..self.trained_on.len())
            .filter(|&k| !self.trained_on[k].contains(id))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("s{i:03}")).collect()
    }

    #[test]
    fn kfold_partitions_and_is_deterministic_and_order_free() {
        let a = kfold_splits(&ids(103), 5, 42).unwrap();
        let mut rev = ids(103);
        rev.reverse();
        assert_eq!(a, kfold_splits(&rev, 5, 42).unwrap());
        assert_ne!(a, kfold_splits(&ids(103), 5, 43).unwrap());
        // Validation folds partition the ids; each scout trains on the rest (≈ 80 %).
        let mut all: Vec<String> = a.iter().flat_map(|s| s.validation.clone()).collect();
        all.sort();
        assert_eq!(all, ids(103));
        for s in &a {
            assert!(s.validation.len() == 20 || s.validation.len() == 21);
            assert_eq!(s.train.len() + s.validation.len(), 103);
            assert!(s.train.iter().all(|id| !s.validation.contains(id)));
        }
        // In-fold: exactly one out-of-fold scout per training scenario.
        let m = ScoutMembership::from_splits(&a);
        assert!(ids(103).iter().all(|id| m.out_of_fold(id).len() == 1));
        assert_eq!(m.out_of_fold("held-out").len(), 5);
        assert!(kfold_splits(&ids(3), 5, 0).is_err());
        let mut dup = ids(10);
        dup.push("s001".into());
        assert!(matches!(
            kfold_splits(&dup, 5, 0),
            Err(ScoringError::DuplicateScenario { .. })
        ));
    }

    #[test]
    fn balanced_subsets_give_every_scenario_two_voters() {
        let s = random_subset_splits(&ids(500), 5, 0.6, 7, SubsetMethod::Balanced).unwrap();
        let m = ScoutMembership::from_splits(&s);
        for id in ids(500) {
            assert_eq!(m.out_of_fold(&id).len(), 2, "{id}");
        }
        for sp in &s {
            let share = sp.train.len() as f64 / 500.0;
            assert!((share - 0.6).abs() < 0.08, "share {share}");
        }
        assert_eq!(
            s,
            random_subset_splits(&ids(500), 5, 0.6, 7, SubsetMethod::Balanced).unwrap()
        );
    }

    #[test]
    fn independent_subsets_are_exactly_sixty_percent() {
        let s = random_subset_splits(&ids(500), 5, 0.6, 7, SubsetMethod::Independent).unwrap();
        assert!(s.iter().all(|sp| sp.train.len() == 300));
        let m = ScoutMembership::from_splits(&s);
        let few = ids(500)
            .iter()
            .filter(|id| m.out_of_fold(id).len() < 2)
            .count();
        // Binomial: P(at most 1 of 5 unseen) = 0.6^5 + 5·0.6^4·0.4 ≈ 0.337.
        assert!((100..240).contains(&few), "{few}");
    }
}
