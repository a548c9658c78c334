//! Charts over two value axes: histograms, line charts and labelled scatter plots.

use std::path::Path;

use plotters::prelude::*;

use crate::frame::{self, draw_err, Gutters, LegendEntry, Swatch, FONT, LABEL_PT};
use crate::{colour, finite_extent, input_err, padded_range, Result, SIZE};

/// One histogram bin: `[lo, hi)` and its count.
#[derive(Debug, Clone, Copy)]
pub struct Bin {
    pub lo: f64,
    pub hi: f64,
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
    pub name: String,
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
    for (i, s) in series.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(
                finite_points(&s.points),
                colour(i).stroke_width(2),
            ))
            .map_err(&e)?;
    }
    root.present().map_err(&e)
}

/// A labelled point of a scatter plot.
#[derive(Debug, Clone)]
pub struct LabelledPoint {
    pub label: String,
    pub x: f64,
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
    use crate::png_size;
    use crate::test_util::Scratch;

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
        let pts = vec![LabelledPoint {
            label: "A".into(),
            x: 1.0,
            y: 2.0,
        }];
        labelled_scatter(&scratch.0.join("s.png"), "scatter", "x", "y", &pts).unwrap();
        for f in ["h.png", "l.png", "s.png"] {
            assert_eq!(png_size(&scratch.0.join(f)).unwrap(), SIZE, "{f}");
        }
    }

    #[test]
    fn an_empty_histogram_is_an_input_error() {
        let p = std::env::temp_dir().join("never-written.png");
        let got = histogram(&p, "t", "x", &[], false);
        assert!(
            matches!(got, Err(crate::PlotError::Input { .. })),
            "{got:?}"
        );
    }
}
