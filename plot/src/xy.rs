//! Charts over two value axes: histograms, line charts, step curves with bands, and
//! labelled scatter plots.

use std::ops::Range;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::frame::{
    self, draw_err, label_style, text_style, Area, Chart, Gutters, LegendEntry, Swatch, FONT,
    LABEL_PT,
};
use crate::{colour, finite_extent, input_err, padded_range, text_colour, Result, SIZE};

/// One histogram bin: `[lo, hi)` and its count.
#[derive(Debug, Clone, Copy)]
pub struct Bin {
    /// Lower edge (inclusive).
    pub lo: f64,
    /// Upper edge (exclusive).
    pub hi: f64,
    /// Its count (or share).
    pub count: f64,
}

/// Histogram with bins of any widths; `log_y` plots log10(1 + count) so a long tail stays visible.
pub fn histogram(path: &Path, title: &str, x_label: &str, bins: &[Bin], log_y: bool) -> Result<()> {
    if bins.is_empty() {
        return Err(input_err(path, "histogram with no bins"));
    }
    let height = |c: f64| if log_y { (1.0 + c).log10() } else { c };
    let (x_lo, _) = finite_extent(bins.iter().map(|b| b.lo));
    let (_, x_hi) = finite_extent(bins.iter().map(|b| b.hi));
    let y_hi = bins
        .iter()
        .map(|b| height(b.count))
        .fold(0.0, f64::max)
        .max(1e-9);
    let (root, area) = frame::frame(path, SIZE, title, &[])?;
    let e = draw_err(path);
    let mut chart = frame::chart(
        &area,
        x_lo..x_hi,
        0.0..y_hi * 1.05,
        Gutters::VALUE_AXES,
        path,
    )?;
    let y_label = if log_y { "log10(1 + count)" } else { "count" };
    frame::draw_xy_mesh(&mut chart, x_label, y_label, path)?;
    chart
        .draw_series(bins.iter().map(|b| {
            Rectangle::new(
                [(b.lo, 0.0), (b.hi, height(b.count))],
                colour(0).mix(0.8).filled(),
            )
        }))
        .map_err(&e)?;
    root.present().map_err(&e)
}

/// A named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Its legend name.
    pub name: String,
    /// Its (x, y) points.
    pub points: Vec<(f64, f64)>,
}

fn finite_points(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
    points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// Line chart of several series with a legend (training curves).
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let all = || series.iter().flat_map(|s| finite_points(&s.points));
    let (x_lo, x_hi) = finite_extent(all().map(|p| p.0));
    let (y_lo, y_hi) = finite_extent(all().map(|p| p.1));
    let legend: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .map(|(i, s)| LegendEntry::new(s.name.clone(), Swatch::Line(colour(i))))
        .collect();
    let (root, area) = frame::frame(path, SIZE, title, &legend)?;
    let e = draw_err(path);
    let mut chart = frame::chart(
        &area,
        padded_range(x_lo, x_hi),
        padded_range(y_lo, y_hi),
        Gutters::VALUE_AXES,
        path,
    )?;
    frame::draw_xy_mesh(&mut chart, x_label, y_label, path)?;
    draw_lines(&mut chart, series, path)?;
    root.present().map_err(&e)
}

/// The least-squares slope of ln y on ln x over the points with x, y > 0: the exponent b of
/// y ≈ a·x^b. `None` with fewer than two such points or a single x.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = logs.len() as f64;
    if logs.len() < 2 {
        return None;
    }
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Line chart on log10–log10 axes (growth benchmarks), each series named with its fitted
/// exponent ([`log_log_slope`]); points with x or y ≤ 0 are left out.
pub fn log_log(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let logged: Vec<Series> = series
        .iter()
        .map(|s| Series {
            name: match log_log_slope(&s.points) {
                Some(b) => format!("{} (exponent {b:.2})", s.name),
                None => s.name.clone(),
            },
            points: s
                .points
                .iter()
                .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                .map(|(x, y)| (x.log10(), y.log10()))
                .collect(),
        })
        .collect();
    lines(
        path,
        title,
        &format!("log10 {x_label}"),
        &format!("log10 {y_label}"),
        &logged,
    )
}

/// Series `i` as a line in colour `i`, its non-finite points left out.
fn draw_lines(chart: &mut Chart<'_, '_>, series: &[Series], path: &Path) -> Result<()> {
    for (i, s) in series.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(
                finite_points(&s.points),
                colour(i).stroke_width(2),
            ))
            .map_err(draw_err(path))?;
    }
    Ok(())
}

/// One panel of [`line_panels`]: its own title, y axis and series.
#[derive(Debug, Clone)]
pub struct LinePanel {
    /// The panel's title.
    pub title: String,
    /// Its y axis label.
    pub y_label: String,
    /// Its series.
    pub series: Vec<Series>,
}

/// Line charts in a grid of panels, each on its own axes, sharing one legend: series `i`
/// of every panel is drawn in colour `i` and named in the legend by the first panel's
/// series `i` (training curves of several seeds: one line per seed in every panel). A
/// panel without finite points is drawn empty on unit axes.
pub fn line_panels(path: &Path, title: &str, x_label: &str, panels: &[LinePanel]) -> Result<()> {
    if panels.is_empty() {
        return Err(input_err(path, "line panels with no panel"));
    }
    let legend: Vec<LegendEntry> = panels[0]
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| LegendEntry::new(s.name.clone(), Swatch::Line(colour(i))))
        .collect();
    let e = draw_err(path);
    let (root, area) = frame::frame(path, panel_grid_size(panels.len()), title, &legend)?;
    let (rows, cols) = panel_grid(panels.len());
    for (panel, cell) in panels.iter().zip(area.split_evenly((rows, cols)).iter()) {
        let name_style = text_style(LABEL_PT, FontStyle::Bold, text_colour(BLACK));
        let cell = cell.titled(&panel.title, name_style).map_err(&e)?;
        let all = || panel.series.iter().flat_map(|s| finite_points(&s.points));
        let (x_lo, x_hi) = finite_extent(all().map(|p| p.0));
        let (y_lo, y_hi) = finite_extent(all().map(|p| p.1));
        let gutters = Gutters {
            left_px: 60,
            right_px: 0,
            bottom_px: 40,
        };
        let mut chart = frame::chart(
            &cell,
            padded_range(x_lo, x_hi),
            padded_range(y_lo, y_hi),
            gutters,
            path,
        )?;
        frame::draw_mesh(&mut chart, path, |m| {
            m.label_style((FONT, PANEL_PT))
                .x_desc(x_label)
                .y_desc(panel.y_label.as_str())
                .x_labels(5)
                .y_labels(5)
                .max_light_lines(1);
        })?;
        draw_lines(&mut chart, &panel.series, path)?;
    }
    root.present().map_err(&e)
}

/// A right-continuous step function with an optional band: `knots[i] = (x, y)` holds
/// `y` from `x` up to the next knot's `x` (the last knot up to the end of the axis);
/// `band[i] = (lo, hi)` is the band over the same stretch.
#[derive(Debug, Clone)]
pub struct StepCurve {
    /// Its legend name.
    pub name: String,
    /// Its (x, y) knots, x ascending.
    pub knots: Vec<(f64, f64)>,
    /// The band `(lo, hi)` per knot.
    pub band: Option<Vec<(f64, f64)>>,
}

impl StepCurve {
    /// Why the curve cannot be drawn, if it cannot.
    fn defect(&self) -> Option<&'static str> {
        if self.knots.is_empty() {
            return Some("a step curve needs at least one knot");
        }
        if self
            .knots
            .iter()
            .any(|(x, y)| !x.is_finite() || !y.is_finite())
        {
            return Some("step curve knots must be finite");
        }
        if self.knots.windows(2).any(|w| w[1].0 < w[0].0) {
            return Some("step curve knots must be in increasing x");
        }
        match &self.band {
            Some(b) if b.len() != self.knots.len() => Some("a band needs one (lo, hi) per knot"),
            _ => None,
        }
    }

    /// The stretches `[x_i, x_{i+1})` of the curve, the last ending at `x_end`.
    fn stretches(&self, x_end: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let ends = self.knots.iter().skip(1).map(|k| k.0).chain([x_end]);
        self.knots.iter().map(|k| k.0).zip(ends)
    }

    /// The corners of the step path, from the first knot to `x_end`.
    fn path(&self, x_end: f64) -> Vec<(f64, f64)> {
        self.stretches(x_end)
            .zip(&self.knots)
            .flat_map(|((x0, x1), &(_, y))| [(x0, y), (x1, y)])
            .collect()
    }
}

/// The shared axes of step curves, after checking every curve can be drawn: x from the
/// first knot to 5 % past the last, y over the knots and bands, padded.
fn step_axes(path: &Path, curves: &[StepCurve]) -> Result<(Range<f64>, Range<f64>)> {
    if curves.is_empty() {
        return Err(input_err(path, "step curves with no curve"));
    }
    if let Some(defect) = curves.iter().find_map(StepCurve::defect) {
        return Err(input_err(path, defect));
    }
    let knots = || curves.iter().flat_map(|c| c.knots.iter());
    let (x_lo, x_last) = finite_extent(knots().map(|k| k.0));
    let bands = curves.iter().flat_map(|c| c.band.iter().flatten());
    let band_ends = bands.flat_map(|&(lo, hi)| [lo, hi]);
    let (y_lo, y_hi) = finite_extent(knots().map(|k| k.1).chain(band_ends));
    Ok((
        x_lo..padded_range(x_lo, x_last).end,
        padded_range(y_lo, y_hi),
    ))
}

/// Draws the band of `curve` (if it has one) shaded in `c`.
fn draw_band(chart: &mut Chart<'_, '_>, curve: &StepCurve, c: RGBColor, path: &Path) -> Result<()> {
    let Some(band) = &curve.band else {
        return Ok(());
    };
    let fill = c.mix(0.2).filled();
    let cells = curve
        .stretches(chart.x_range().end)
        .zip(band)
        .map(|((x0, x1), &(lo, hi))| Rectangle::new([(x0, lo), (x1, hi)], fill));
    chart.draw_series(cells).map_err(draw_err(path))?;
    Ok(())
}

/// Draws the step path of `curve` in `style`.
fn draw_steps(
    chart: &mut Chart<'_, '_>,
    curve: &StepCurve,
    style: ShapeStyle,
    path: &Path,
) -> Result<()> {
    let corners = curve.path(chart.x_range().end);
    chart
        .draw_series(LineSeries::new(corners, style))
        .map_err(draw_err(path))?;
    Ok(())
}

/// Step curves on one chart, each with its band shaded in the curve's colour, and a
/// legend (performance profiles without bands, or of a few curves).
pub fn step_curves(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[StepCurve],
) -> Result<()> {
    let (x, y) = step_axes(path, curves)?;
    let legend: Vec<LegendEntry> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| LegendEntry::new(c.name.clone(), Swatch::Line(colour(i))))
        .collect();
    let (root, area) = frame::frame(path, SIZE, title, &legend)?;
    let mut chart = frame::chart(&area, x, y, Gutters::VALUE_AXES, path)?;
    frame::draw_xy_mesh(&mut chart, x_label, y_label, path)?;
    for (i, curve) in curves.iter().enumerate() {
        draw_band(&mut chart, curve, colour(i), path)?;
    }
    for (i, curve) in curves.iter().enumerate() {
        draw_steps(&mut chart, curve, colour(i).stroke_width(2), path)?;
    }
    root.present().map_err(draw_err(path))
}

/// Height of one row of panels, pixels.
const PANEL_ROW_PX: u32 = 190;
/// Height of the title and the shared axis description under the panels, pixels.
const PANEL_CHROME_PX: u32 = 80;
/// Width of the shared y axis description left of the panels, pixels.
const PANEL_Y_DESC_PX: u32 = 24;
const PANEL_PT: u32 = 11;
const CONTEXT_GREY: RGBColor = RGBColor(205, 205, 205);

/// Rows and columns of a grid of `panels` panels: as square as the count allows.
fn panel_grid(panels: usize) -> (usize, usize) {
    let cols = (panels as f64).sqrt().ceil().max(1.0) as usize;
    (panels.div_ceil(cols).max(1), cols)
}

/// The canvas size of [`step_curve_panels`] for `panels` curves: the standard [`SIZE`],
/// taller when the rows of panels need it.
pub fn panel_grid_size(panels: usize) -> (u32, u32) {
    let (rows, _) = panel_grid(panels);
    let needed = PANEL_CHROME_PX + PANEL_ROW_PX * rows as u32;
    (SIZE.0, SIZE.1.max(needed))
}

/// Draws panel `own`: its curve's name, the other curves in grey for context, then its
/// band and curve in its colour.
fn draw_panel(
    area: &Area<'_>,
    axes: &(Range<f64>, Range<f64>),
    curves: &[StepCurve],
    own: usize,
    path: &Path,
) -> Result<()> {
    let c = colour(own);
    let name_style = text_style(LABEL_PT, FontStyle::Bold, text_colour(c));
    let area = area
        .titled(&curves[own].name, name_style)
        .map_err(draw_err(path))?;
    let gutters = Gutters {
        left_px: 36,
        right_px: 0,
        bottom_px: 22,
    };
    let mut chart = frame::chart(&area, axes.0.clone(), axes.1.clone(), gutters, path)?;
    frame::draw_mesh(&mut chart, path, |m| {
        m.label_style((FONT, PANEL_PT))
            .x_labels(5)
            .y_labels(3)
            .max_light_lines(1);
    })?;
    let others = curves.iter().enumerate().filter(|&(i, _)| i != own);
    for (_, other) in others {
        draw_steps(&mut chart, other, CONTEXT_GREY.stroke_width(1), path)?;
    }
    draw_band(&mut chart, &curves[own], c, path)?;
    draw_steps(&mut chart, &curves[own], c.stroke_width(2), path)
}

/// Step curves in small multiples, legible where one chart of many bands is not: one
/// panel per curve (named over it) with its band and curve in its colour over the other
/// curves in light grey, every panel on the same axes, described once under and left of
/// the grid. The canvas grows taller with the rows of panels ([`panel_grid_size`]).
pub fn step_curve_panels(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[StepCurve],
) -> Result<()> {
    let axes = step_axes(path, curves)?;
    let e = draw_err(path);
    let (root, area) = frame::frame(path, panel_grid_size(curves.len()), title, &[])?;
    let (_, height) = area.dim_in_pixel();
    let (grid, x_desc) = area.split_vertically(height - 28);
    let (y_desc, grid) = grid.split_horizontally(PANEL_Y_DESC_PX);
    let (rows, cols) = panel_grid(curves.len());
    for (own, panel) in grid
        .split_evenly((rows, cols))
        .iter()
        .take(curves.len())
        .enumerate()
    {
        draw_panel(panel, &axes, curves, own, path)?;
    }
    let centred = label_style().pos(Pos::new(HPos::Center, VPos::Center));
    let (w, h) = x_desc.dim_in_pixel();
    x_desc
        .draw(&Text::new(
            x_label.to_string(),
            (w as i32 / 2, h as i32 / 2),
            centred.clone(),
        ))
        .map_err(&e)?;
    let (w, h) = y_desc.dim_in_pixel();
    let upright = centred.transform(FontTransform::Rotate270);
    y_desc
        .draw(&Text::new(
            y_label.to_string(),
            (w as i32 / 2, h as i32 / 2),
            upright,
        ))
        .map_err(&e)?;
    root.present().map_err(&e)
}

/// A labelled point of a scatter plot.
#[derive(Debug, Clone)]
pub struct LabelledPoint {
    /// The text drawn beside it.
    pub label: String,
    /// Its x.
    pub x: f64,
    /// Its y.
    pub y: f64,
}

/// Scatter plot with a text label beside every point (safety versus planning).
pub fn labelled_scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[LabelledPoint],
) -> Result<()> {
    let (x_lo, x_hi) = finite_extent(points.iter().map(|p| p.x));
    let (y_lo, y_hi) = finite_extent(points.iter().map(|p| p.y));
    let (root, area) = frame::frame(path, SIZE, title, &[])?;
    let e = draw_err(path);
    let mut chart = frame::chart(
        &area,
        padded_range(x_lo, x_hi),
        padded_range(y_lo, y_hi),
        Gutters::VALUE_AXES,
        path,
    )?;
    frame::draw_xy_mesh(&mut chart, x_label, y_label, path)?;
    for (i, p) in points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.x.is_finite() && p.y.is_finite())
    {
        chart
            .draw_series([Circle::new((p.x, p.y), 6, colour(i).filled())])
            .map_err(&e)?;
        chart
            .draw_series([Text::new(p.label.clone(), (p.x, p.y), (FONT, LABEL_PT))])
            .map_err(&e)?;
    }
    root.present().map_err(&e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::Scratch;
    use crate::{png_size, PlotError};

    fn curve(knots: Vec<(f64, f64)>, band: Option<Vec<(f64, f64)>>) -> StepCurve {
        StepCurve {
            name: "A".into(),
            knots,
            band,
        }
    }

    #[test]
    fn line_panels_draw_every_panel_on_one_canvas_and_need_one() {
        let scratch = Scratch::new("line_panels");
        let seed = |k: usize, scale: f64| Series {
            name: format!("seed {k}"),
            points: (0..20)
                .map(|i| (i as f64, scale * (k + i) as f64))
                .collect(),
        };
        let panels: Vec<LinePanel> = ["loss", "collision (%)", "success (%)"]
            .iter()
            .enumerate()
            .map(|(p, y)| LinePanel {
                title: y.to_string(),
                y_label: y.to_string(),
                series: (0..3).map(|k| seed(k, p as f64 + 1.0)).collect(),
            })
            .collect();
        let path = scratch.0.join("panels.png");
        line_panels(&path, "curves", "update", &panels).unwrap();
        assert_eq!(png_size(&path).unwrap(), panel_grid_size(3));
        let empty = LinePanel {
            title: "empty".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: "seed 0".into(),
                points: Vec::new(),
            }],
        };
        line_panels(&path, "curves", "update", &[empty]).unwrap();
        assert!(matches!(
            line_panels(&path, "curves", "update", &[]),
            Err(PlotError::Input { .. })
        ));
    }

    #[test]
    fn xy_charts_write_pngs_of_the_standard_size() {
        let scratch = Scratch::new("xy");
        let bins: Vec<Bin> = (0..10)
            .map(|i| Bin {
                lo: i as f64,
                hi: i as f64 + 1.0,
                count: (i * i) as f64,
            })
            .collect();
        histogram(&scratch.0.join("h.png"), "hist", "x", &bins, true).unwrap();
        let s = Series {
            name: "loss".into(),
            points: (0..50).map(|i| (i as f64, (i as f64).sqrt())).collect(),
        };
        lines(&scratch.0.join("l.png"), "curve", "step", "loss", &[s]).unwrap();
        let c = curve(
            vec![(-1.0, 0.0), (1.0, 0.5), (2.0, 1.0)],
            Some(vec![(0.0, 0.0), (0.2, 0.8), (1.0, 1.0)]),
        );
        step_curves(&scratch.0.join("p.png"), "profile", "x", "F", &[c]).unwrap();
        let pts = vec![LabelledPoint {
            label: "A".into(),
            x: 1.0,
            y: 2.0,
        }];
        labelled_scatter(&scratch.0.join("s.png"), "scatter", "x", "y", &pts).unwrap();
        for f in ["h.png", "l.png", "p.png", "s.png"] {
            assert_eq!(png_size(&scratch.0.join(f)).unwrap(), SIZE, "{f}");
        }
    }

    #[test]
    fn panels_grow_with_their_rows() {
        assert_eq!(panel_grid(1), (1, 1));
        assert_eq!(panel_grid(3), (2, 2));
        assert_eq!(panel_grid(10), (3, 4));
        assert_eq!(panel_grid_size(4), SIZE);
        assert!(panel_grid_size(17).1 > SIZE.1);
        let scratch = Scratch::new("panels");
        let curves: Vec<StepCurve> = (0..10)
            .map(|i| StepCurve {
                name: format!("agent {i}"),
                knots: vec![(0.0, 0.0), (i as f64, 0.5), (10.0, 1.0)],
                band: Some(vec![(0.0, 0.0), (0.1, 0.9), (1.0, 1.0)]),
            })
            .collect();
        for n in [1, 10] {
            let p = scratch.0.join(format!("panels{n}.png"));
            step_curve_panels(&p, "panels", "x", "F", &curves[..n]).unwrap();
            assert_eq!(png_size(&p).unwrap(), panel_grid_size(n));
        }
        let p = scratch.0.join("none.png");
        assert!(step_curve_panels(&p, "t", "x", "y", &[]).is_err());
    }

    #[test]
    fn a_step_path_holds_each_value_up_to_the_next_knot() {
        let c = curve(vec![(0.0, 0.0), (1.0, 0.5), (3.0, 1.0)], None);
        assert_eq!(
            c.path(4.0),
            vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (1.0, 0.5),
                (3.0, 0.5),
                (3.0, 1.0),
                (4.0, 1.0)
            ]
        );
    }

    #[test]
    fn malformed_step_curves_are_input_errors() {
        let p = std::env::temp_dir().join("never-written.png");
        let unsorted = curve(vec![(1.0, 0.0), (0.0, 1.0)], None);
        let short_band = curve(vec![(0.0, 0.0), (1.0, 1.0)], Some(vec![(0.0, 1.0)]));
        let nan = curve(vec![(0.0, f64::NAN)], None);
        for bad in [unsorted, short_band, nan, curve(vec![], None)] {
            let got = step_curves(&p, "t", "x", "y", &[bad]);
            assert!(matches!(got, Err(PlotError::Input { .. })), "{got:?}");
        }
        assert!(step_curves(&p, "t", "x", "y", &[]).is_err());
        assert!(histogram(&p, "t", "x", &[], false).is_err());
    }

    #[test]
    fn the_slope_is_the_exponent_of_a_power_law() {
        let cube: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&x| (x, 3.0 * x * x * x))
            .collect();
        assert!((log_log_slope(&cube).unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(log_log_slope(&[(1.0, 1.0)]), None);
        assert_eq!(log_log_slope(&[(2.0, 1.0), (2.0, 5.0)]), None);
        assert_eq!(log_log_slope(&[(1.0, 0.0), (2.0, -1.0), (4.0, 4.0)]), None);
    }

    #[test]
    fn a_log_log_chart_is_drawn() {
        let scratch = Scratch::new("log_log");
        let path = scratch.0.join("g.png");
        let s = Series {
            name: "linear".into(),
            points: vec![(500.0, 1.0), (2_000.0, 4.1), (8_000.0, 15.8)],
        };
        log_log(&path, "growth", "scenarios", "s", &[s]).unwrap();
        assert!(png_size(&path).unwrap().0 > 0);
    }
}
