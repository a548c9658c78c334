//! The keys scores attach to: (scenario id, timestep t) for the transition t → t+1, and
//! scenario ids, with each scenario's training flag. Built from a transition store or from
//! scenarios; every score file is checked against it (unknown, duplicate and missing keys
//! are errors), and its fingerprint is written into every score file's header.
//!
//! Iteration is in sorted scenario-id order, then ascending t, whatever order the input
//! came in, so no score ever depends on file or scenario order.

use std::collections::BTreeMap;

use features::sampler::{ScenarioScores, TimestepScores};
use features::store::manifest::fnv1a64;
use features::store::Dataset;
use womd::Scenario;

use crate::error::{Result, ScoringError};

/// One scenario's entry: training flag and transition steps (ascending, unique).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyEntry {
    /// Whether the scenario belongs to the training split.
    pub train: bool,
    /// The steps t of its transitions t → t+1.
    pub steps: Vec<usize>,
}

/// The set of transitions (and scenarios) that scores must cover exactly.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TransitionKeys {
    entries: BTreeMap<String, KeyEntry>,
}

/// The SDC's transition steps: t where the SDC is valid at t and t+1 (method §5).
pub fn sdc_transition_steps(scenario: &Scenario) -> Result<Vec<usize>> {
    let o = &scenario.objects;
    if scenario.sdc_index >= o.num_objects || o.valid.len() != o.num_objects * o.num_steps {
        return Err(ScoringError::MalformedScenario {
            scenario: scenario.id.clone(),
            reason: format!(
                "sdc_index {} of {} objects, {} valid flags for {} steps",
                scenario.sdc_index,
                o.num_objects,
                o.valid.len(),
                o.num_steps
            ),
        });
    }
    let row = &o.valid[o.idx(scenario.sdc_index, 0)..o.idx(scenario.sdc_index, 0) + o.num_steps];
    Ok((0..o.num_steps.saturating_sub(1))
        .filter(|&t| row[t] && row[t + 1])
        .collect())
}

impl TransitionKeys {
    /// An empty key set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a scenario; a second entry with the same id is an error.
    pub fn insert(&mut self, id: &str, train: bool, mut steps: Vec<usize>) -> Result<()> {
        steps.sort_unstable();
        if let Some(w) = steps.windows(2).find(|w| w[0] == w[1]) {
            return Err(ScoringError::DuplicateKey {
                scenario: id.to_string(),
                t: w[0],
                context: "transition keys".into(),
            });
        }
        if self.entries.contains_key(id) {
            return Err(ScoringError::DuplicateScenario {
                scenario: id.to_string(),
                context: "transition keys".into(),
            });
        }
        self.entries
            .insert(id.to_string(), KeyEntry { train, steps });
        Ok(())
    }

    /// The transitions of a store, with its training flags.
    pub fn from_dataset(ds: &Dataset) -> Result<Self> {
        Self::from_dataset_where(ds, |_| true)
    }

    /// The transitions of the store's scenarios whose id `keep` accepts.
    pub fn from_dataset_where(ds: &Dataset, keep: impl Fn(&str) -> bool) -> Result<Self> {
        let mut keys = Self::new();
        for e in ds.scenarios().iter().filter(|e| keep(&e.id)) {
            let steps = e
                .transitions
                .clone()
                .map(|i| ds.transition_step(i))
                .collect();
            keys.insert(&e.id, e.train, steps)?;
        }
        Ok(keys)
    }

    /// The transitions of scenarios (SDC valid at t and t+1); `is_train` gives the flag.
    pub fn from_scenarios<'a, I, F>(scenarios: I, is_train: F) -> Result<Self>
    where
        I: IntoIterator<Item = &'a Scenario>,
        F: Fn(&str) -> bool,
    {
        let mut keys = Self::new();
        for s in scenarios {
            keys.insert(&s.id, is_train(&s.id), sdc_transition_steps(s)?)?;
        }
        Ok(keys)
    }

    /// Number of scenarios.
    pub fn num_scenarios(&self) -> usize {
        self.entries.len()
    }
    /// Number of transitions.
    pub fn num_transitions(&self) -> usize {
        self.entries.values().map(|e| e.steps.len()).sum()
    }
    /// The entry of scenario `id`.
    pub fn get(&self, id: &str) -> Option<&KeyEntry> {
        self.entries.get(id)
    }
    /// Whether (id, t) is a transition.
    pub fn contains(&self, id: &str, t: usize) -> bool {
        self.entries
            .get(id)
            .is_some_and(|e| e.steps.binary_search(&t).is_ok())
    }
    /// Scenarios in sorted id order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &KeyEntry)> {
        self.entries.iter().map(|(k, v)| (k.as_str(), v))
    }
    /// All transitions in sorted (id, t) order, with the training flag.
    pub fn transitions(&self) -> impl Iterator<Item = (&str, usize, bool)> {
        self.entries
            .iter()
            .flat_map(|(id, e)| e.steps.iter().map(move |&t| (id.as_str(), t, e.train)))
    }
    /// Sorted ids of the training scenarios.
    pub fn train_ids(&self) -> Vec<String> {
        self.iter()
            .filter(|(_, e)| e.train)
            .map(|(id, _)| id.to_string())
            .collect()
    }

    /// FNV-1a 64 over the sorted (id, train flag, steps): equal for equal key sets whatever
    /// their source (store or scenarios), so files scored from either can be combined.
    pub fn fingerprint(&self) -> String {
        let mut bytes = Vec::new();
        for (id, e) in &self.entries {
            bytes.extend_from_slice(&(id.len() as u64).to_le_bytes());
            bytes.extend_from_slice(id.as_bytes());
            bytes.push(e.train as u8);
            bytes.extend_from_slice(&(e.steps.len() as u64).to_le_bytes());
            for t in &e.steps {
                bytes.extend_from_slice(&(*t as u32).to_le_bytes());
            }
        }
        format!("{:016x}", fnv1a64(&bytes))
    }

    /// Checks that timestep scores cover exactly these transitions: every key is known
    /// and every transition has a score.
    pub fn check_timestep(&self, scores: &TimestepScores, context: &str) -> Result<()> {
        for (id, t) in scores.keys() {
            if !self.contains(id, *t) {
                return Err(ScoringError::UnknownKey {
                    scenario: id.clone(),
                    t: Some(*t),
                    context: context.to_string(),
                });
            }
        }
        let mut missing = self
            .transitions()
            .filter(|(id, t, _)| !scores.contains_key(&(id.to_string(), *t)));
        if let Some((id, t, _)) = missing.next() {
            return Err(ScoringError::MissingKeys {
                count: 1 + missing.count(),
                scenario: id.to_string(),
                t: Some(t),
                context: context.to_string(),
            });
        }
        Ok(())
    }

    /// [`TransitionKeys::check_timestep`] for rows already sorted by (id, t) and free of
    /// duplicates, in one allocation-free pass alongside the keys.
    pub fn check_sorted_timestep<'a, I>(&self, rows: I, context: &str) -> Result<()>
    where
        I: IntoIterator<Item = (&'a str, usize)>,
    {
        let mut want = self.transitions().map(|(id, t, _)| (id, t)).peekable();
        let mut missing: Option<((String, usize), usize)> = None;
        for row in rows {
            while let Some(w) = want.peek().copied().filter(|w| *w < row) {
                missing.get_or_insert(((w.0.to_string(), w.1), 0)).1 += 1;
                want.next();
            }
            if want.peek() == Some(&row) {
                want.next();
            } else {
                return Err(ScoringError::UnknownKey {
                    scenario: row.0.to_string(),
                    t: Some(row.1),
                    context: context.to_string(),
                });
            }
        }
        for w in want {
            missing.get_or_insert(((w.0.to_string(), w.1), 0)).1 += 1;
        }
        match missing {
            None => Ok(()),
            Some(((scenario, t), count)) => Err(ScoringError::MissingKeys {
                count,
                scenario,
                t: Some(t),
                context: context.to_string(),
            }),
        }
    }

    /// [`TransitionKeys::check_scenario`] for sorted, duplicate-free scenario ids.
    pub fn check_sorted_scenarios<'a, I>(&self, ids: I, context: &str) -> Result<()>
    where
        I: IntoIterator<Item = &'a str>,
    {
        let mut want = self.entries.keys().map(String::as_str).peekable();
        let mut missing: Option<(String, usize)> = None;
        for id in ids {
            while let Some(w) = want.peek().copied().filter(|w| *w < id) {
                missing.get_or_insert((w.to_string(), 0)).1 += 1;
                want.next();
            }
            if want.peek() == Some(&id) {
                want.next();
            } else {
                return Err(ScoringError::UnknownKey {
                    scenario: id.to_string(),
                    t: None,
                    context: context.to_string(),
                });
            }
        }
        for w in want {
            missing.get_or_insert((w.to_string(), 0)).1 += 1;
        }
        match missing {
            None => Ok(()),
            Some((scenario, count)) => Err(ScoringError::MissingKeys {
                count,
                scenario,
                t: None,
                context: context.to_string(),
            }),
        }
    }

    /// Checks that scenario scores cover exactly these scenarios.
    pub fn check_scenario(&self, scores: &ScenarioScores, context: &str) -> Result<()> {
        for id in scores.keys() {
            if !self.entries.contains_key(id) {
                return Err(ScoringError::UnknownKey {
                    scenario: id.clone(),
                    t: None,
                    context: context.to_string(),
                });
            }
        }
        let mut missing = self.entries.keys().filter(|id| !scores.contains_key(*id));
        if let Some(id) = missing.next() {
            return Err(ScoringError::MissingKeys {
                count: 1 + missing.count(),
                scenario: id.clone(),
                t: None,
                context: context.to_string(),
            });
        }
        Ok(())
    }
}

/// The (scenario id, t) of every transition of a store in its global numbering, for
/// pairing per-transition arrays (e.g. scout predictions made in store order) with keys.
pub fn dataset_row_keys(ds: &Dataset) -> Result<Vec<(String, usize)>> {
    let mut rows = Vec::with_capacity(ds.num_transitions());
    for e in ds.scenarios() {
        for i in e.transitions.clone() {
            rows.push((e.id.clone(), ds.transition_step(i)));
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_independent_fingerprint_and_checks() {
        let mut a = TransitionKeys::new();
        a.insert("b", true, vec![3, 1, 2]).unwrap();
        a.insert("a", false, vec![0]).unwrap();
        let mut b = TransitionKeys::new();
        b.insert("a", false, vec![0]).unwrap();
        b.insert("b", true, vec![1, 2, 3]).unwrap();
        assert_eq!(a.fingerprint(), b.fingerprint());
        assert_eq!(a.num_transitions(), 4);
        let order: Vec<_> = a
            .transitions()
            .map(|(id, t, _)| (id.to_string(), t))
            .collect();
        assert_eq!(
            order,
            vec![
                ("a".into(), 0),
                ("b".into(), 1),
                ("b".into(), 2),
                ("b".into(), 3)
            ]
        );
        assert!(matches!(
            a.insert("a", true, vec![]),
            Err(ScoringError::DuplicateScenario { .. })
        ));
        assert!(matches!(
            TransitionKeys::new().insert("x", true, vec![1, 1]),
            Err(ScoringError::DuplicateKey { .. })
        ));

        let mut s: TimestepScores = order.iter().map(|k| (k.clone(), 0.5)).collect();
        a.check_timestep(&s, "t").unwrap();
        s.insert(("b".into(), 9), 0.1);
        assert!(matches!(
            a.check_timestep(&s, "t"),
            Err(ScoringError::UnknownKey { t: Some(9), .. })
        ));
        s.remove(&("b".to_string(), 9));
        s.remove(&("b".to_string(), 2));
        assert!(matches!(
            a.check_timestep(&s, "t"),
            Err(ScoringError::MissingKeys {
                count: 1,
                t: Some(2),
                ..
            })
        ));
        let mut sc: ScenarioScores = [("a".to_string(), 0.1)].into_iter().collect();
        assert!(matches!(
            a.check_scenario(&sc, "s"),
            Err(ScoringError::MissingKeys { .. })
        ));
        sc.insert("b".into(), 0.2);
        a.check_scenario(&sc, "s").unwrap();
        let rows = [("a", 0), ("b", 1), ("b", 3)];
        assert!(matches!(
            a.check_sorted_timestep(rows, "t"),
            Err(ScoringError::MissingKeys {
                count: 1,
                t: Some(2),
                ..
            })
        ));
        let rows = [("a", 0), ("b", 1), ("b", 2), ("b", 3), ("c", 0)];
        assert!(matches!(
            a.check_sorted_timestep(rows, "t"),
            Err(ScoringError::UnknownKey { t: Some(0), .. })
        ));
        a.check_sorted_timestep([("a", 0), ("b", 1), ("b", 2), ("b", 3)], "t")
            .unwrap();
        a.check_sorted_scenarios(["a", "b"], "s").unwrap();
        assert!(a.check_sorted_scenarios(["b"], "s").is_err());
        assert!(a.check_sorted_scenarios(["a", "ab", "b"], "s").is_err());
        sc.insert("zz".into(), 0.2);
        assert!(matches!(
            a.check_scenario(&sc, "s"),
            Err(ScoringError::UnknownKey { .. })
        ));
    }
}
