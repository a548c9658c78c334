//! What every chart shares: the canvas with its font, the title, the legend strip under
//! the title (so a legend never covers data), the chart builder and the axis styling.

use std::ops::Range;
use std::path::Path;
use std::sync::Once;

use plotters::chart::MeshStyle;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{PlotError, Result};

pub(crate) const FONT: &str = "sans-serif";
/// Font size of titles, tick labels and legend names.
pub(crate) const TITLE_PT: u32 = 24;
pub(crate) const LABEL_PT: u32 = 14;
/// Margin around the chart, pixels.
pub(crate) const MARGIN_PX: u32 = 12;
/// Height of a value axis (ticks and description) under a chart, pixels.
pub(crate) const X_AXIS_PX: u32 = 45;
/// Height of one line of the legend strip, pixels.
const LEGEND_LINE_PX: u32 = 22;
/// Gap between legend entries and between a mark and its name, pixels.
const LEGEND_GAP_PX: i32 = 18;
const SWATCH_GAP_PX: i32 = 6;

/// The whole canvas, or the part of it left for a chart.
pub(crate) type Area<'p> = DrawingArea<BitMapBackend<'p>, Shift>;
/// A chart over two `f64` axes drawn on an [`Area`].
pub(crate) type Chart<'a, 'p> =
    ChartContext<'a, BitMapBackend<'p>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type Mesh<'a, 'c, 'p> = MeshStyle<'a, 'c, RangedCoordf64, RangedCoordf64, BitMapBackend<'p>>;

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Registration only fails on malformed font bytes; the embedded fonts are valid.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Maps any drawing error to a [`PlotError::Draw`] about `path`.
pub(crate) fn draw_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A text style of the embedded font: `pt` points, `weight`, in `colour`.
pub(crate) fn text_style(pt: u32, weight: FontStyle, colour: RGBColor) -> TextStyle<'static> {
    TextStyle {
        color: colour.to_backend_color(),
        ..TextStyle::from((FONT, pt, weight).into_font())
    }
}

/// The style of tick labels, row names and legend names.
pub(crate) fn label_style() -> TextStyle<'static> {
    text_style(LABEL_PT, FontStyle::Normal, BLACK)
}

/// How a legend entry's mark is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A filled square: a bar's colour.
    Block(RGBColor),
    /// A short thick line: a curve's colour.
    Line(RGBColor),
    /// A hollow dot: one observation drawn over a bar.
    Dot,
    /// A capped horizontal whisker: an interval.
    Whisker,
}

impl Swatch {
    const HEIGHT_PX: i32 = 14;

    fn width(self) -> i32 {
        match self {
            Self::Block(_) | Self::Dot => 14,
            Self::Line(_) | Self::Whisker => 24,
        }
    }

    /// Draws the mark with its top-left corner at `(x, y)`.
    fn draw(self, area: &Area<'_>, (x, y): (i32, i32), path: &Path) -> Result<()> {
        let e = draw_err(path);
        let mid = y + Self::HEIGHT_PX / 2;
        let right = x + self.width();
        match self {
            Self::Block(c) => area
                .draw(&Rectangle::new(
                    [(x, y), (right, y + Self::HEIGHT_PX)],
                    c.filled(),
                ))
                .map_err(&e),
            Self::Line(c) => area
                .draw(&PathElement::new(
                    vec![(x, mid), (right, mid)],
                    c.stroke_width(3),
                ))
                .map_err(&e),
            Self::Dot => {
                area.draw(&dot((x + 7, mid))).map_err(&e)?;
                area.draw(&dot_outline((x + 7, mid))).map_err(&e)
            }
            Self::Whisker => draw_whisker_px(area, (x, right), mid, (true, true), path),
        }
    }
}

/// One entry of a legend strip.
#[derive(Debug, Clone)]
pub(crate) struct LegendEntry {
    pub name: String,
    pub swatch: Swatch,
}

impl LegendEntry {
    pub fn new(name: impl Into<String>, swatch: Swatch) -> Self {
        Self {
            name: name.into(),
            swatch,
        }
    }
}

/// Radius of the dot marking one observation, pixels.
const DOT_PX: i32 = 4;

/// A dot's white fill (drawn first, so the dot reads over a bar of any colour).
pub(crate) fn dot<C>(at: C) -> Circle<C, i32> {
    Circle::new(at, DOT_PX, WHITE.filled())
}

/// A dot's black outline.
pub(crate) fn dot_outline<C>(at: C) -> Circle<C, i32> {
    Circle::new(at, DOT_PX, BLACK.stroke_width(2))
}

/// Half-length of a whisker's end cap, pixels.
const CAP_PX: i32 = 5;

/// A horizontal whisker from `xs.0` to `xs.1` at height `y` (pixels), capped at the
/// ends marked in `caps` (an end clipped to the axis gets no cap: the interval goes on).
pub(crate) fn draw_whisker_px(
    area: &Area<'_>,
    xs: (i32, i32),
    y: i32,
    caps: (bool, bool),
    path: &Path,
) -> Result<()> {
    let e = draw_err(path);
    let style = BLACK.stroke_width(2);
    area.draw(&PathElement::new(vec![(xs.0, y), (xs.1, y)], style))
        .map_err(&e)?;
    for (x, capped) in [(xs.0, caps.0), (xs.1, caps.1)] {
        if capped {
            area.draw(&PathElement::new(
                vec![(x, y - CAP_PX), (x, y + CAP_PX)],
                style,
            ))
            .map_err(&e)?;
        }
    }
    Ok(())
}

/// The lines of a legend strip `width` pixels wide: each line the entries it holds, with
/// the x pixel each starts at.
fn legend_lines(
    area: &Area<'_>,
    entries: &[LegendEntry],
    width: i32,
    path: &Path,
) -> Result<Vec<Vec<(i32, LegendEntry)>>> {
    let style = label_style();
    let mut lines: Vec<Vec<(i32, LegendEntry)>> = vec![Vec::new()];
    let mut x = MARGIN_PX as i32;
    for entry in entries {
        let (text_w, _) = area
            .estimate_text_size(&entry.name, &style)
            .map_err(draw_err(path))?;
        let entry_w = entry.swatch.width() + SWATCH_GAP_PX + text_w as i32;
        let line_full = x + entry_w > width - MARGIN_PX as i32;
        if line_full && lines.last().is_some_and(|l| !l.is_empty()) {
            lines.push(Vec::new());
            x = MARGIN_PX as i32;
        }
        lines
            .last_mut()
            .expect("one line at least")
            .push((x, entry.clone()));
        x += entry_w + LEGEND_GAP_PX;
    }
    Ok(lines)
}

/// Draws `entries` in a strip across the top of `area`, wrapping onto more lines when
/// they do not fit; returns the area below the strip (all of `area` when there are none).
fn legend_strip<'p>(area: Area<'p>, entries: &[LegendEntry], path: &Path) -> Result<Area<'p>> {
    if entries.is_empty() {
        return Ok(area);
    }
    let (width, _) = area.dim_in_pixel();
    let lines = legend_lines(&area, entries, width as i32, path)?;
    let style = label_style().pos(Pos::new(HPos::Left, VPos::Center));
    for (i, line) in lines.iter().enumerate() {
        let top = i as i32 * LEGEND_LINE_PX as i32 + 4;
        for (x, entry) in line {
            entry.swatch.draw(&area, (*x, top), path)?;
            let text_x = x + entry.swatch.width() + SWATCH_GAP_PX;
            area.draw(&Text::new(
                entry.name.clone(),
                (text_x, top + Swatch::HEIGHT_PX / 2),
                style.clone(),
            ))
            .map_err(draw_err(path))?;
        }
    }
    let strip_px = lines.len() as u32 * LEGEND_LINE_PX + 6;
    Ok(area.split_vertically(strip_px).1)
}

/// A white canvas of `size` pixels at `path` with `title` at the top and `legend` in a
/// strip under it. Returns the whole canvas (for text placed in pixels) and the area
/// left for the chart.
pub(crate) fn frame<'p>(
    path: &'p Path,
    size: (u32, u32),
    title: &str,
    legend: &[LegendEntry],
) -> Result<(Area<'p>, Area<'p>)> {
    register_fonts();
    let e = draw_err(path);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let below_title = root.titled(title, (FONT, TITLE_PT)).map_err(&e)?;
    let chart_area = legend_strip(below_title, legend, path)?;
    Ok((root, chart_area))
}

/// Room around a chart's plotting area, pixels: labels on the left, text on the right,
/// the x axis (ticks and description) at the bottom.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Gutters {
    pub left_px: u32,
    pub right_px: u32,
    pub bottom_px: u32,
}

impl Gutters {
    /// Two value axes: tick labels and descriptions left and below.
    pub const VALUE_AXES: Self = Self {
        left_px: 70,
        right_px: 0,
        bottom_px: X_AXIS_PX,
    };
}

/// A chart on `area` over `x` × `y`, its plotting area inset by `gutters`.
pub(crate) fn chart<'a, 'p>(
    area: &'a Area<'p>,
    x: Range<f64>,
    y: Range<f64>,
    gutters: Gutters,
    path: &Path,
) -> Result<Chart<'a, 'p>> {
    ChartBuilder::on(area)
        .margin(MARGIN_PX)
        .margin_right(MARGIN_PX + gutters.right_px)
        .x_label_area_size(gutters.bottom_px)
        .y_label_area_size(gutters.left_px)
        .build_cartesian_2d(x, y)
        .map_err(draw_err(path))
}

/// Draws the chart's grid, axes and tick labels in the shared style after `configure`
/// has set what differs (descriptions, which grid lines).
pub(crate) fn draw_mesh<'a, 'p>(
    chart: &mut Chart<'a, 'p>,
    path: &Path,
    configure: impl for<'c> FnOnce(&mut Mesh<'a, 'c, 'p>),
) -> Result<()> {
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, LABEL_PT))
        .axis_desc_style((FONT, LABEL_PT))
        .light_line_style(RGBColor(235, 235, 235));
    configure(&mut mesh);
    mesh.draw().map_err(draw_err(path))
}

/// Draws the grid of a chart over two value axes with their descriptions.
pub(crate) fn draw_xy_mesh(
    chart: &mut Chart<'_, '_>,
    x_desc: &str,
    y_desc: &str,
    path: &Path,
) -> Result<()> {
    draw_mesh(chart, path, |m| {
        m.x_desc(x_desc).y_desc(y_desc);
    })
}
