//! Evaluation strata: which scenarios hold a critical situation ("event") and which are
//! mundane, and how common each stratum is in the corpus the agents are meant for.
//!
//! On the synthetic corpus the strata come from the generator's labels (`events.csv`,
//! which training never reads); on real WOMD from a criticality score computed on the
//! evaluation scenarios with a scorer fitted on training scenarios (top decile "critical").
//! Totals over strata are weighted by the corpus prevalence, not by the evaluation set's
//! shares, so an evaluation set that over-samples events still estimates the corpus rate.

use std::collections::HashMap;

/// One scenario's labels, as written to `episodes.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioLabel {
    /// Index into [`Strata::names`].
    pub stratum: usize,
    /// The event label (synthetic corpus), empty when unknown.
    pub event: String,
    /// The map family (synthetic corpus), empty when unknown.
    pub map_family: String,
}

/// The strata of an evaluation set.
#[derive(Debug, Clone, PartialEq)]
pub struct Strata {
    /// Stratum names, in table order.
    pub names: Vec<String>,
    /// Prevalence of each stratum in the corpus (sums to 1).
    pub prevalence: Vec<f64>,
    /// Where the strata come from, for the report.
    pub source: String,
    labels: HashMap<String, ScenarioLabel>,
}

/// Name of the single stratum of an unstratified evaluation.
pub const ALL_STRATUM: &str = "all";
/// Name of the stratum of scenarios that hold a critical situation.
pub const EVENT_STRATUM: &str = "event";
/// Name of the stratum of the other scenarios.
pub const MUNDANE_STRATUM: &str = "mundane";
/// The name of the prevalence-weighted total over strata in tables.
pub const TOTAL: &str = "total";

impl Strata {
    /// One stratum holding every scenario.
    pub fn single() -> Self {
        Self {
            names: vec![ALL_STRATUM.to_string()],
            prevalence: vec![1.0],
            source: "none (one stratum)".into(),
            labels: HashMap::new(),
        }
    }

    /// Event / mundane strata from per-scenario labels (`(id, event, map_family)`, event
    /// `none` for mundane) with the event prevalence of the corpus the agents are meant for.
    pub fn from_events<'a>(
        labels: impl IntoIterator<Item = (&'a str, &'a str, &'a str)>,
        event_prevalence: f64,
        source: &str,
    ) -> Self {
        let labels = labels
            .into_iter()
            .map(|(id, event, family)| {
                let stratum = usize::from(event == "none" || event.is_empty());
                let label = ScenarioLabel {
                    stratum,
                    event: event.to_string(),
                    map_family: family.to_string(),
                };
                (id.to_string(), label)
            })
            .collect();
        let p = event_prevalence.clamp(0.0, 1.0);
        Self {
            names: vec![EVENT_STRATUM.to_string(), MUNDANE_STRATUM.to_string()],
            prevalence: vec![p, 1.0 - p],
            source: source.to_string(),
            labels,
        }
    }

    /// Critical / mundane strata from a scenario score: the scenarios whose score is at or
    /// above `threshold` (the top-decile cut of the training scenarios' scores) are critical;
    /// `prevalence` is the share of training scenarios above it (0.1 by construction).
    pub fn from_scores<'a>(
        scores: impl IntoIterator<Item = (&'a str, f64)>,
        threshold: f64,
        prevalence: f64,
        source: &str,
    ) -> Self {
        let labels = scores
            .into_iter()
            .map(|(id, s)| {
                let label = ScenarioLabel {
                    stratum: usize::from(s < threshold),
                    event: String::new(),
                    map_family: String::new(),
                };
                (id.to_string(), label)
            })
            .collect();
        Self {
            names: vec![EVENT_STRATUM.to_string(), MUNDANE_STRATUM.to_string()],
            prevalence: vec![prevalence, 1.0 - prevalence],
            source: source.to_string(),
            labels,
        }
    }

    /// Critical / mundane strata of evaluation scenarios by a criticality score, with the cut
    /// fitted on training scenarios only: the `top_share` quantile of `train` (e.g. the top
    /// decile); the prevalence is the share of training scenarios at or above the cut. One
    /// stratum when there is no training score.
    pub fn from_training_cut<'a>(
        train: &[f64],
        eval: impl IntoIterator<Item = (&'a str, f64)>,
        top_share: f64,
        score_name: &str,
    ) -> Self {
        let mut sorted: Vec<f64> = train.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let Some(cut) = crate::aggregate::quantile(&sorted, 1.0 - top_share) else {
            return Self::single();
        };
        let prevalence = sorted.iter().filter(|&&v| v >= cut).count() as f64 / sorted.len() as f64;
        let source = format!(
            "{score_name} of each evaluation scenario against the top-{:.0} % cut {cut:.4} of {} training \
             scenarios ({:.1} % of them at or above it)",
            100.0 * top_share,
            sorted.len(),
            100.0 * prevalence
        );
        Self::from_scores(eval, cut, prevalence, &source)
    }

    /// The stratum of a scenario: its label's, or the last stratum (mundane) when the
    /// scenario is unlabelled; 0 when there is a single stratum.
    pub fn stratum_of(&self, id: &str) -> usize {
        match self.labels.get(id) {
            Some(l) => l.stratum,
            None => self.names.len() - 1,
        }
    }

    /// The labels of a scenario, when known.
    pub fn label(&self, id: &str) -> Option<&ScenarioLabel> {
        self.labels.get(id)
    }

    /// Number of strata.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there is no stratum (never: [`Strata::single`] has one).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Whether the evaluation is split into more than one stratum.
    pub fn is_stratified(&self) -> bool {
        self.names.len() > 1
    }

    /// The name of stratum slot `slot` of a table: 0 = the weighted total, k = stratum k−1.
    /// A single-stratum evaluation has only the total.
    pub fn slot_name(&self, slot: usize) -> &str {
        if slot == 0 {
            if self.is_stratified() {
                TOTAL
            } else {
                ALL_STRATUM
            }
        } else {
            &self.names[slot - 1]
        }
    }

    /// Slots of a table: the total, then each stratum when stratified.
    pub fn slots(&self) -> usize {
        if self.is_stratified() {
            1 + self.names.len()
        } else {
            1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_split_into_two_strata() {
        let s = Strata::from_events(
            [("a", "cut_in", "merge"), ("b", "none", "straight")],
            0.08,
            "labels",
        );
        assert_eq!(s.stratum_of("a"), 0);
        assert_eq!(s.stratum_of("b"), 1);
        assert_eq!(s.stratum_of("unknown"), 1);
        assert_eq!(s.prevalence, vec![0.08, 0.92]);
        assert_eq!(s.slots(), 3);
        assert_eq!(s.slot_name(0), TOTAL);
        assert_eq!(s.slot_name(1), EVENT_STRATUM);
        assert_eq!(s.label("a").unwrap().map_family, "merge");
        let one = Strata::single();
        assert_eq!(
            (one.slots(), one.slot_name(0), one.stratum_of("x")),
            (1, "all", 0)
        );
    }

    #[test]
    fn the_cut_comes_from_training_scores_only() {
        // Training scores 0.0, 0.1, …, 0.9: the 0.9 quantile is 0.81 (linear), one of ten
        // training scenarios lies above it.
        let train: Vec<f64> = (0..10).map(|k| k as f64 / 10.0).collect();
        let s = Strata::from_training_cut(&train, [("hi", 0.85), ("lo", 0.8)], 0.1, "score");
        assert_eq!((s.stratum_of("hi"), s.stratum_of("lo")), (0, 1));
        assert!((s.prevalence[0] - 0.1).abs() < 1e-12);
        assert!(s.source.contains("10 training scenarios"), "{}", s.source);
        assert_eq!(
            Strata::from_training_cut(&[], [("x", 1.0)], 0.1, "s").slots(),
            1
        );
    }

    #[test]
    fn scores_cut_at_the_threshold() {
        let s = Strata::from_scores([("a", 0.9), ("b", 0.1), ("c", 0.5)], 0.5, 0.1, "score");
        assert_eq!(
            (s.stratum_of("a"), s.stratum_of("b"), s.stratum_of("c")),
            (0, 1, 0)
        );
    }
}
