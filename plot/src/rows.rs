//! Row charts: charts whose vertical axis is a list of named rows, top to bottom, and
//! whose horizontal axis is a value. Names sit left of the plot, right-aligned, so a long
//! name never runs into the next one; the canvas grows taller with the rows
//! ([`row_chart_size`]). Two charts: grouped bars with per-run dots and interval whiskers
//! ([`grouped_bars`]), and the forest plot of paired effects ([`forest`]).

use std::ops::Range;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::frame::{
    self, draw_err, draw_whisker_px, label_style, text_style, Area, Chart, Gutters, LegendEntry,
    Swatch, LABEL_PT, MARGIN_PX, X_AXIS_PX,
};
use crate::{colour, finite_extent, input_err, padded_range, text_colour, Result, SIZE};

/// Height of one row, pixels.
const ROW_PX: u32 = 22;
/// Height a row chart spends outside its rows (title, legend, value axis, margins), pixels.
const CHROME_PX: u32 = 150;
/// Gap between a row's name and the plot, pixels.
const NAME_GAP_PX: u32 = 10;
const SEPARATOR_GREY: RGBColor = RGBColor(200, 200, 200);
const ZERO_GREY: RGBColor = RGBColor(90, 90, 90);

/// The canvas size of a row chart of `rows` rows (headings included): the standard
/// [`SIZE`], taller when the rows need more than it has.
pub fn row_chart_size(rows: usize) -> (u32, u32) {
    let needed = CHROME_PX.saturating_add(ROW_PX.saturating_mul(rows as u32));
    (SIZE.0, SIZE.1.max(needed))
}

/// The vertical coordinate of the middle of row `row` (0 = top) of `rows`.
fn row_middle(row: usize, rows: usize) -> f64 {
    (rows - row) as f64 - 0.5
}

/// A text beside a row chart's plot, at the height `y` (chart coordinates).
struct RowName {
    y: f64,
    text: String,
    /// A heading (bold, in this colour) rather than a row's text.
    heading: Option<RGBColor>,
}

impl RowName {
    fn row(y: f64, text: impl Into<String>) -> Self {
        Self {
            y,
            text: text.into(),
            heading: None,
        }
    }

    fn heading(y: f64, text: impl Into<String>, colour: RGBColor) -> Self {
        Self {
            y,
            text: text.into(),
            heading: Some(colour),
        }
    }

    fn style(&self) -> TextStyle<'static> {
        match self.heading {
            Some(c) => text_style(LABEL_PT + 1, FontStyle::Bold, text_colour(c)),
            None => label_style(),
        }
    }
}

/// Which side of the plot a text column is on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Side {
    /// Names: rows right-aligned against the plot, headings flush with the canvas edge.
    Left,
    /// Values: left-aligned just past the plot.
    Right,
}

/// The widest of `texts` in `style`, pixels.
fn widest<'s>(
    area: &Area<'_>,
    texts: impl IntoIterator<Item = (&'s str, TextStyle<'static>)>,
    path: &Path,
) -> Result<u32> {
    texts.into_iter().try_fold(0, |w, (text, style)| {
        let (tw, _) = area
            .estimate_text_size(text, &style)
            .map_err(draw_err(path))?;
        Ok(w.max(tw))
    })
}

/// The gutter that holds every text of a column (none for no texts), pixels.
fn gutter(root: &Area<'_>, texts: &[RowName], side: Side, path: &Path) -> Result<u32> {
    let width = widest(
        root,
        texts.iter().map(|n| (n.text.as_str(), n.style())),
        path,
    )?;
    Ok(match (side, width) {
        (Side::Right, 0) => 0,
        (Side::Right, w) => w + NAME_GAP_PX,
        (Side::Left, w) => w + NAME_GAP_PX + MARGIN_PX,
    })
}

/// Draws a column of texts on `root` on one `side` of the plotting area of `chart`.
fn draw_column(
    root: &Area<'_>,
    chart: &Chart<'_, '_>,
    texts: &[RowName],
    side: Side,
    path: &Path,
) -> Result<()> {
    let axis = chart.x_range();
    for name in texts {
        let (plot_left, y) = chart.backend_coord(&(axis.start, name.y));
        let (plot_right, _) = chart.backend_coord(&(axis.end, name.y));
        let (x, h_pos) = match (side, name.heading) {
            (Side::Left, Some(_)) => (MARGIN_PX as i32, HPos::Left),
            (Side::Left, None) => (plot_left - NAME_GAP_PX as i32, HPos::Right),
            (Side::Right, _) => (plot_right + NAME_GAP_PX as i32, HPos::Left),
        };
        let style = name.style().pos(Pos::new(h_pos, VPos::Center));
        root.draw(&Text::new(name.text.clone(), (x, y), style))
            .map_err(draw_err(path))?;
    }
    Ok(())
}

/// Draws a light horizontal line across the plot at height `y` (between groups).
fn draw_separator(chart: &mut Chart<'_, '_>, y: f64, path: &Path) -> Result<()> {
    let x = chart.x_range();
    chart
        .draw_series([PathElement::new(
            vec![(x.start, y), (x.end, y)],
            SEPARATOR_GREY,
        )])
        .map_err(draw_err(path))?;
    Ok(())
}

/// Draws the interval `lo..hi` at height `y`, clipped to the x axis: an end beyond the
/// axis is drawn to the axis edge without a cap. Non-finite ends draw nothing.
fn draw_interval(
    root: &Area<'_>,
    chart: &Chart<'_, '_>,
    (lo, hi): (f64, f64),
    y: f64,
    path: &Path,
) -> Result<()> {
    let axis = chart.x_range();
    if !lo.is_finite() || !hi.is_finite() || hi < axis.start || lo > axis.end {
        return Ok(());
    }
    let (clipped_lo, clipped_hi) = (lo.max(axis.start), hi.min(axis.end));
    let (x0, py) = chart.backend_coord(&(clipped_lo, y));
    let (x1, _) = chart.backend_coord(&(clipped_hi, y));
    let caps = (clipped_lo == lo, clipped_hi == hi);
    draw_whisker_px(root, (x0, x1), py, caps, path)
}

/// The value axis of a bar chart: the finite `values` and 0 (the bars' base), padded by
/// 5 % except at 0 when no value lies beyond it.
fn bar_axis(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = finite_extent(values.into_iter().chain([0.0]));
    let padded = padded_range(lo, hi);
    let start = if lo < 0.0 { padded.start } else { 0.0 };
    let end = if hi > 0.0 { padded.end } else { 0.0 };
    if start < end {
        start..end
    } else {
        padded
    }
}

/// The value axis of a forest plot: the finite `values` and 0 (no effect), padded by 5 %.
fn effect_axis(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = finite_extent(values.into_iter().chain([0.0]));
    padded_range(lo, hi)
}

/// What a row chart shows around its data.
struct RowChartSpec<'s> {
    title: &'s str,
    value_label: &'s str,
    /// Rows, headings included: the vertical axis is `0..rows`, row 0 at the top.
    rows: usize,
    values: Range<f64>,
    legend: Vec<LegendEntry>,
    /// The rows' names and headings, left of the plot.
    names: Vec<RowName>,
    /// Texts right of the plot (e.g. each row's value), if any.
    values_column: Vec<RowName>,
}

/// Draws a row chart's frame, names and value axis (vertical grid lines only), then
/// calls `draw_rows` with the canvas and the chart to draw the rows' data.
fn row_chart<'p>(
    path: &'p Path,
    spec: &RowChartSpec<'_>,
    draw_rows: impl FnOnce(&Area<'p>, &mut Chart<'_, 'p>) -> Result<()>,
) -> Result<()> {
    let (root, area) = frame::frame(path, row_chart_size(spec.rows), spec.title, &spec.legend)?;
    let gutters = Gutters {
        left_px: gutter(&root, &spec.names, Side::Left, path)?,
        right_px: gutter(&root, &spec.values_column, Side::Right, path)?,
        bottom_px: X_AXIS_PX,
    };
    let rows = 0.0..spec.rows as f64;
    let mut chart = frame::chart(&area, spec.values.clone(), rows, gutters, path)?;
    frame::draw_mesh(&mut chart, path, |m| {
        m.x_desc(spec.value_label).disable_y_mesh().y_labels(0);
    })?;
    draw_column(&root, &chart, &spec.names, Side::Left, path)?;
    draw_column(&root, &chart, &spec.values_column, Side::Right, path)?;
    draw_rows(&root, &mut chart)?;
    root.present().map_err(draw_err(path))
}

/// One bar with an optional interval `[lo, hi]` and the runs behind it (e.g. one value
/// per seed), drawn as dots over the bar.
#[derive(Debug, Clone, Default)]
pub struct Bar {
    /// The bar's label.
    pub label: String,
    /// Its height.
    pub value: f64,
    /// Its whisker `(lo, hi)`.
    pub interval: Option<(f64, f64)>,
    /// The dots over it.
    pub points: Vec<f64>,
}

/// What a bar chart's dots and whiskers stand for, as its legend names them.
#[derive(Debug, Clone, Copy)]
pub struct BarMarks<'a> {
    /// What a dot is (e.g. "one seed").
    pub points: &'a str,
    /// What a whisker is (e.g. "95 % interval").
    pub interval: &'a str,
}

/// The heights of `n` dots spread over the middle half of a bar of thickness `bar`
/// centred at `y`, so runs of equal value stay apart.
fn dot_heights(n: usize, y: f64, bar: f64) -> impl Iterator<Item = f64> {
    let spread = bar * 0.5;
    (0..n).map(move |j| {
        if n == 1 {
            y
        } else {
            y + spread * (j as f64 / (n - 1) as f64 - 0.5)
        }
    })
}

/// The legend of a bar chart: one block per bar label, then the marks that appear.
fn bar_legend(groups: &[(String, Vec<Bar>)], marks: &BarMarks<'_>) -> Vec<LegendEntry> {
    let bars = || groups.iter().flat_map(|g| g.1.iter());
    let mut legend: Vec<LegendEntry> = groups[0]
        .1
        .iter()
        .enumerate()
        .map(|(k, b)| LegendEntry::new(b.label.clone(), Swatch::Block(colour(k))))
        .collect();
    if bars().any(|b| !b.points.is_empty()) {
        legend.push(LegendEntry::new(marks.points, Swatch::Dot));
    }
    if bars().any(|b| b.interval.is_some()) {
        legend.push(LegendEntry::new(marks.interval, Swatch::Whisker));
    }
    legend
}

/// Grouped horizontal bar chart: one block of rows per group (named on the left), one
/// coloured bar per entry (`groups[g].1[k]` is bar k of group g; every group has the same
/// bar labels, named in the legend), each with its dots and whisker. The value axis
/// starts at 0 (or below, for negative values and dots) and ends past the largest value,
/// dot or interval end; whiskers are clipped to it.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    value_label: &str,
    groups: &[(String, Vec<Bar>)],
    marks: &BarMarks<'_>,
) -> Result<()> {
    let per_group = groups.first().map_or(0, |g| g.1.len());
    if per_group == 0 || groups.iter().any(|g| g.1.len() != per_group) {
        return Err(input_err(
            path,
            "grouped bars need the same non-zero number of bars in every group",
        ));
    }
    let rows = groups.len() * per_group;
    let bars = || groups.iter().flat_map(|g| g.1.iter());
    let values = bars().flat_map(|b| {
        let his = b.interval.map(|(_, hi)| hi);
        [b.value]
            .into_iter()
            .chain(b.points.iter().copied())
            .chain(his)
    });
    let block_middle = |g: usize| (rows - g * per_group) as f64 - per_group as f64 / 2.0;
    let names: Vec<RowName> = groups
        .iter()
        .enumerate()
        .map(|(g, (name, _))| RowName::row(block_middle(g), name.clone()))
        .collect();
    let spec = RowChartSpec {
        title,
        value_label,
        rows,
        values: bar_axis(values),
        legend: bar_legend(groups, marks),
        names,
        values_column: Vec::new(),
    };
    row_chart(path, &spec, |root, chart| {
        for g in 1..groups.len() {
            draw_separator(chart, (rows - g * per_group) as f64, path)?;
        }
        for (g, (_, group_bars)) in groups.iter().enumerate() {
            for (k, bar) in group_bars.iter().enumerate() {
                let y = row_middle(g * per_group + k, rows);
                draw_bar(root, chart, bar, (y, colour(k)), path)?;
            }
        }
        Ok(())
    })
}

/// Thickness of a bar, in rows.
const BAR_THICKNESS: f64 = 0.7;

/// Draws `bar` centred at height `y` in colour `c`: the bar from 0, its whisker, then a
/// dot per run; everything clipped to the value axis.
fn draw_bar(
    root: &Area<'_>,
    chart: &mut Chart<'_, '_>,
    bar: &Bar,
    (y, c): (f64, RGBColor),
    path: &Path,
) -> Result<()> {
    let e = draw_err(path);
    let axis = chart.x_range();
    let clip = |v: f64| v.clamp(axis.start, axis.end);
    if bar.value.is_finite() {
        let half = BAR_THICKNESS / 2.0;
        let rect = [(clip(0.0), y - half), (clip(bar.value), y + half)];
        chart
            .draw_series([Rectangle::new(rect, c.filled())])
            .map_err(&e)?;
    }
    if let Some(interval) = bar.interval {
        draw_interval(root, chart, interval, y, path)?;
    }
    let runs: Vec<f64> = bar
        .points
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let heights = dot_heights(runs.len(), y, BAR_THICKNESS);
    let dots: Vec<(f64, f64)> = runs
        .iter()
        .zip(heights)
        .map(|(&v, h)| (clip(v), h))
        .collect();
    chart
        .draw_series(dots.iter().map(|&d| frame::dot(d)))
        .map_err(&e)?;
    chart
        .draw_series(dots.iter().map(|&d| frame::dot_outline(d)))
        .map_err(&e)?;
    Ok(())
}

/// One row of a forest plot: an effect (e.g. a paired difference Δ = agent − baseline)
/// with its interval `[lo, hi]`, under the heading `group` (e.g. a stratum).
#[derive(Debug, Clone, PartialEq)]
pub struct ForestRow {
    /// The row's label.
    pub label: String,
    /// The heading it is drawn under.
    pub group: String,
    /// The effect.
    pub delta: f64,
    /// Its interval's lower end.
    pub lo: f64,
    /// Its interval's upper end.
    pub hi: f64,
}

/// The groups of `rows` in the order they first appear, each with its rows in order.
fn by_group(rows: &[ForestRow]) -> Vec<(&str, Vec<&ForestRow>)> {
    let mut groups: Vec<(&str, Vec<&ForestRow>)> = Vec::new();
    for row in rows {
        match groups.iter_mut().find(|(g, _)| *g == row.group) {
            Some((_, members)) => members.push(row),
            None => groups.push((&row.group, vec![row])),
        }
    }
    groups
}

/// Decimals that resolve an axis spanning `span`.
fn decimals_for(span: f64) -> usize {
    match span {
        s if s >= 10.0 => 1,
        s if s >= 1.0 => 2,
        _ => 3,
    }
}

/// `delta [lo, hi]` with `decimals` decimals; "n/a" for an undefined effect.
fn effect_text(row: &ForestRow, decimals: usize) -> String {
    if !row.delta.is_finite() {
        return "n/a".into();
    }
    let d = decimals;
    format!("{:.d$} [{:.d$}, {:.d$}]", row.delta, row.lo, row.hi)
}

/// A row of the forest plot as drawn: where and in which colour.
struct PlacedEffect<'r> {
    row: &'r ForestRow,
    y: f64,
    colour: RGBColor,
}

/// The heading of a forest plot's column of effects.
const EFFECTS_HEADING: &str = "Δ [lo, hi]";

/// Forest plot: one line per row (a dot at `delta`, a whisker over `[lo, hi]`) under
/// a bold heading per group (groups in order of first appearance, each in its colour),
/// a vertical line at zero, and each effect written out on the right.
pub fn forest(path: &Path, title: &str, value_label: &str, rows: &[ForestRow]) -> Result<()> {
    if rows.is_empty() {
        return Err(input_err(path, "forest plot with no rows"));
    }
    let groups = by_group(rows);
    let lines = rows.len() + groups.len();
    let values = effect_axis(rows.iter().flat_map(|r| [r.delta, r.lo, r.hi]));
    let decimals = decimals_for(values.end - values.start);
    let mut names = Vec::with_capacity(lines);
    let mut effects = vec![RowName::heading(
        row_middle(0, lines),
        EFFECTS_HEADING,
        BLACK,
    )];
    let mut placed = Vec::with_capacity(rows.len());
    let mut line = 0;
    for (g, (group, members)) in groups.iter().enumerate() {
        names.push(RowName::heading(row_middle(line, lines), *group, colour(g)));
        for row in members {
            line += 1;
            let y = row_middle(line, lines);
            names.push(RowName::row(y, row.label.clone()));
            effects.push(RowName::row(y, effect_text(row, decimals)));
            placed.push(PlacedEffect {
                row,
                y,
                colour: colour(g),
            });
        }
        line += 1;
    }
    let spec = RowChartSpec {
        title,
        value_label,
        rows: lines,
        values,
        legend: Vec::new(),
        names,
        values_column: effects,
    };
    let e = draw_err(path);
    row_chart(path, &spec, |root, chart| {
        let zero = [(0.0, 0.0), (0.0, lines as f64)];
        chart
            .draw_series([PathElement::new(zero, ZERO_GREY.stroke_width(1))])
            .map_err(&e)?;
        for p in &placed {
            draw_interval(root, chart, (p.row.lo, p.row.hi), p.y, path)?;
            if p.row.delta.is_finite() {
                let at = (p.row.delta, p.y);
                chart
                    .draw_series([
                        Circle::new(at, 5, p.colour.filled()),
                        Circle::new(at, 5, BLACK.stroke_width(1)),
                    ])
                    .map_err(&e)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::Scratch;
    use crate::{png_size, PlotError};

    const MARKS: BarMarks<'static> = BarMarks {
        points: "seed",
        interval: "95 % interval",
    };

    fn bar(label: &str, value: f64, interval: Option<(f64, f64)>, points: &[f64]) -> Bar {
        Bar {
            label: label.into(),
            value,
            interval,
            points: points.to_vec(),
        }
    }

    fn effect(label: &str, group: &str, delta: f64) -> ForestRow {
        ForestRow {
            label: label.into(),
            group: group.into(),
            delta,
            lo: delta - 2.0,
            hi: delta + 3.0,
        }
    }

    #[test]
    fn grouped_bars_write_a_png_and_clip_what_leaves_the_axis() {
        let scratch = Scratch::new("bars");
        let groups = vec![
            (
                "Constant velocity".to_string(),
                vec![
                    bar("Collision", 36.0, Some((-17.0, 107.0)), &[30.0, 36.0, 42.0]),
                    bar("Off-road", 20.0, None, &[]),
                ],
            ),
            (
                "CQL".to_string(),
                vec![
                    bar(
                        "Collision",
                        15.0,
                        Some((5.0, 25.0)),
                        &[15.0, 15.0, f64::NAN],
                    ),
                    bar("Off-road", f64::NAN, None, &[]),
                ],
            ),
        ];
        let p = scratch.0.join("b.png");
        grouped_bars(&p, "bars", "%", &groups, &MARKS).unwrap();
        assert_eq!(png_size(&p).unwrap(), SIZE);
        let ragged = vec![("g".to_string(), vec![])];
        let refused = grouped_bars(&p, "t", "y", &ragged, &MARKS);
        assert!(matches!(refused, Err(PlotError::Input { .. })));
    }

    #[test]
    fn forest_writes_a_png_that_grows_with_its_rows() {
        let scratch = Scratch::new("forest");
        let few = vec![effect("CQL-E", "all", -27.7), effect("CQL-E", "event", 4.0)];
        let p = scratch.0.join("few.png");
        forest(&p, "forest", "Δ (pp)", &few).unwrap();
        assert_eq!(png_size(&p).unwrap(), SIZE);
        let many: Vec<ForestRow> = (0..40)
            .map(|i| effect(&format!("agent {i}"), ["a", "b", "c", "d"][i % 4], i as f64))
            .collect();
        let p = scratch.0.join("many.png");
        forest(&p, "forest", "Δ (pp)", &many).unwrap();
        let (w, h) = png_size(&p).unwrap();
        assert_eq!((w, h), row_chart_size(40 + 4));
        assert!(h > SIZE.1);
        assert!(forest(&p, "t", "x", &[]).is_err());
    }

    #[test]
    fn groups_keep_their_first_appearance_order() {
        let rows = vec![
            effect("A", "event", 1.0),
            effect("A", "mundane", 2.0),
            effect("B", "event", 3.0),
        ];
        let groups = by_group(&rows);
        let names: Vec<&str> = groups.iter().map(|g| g.0).collect();
        assert_eq!(names, ["event", "mundane"]);
        assert_eq!(groups[0].1.len(), 2);
        assert_eq!(groups[0].1[1].delta, 3.0);
    }

    #[test]
    fn the_bar_axis_starts_at_zero_and_pads_only_beyond_it() {
        assert_eq!(bar_axis([10.0, 20.0]), 0.0..21.0);
        assert_eq!(bar_axis([-10.0]), -10.5..0.0);
        assert_eq!(bar_axis([-10.0, 10.0]), -11.0..11.0);
        assert_eq!(bar_axis([0.0, f64::NAN]), -0.5..0.5);
    }

    #[test]
    fn the_effect_axis_always_shows_zero() {
        assert_eq!(effect_axis([-30.0, -10.0]), -31.5..1.5);
        assert_eq!(effect_axis([10.0, 20.0]), -1.0..21.0);
    }

    #[test]
    fn dots_of_one_bar_spread_over_its_middle() {
        let hs: Vec<f64> = dot_heights(3, 1.5, 0.8).collect();
        for (h, want) in hs.iter().zip([1.3, 1.5, 1.7]) {
            assert!((h - want).abs() < 1e-12, "{hs:?}");
        }
        assert_eq!(dot_heights(1, 1.5, 0.8).collect::<Vec<_>>(), vec![1.5]);
    }

    #[test]
    fn effects_are_written_with_decimals_for_the_axis() {
        let r = effect("A", "g", -27.75);
        assert_eq!(effect_text(&r, decimals_for(40.0)), "-27.8 [-29.8, -24.8]");
        assert_eq!(
            effect_text(&r, decimals_for(0.5)),
            "-27.750 [-29.750, -24.750]"
        );
        assert_eq!(effect_text(&effect("A", "g", f64::NAN), 1), "n/a");
    }
}
