//! Timestep rows stored by column: a run of consecutive rows shares one scenario id, and
//! t, score and components are flat arrays. A transition costs 8 + 4·width bytes instead
//! of a row with its own id string and component vector (≈ 128 bytes), which is what lets
//! the score stage hold four families over a full corpus.

use std::collections::HashMap;
use std::ops::Range;

/// One timestep row, borrowed from a [`TimestepTable`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimestepRow<'a> {
    /// The transition's scenario.
    pub scenario_id: &'a str,
    /// The transition's step: the transition t → t+1.
    pub t: usize,
    /// The criticality score, in [0, 1] once the set is finished.
    pub score: f32,
    /// Values named by the set's timestep components.
    pub components: &'a [f32],
}

/// Timestep rows with `width` components each, in insertion order until sorted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimestepTable {
    width: usize,
    /// (scenario id, first row) of each run of consecutive rows of one scenario.
    runs: Vec<(String, usize)>,
    t: Vec<u32>,
    score: Vec<f32>,
    components: Vec<f32>,
}

impl TimestepTable {
    /// An empty table of rows with `width` components.
    pub fn new(width: usize) -> Self {
        Self {
            width,
            ..Self::default()
        }
    }

    /// An empty table with room for `rows` rows.
    pub fn with_capacity(width: usize, rows: usize) -> Self {
        Self {
            width,
            runs: Vec::new(),
            t: Vec::with_capacity(rows),
            score: Vec::with_capacity(rows),
            components: Vec::with_capacity(rows * width),
        }
    }

    /// Components per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Appends a row. Panics when `components` does not have the table's width or `t`
    /// exceeds `u32` (both are the caller's invariants: file readers check them first).
    pub fn push(&mut self, scenario_id: &str, t: usize, score: f32, components: &[f32]) {
        assert_eq!(
            components.len(),
            self.width,
            "a timestep row of {scenario_id} with {} components in a table of {}",
            components.len(),
            self.width
        );
        let t = u32::try_from(t).expect("a timestep beyond u32");
        if self.runs.last().is_none_or(|(id, _)| id != scenario_id) {
            self.runs.push((scenario_id.to_string(), self.t.len()));
        }
        self.t.push(t);
        self.score.push(score);
        self.components.extend_from_slice(components);
    }

    /// Appends every row of `other` (of the same width; panics otherwise).
    pub fn append(&mut self, other: TimestepTable) {
        assert_eq!(other.width, self.width, "appending tables of other widths");
        let offset = self.t.len();
        let mut runs = other.runs.into_iter();
        if let (Some((first, _)), Some((last, _))) = (runs.as_slice().first(), self.runs.last()) {
            if first == last {
                runs.next();
            }
        }
        self.runs
            .extend(runs.map(|(id, start)| (id, start + offset)));
        self.t.extend(other.t);
        self.score.extend(other.score);
        self.components.extend(other.components);
    }

    fn row<'a>(&'a self, scenario_id: &'a str, i: usize) -> TimestepRow<'a> {
        TimestepRow {
            scenario_id,
            t: self.t[i] as usize,
            score: self.score[i],
            components: &self.components[i * self.width..(i + 1) * self.width],
        }
    }

    /// Rows `[start, end)` of each run, with its scenario id.
    fn run_ranges(&self) -> impl Iterator<Item = (&str, Range<usize>)> + '_ {
        self.runs.iter().enumerate().map(|(k, (id, start))| {
            let end = self.runs.get(k + 1).map_or(self.t.len(), |r| r.1);
            (id.as_str(), *start..end)
        })
    }

    /// Every row, in order.
    pub fn iter(&self) -> impl Iterator<Item = TimestepRow<'_>> + '_ {
        self.run_ranges()
            .flat_map(move |(id, range)| range.map(move |i| self.row(id, i)))
    }

    /// The rows' keys (scenario id, t), in order.
    pub fn keys(&self) -> impl Iterator<Item = (&str, usize)> + '_ {
        self.iter().map(|r| (r.scenario_id, r.t))
    }

    /// The scores, in row order.
    pub fn scores(&self) -> &[f32] {
        &self.score
    }

    /// The scores, in row order, to rewrite in place.
    pub fn scores_mut(&mut self) -> &mut [f32] {
        &mut self.score
    }

    /// Each scenario's scores in t order (rows must be sorted, as
    /// [`TimestepTable::sort`] leaves them, so each scenario is one run).
    pub fn scenario_scores(&self) -> HashMap<&str, &[f32]> {
        self.run_ranges()
            .map(|(id, range)| (id, &self.score[range]))
            .collect()
    }

    /// Whether both tables hold the same keys in the same order.
    pub fn same_keys(&self, other: &TimestepTable) -> bool {
        self.runs == other.runs && self.t == other.t
    }

    fn is_sorted(&self) -> bool {
        self.runs.windows(2).all(|w| w[0].0 < w[1].0)
            && self
                .run_ranges()
                .all(|(_, r)| self.t[r].windows(2).all(|w| w[0] <= w[1]))
    }

    /// Sorts the rows by (scenario id, t), keeping rows of equal keys in their order.
    pub fn sort(&mut self) {
        if self.is_sorted() {
            return;
        }
        assert!(
            u32::try_from(self.t.len()).is_ok(),
            "a table of more than u32::MAX rows"
        );
        let run_of: Vec<u32> = self
            .run_ranges()
            .enumerate()
            .flat_map(|(k, (_, r))| r.map(move |_| k as u32))
            .collect();
        let mut order: Vec<u32> = (0..self.t.len() as u32).collect();
        order.sort_by(|&a, &b| {
            let (a, b) = (a as usize, b as usize);
            let id = |i: usize| self.runs[run_of[i] as usize].0.as_str();
            (id(a), self.t[a]).cmp(&(id(b), self.t[b]))
        });
        let mut sorted = TimestepTable::with_capacity(self.width, self.t.len());
        for &i in &order {
            let i = i as usize;
            let id = &self.runs[run_of[i] as usize].0;
            let r = self.row(id, i);
            sorted.push(r.scenario_id, r.t, r.score, r.components);
        }
        *self = sorted;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &[(&str, usize, f32)]) -> TimestepTable {
        let mut t = TimestepTable::new(1);
        for &(id, step, s) in rows {
            t.push(id, step, s, &[s * 10.0]);
        }
        t
    }

    fn owned(t: &TimestepTable) -> Vec<(String, usize, f32, Vec<f32>)> {
        t.iter()
            .map(|r| (r.scenario_id.into(), r.t, r.score, r.components.to_vec()))
            .collect()
    }

    #[test]
    fn rows_come_back_as_pushed() {
        let t = table(&[("b", 3, 0.5), ("b", 1, 0.25), ("a", 0, 1.0), ("b", 2, 0.0)]);
        assert_eq!(t.len(), 4);
        assert_eq!(t.runs.len(), 3, "b, a, b: three runs");
        let got = owned(&t);
        assert_eq!(got[0], ("b".into(), 3, 0.5, vec![5.0]));
        assert_eq!(got[3], ("b".into(), 2, 0.0, vec![0.0]));
        let row = |i: usize| t.iter().nth(i).unwrap();
        assert_eq!(row(2).scenario_id, "a");
        assert_eq!(row(3).t, 2);
        assert_eq!(row(0).components, &[5.0]);
    }

    #[test]
    fn sort_orders_by_id_then_t_and_merges_runs() {
        let mut t = table(&[("b", 3, 0.5), ("b", 1, 0.25), ("a", 0, 1.0), ("b", 2, 0.0)]);
        t.sort();
        let keys: Vec<(&str, usize)> = t.keys().collect();
        assert_eq!(keys, [("a", 0), ("b", 1), ("b", 2), ("b", 3)]);
        assert_eq!(t.runs.len(), 2);
        assert_eq!(
            t.iter().nth(1).unwrap().components,
            &[2.5],
            "components travel with their row"
        );
        let by = t.scenario_scores();
        assert_eq!(by["b"], &[0.25, 0.0, 0.5]);
        assert_eq!(by["a"], &[1.0]);
    }

    #[test]
    fn sort_keeps_equal_keys_in_order() {
        let mut t = table(&[("b", 1, 0.1), ("a", 1, 0.2), ("b", 1, 0.3)]);
        t.sort();
        let s: Vec<f32> = t.scores().to_vec();
        assert_eq!(s, [0.2, 0.1, 0.3]);
    }

    #[test]
    fn append_joins_a_run_split_across_tables() {
        let mut a = table(&[("a", 0, 0.0), ("b", 0, 0.1)]);
        a.append(table(&[("b", 1, 0.2), ("c", 0, 0.3)]));
        assert_eq!(a.runs.len(), 3);
        assert_eq!(
            a.keys().collect::<Vec<_>>(),
            [("a", 0), ("b", 0), ("b", 1), ("c", 0)]
        );
        let b = table(&[("a", 0, 9.0), ("b", 0, 9.0), ("b", 1, 9.0), ("c", 0, 9.0)]);
        assert!(a.same_keys(&b));
        assert!(!a.same_keys(&table(&[("a", 0, 0.0)])));
    }

    #[test]
    #[should_panic(expected = "components")]
    fn a_row_of_the_wrong_width_is_refused() {
        TimestepTable::new(2).push("a", 0, 0.0, &[1.0]);
    }
}
