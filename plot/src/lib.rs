//! PNG figures for the reports of every stage (corpus statistics, score distributions,
//! training curves, the results table). Text is drawn with an embedded DejaVu font, so
//! figures render identically on any machine with no system fonts installed.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Errors while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot draw figure {path}: {message}")]
    Draw { path: PathBuf, message: String },
    #[error("figure {path}: {message}")]
    Input { path: PathBuf, message: String },
}

pub type Result<T> = std::result::Result<T, PlotError>;

const FONT: &str = "sans-serif";
const SIZE: (u32, u32) = (900, 600);
/// A colour-blind-safe qualitative palette (Okabe–Ito), cycled over series.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// The colour of series `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Registration only fails on malformed font bytes; the embedded font is valid.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

fn draw_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn canvas(path: &Path) -> Result<DrawingArea<BitMapBackend<'_>, Shift>> {
    register_font();
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(path))?;
    Ok(root)
}

fn padded_range(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if !lo.is_finite() || !hi.is_finite() {
        return 0.0..1.0;
    }
    if (hi - lo).abs() < 1e-12 {
        return (lo - 0.5)..(hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad)..(hi + pad)
}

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
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            message: "histogram with no bins".into(),
        });
    }
    let height = |c: f64| if log_y { (1.0 + c).log10() } else { c };
    let x_lo = bins.iter().map(|b| b.lo).fold(f64::INFINITY, f64::min);
    let x_hi = bins.iter().map(|b| b.hi).fold(f64::NEG_INFINITY, f64::max);
    let y_hi = bins
        .iter()
        .map(|b| height(b.count))
        .fold(0.0, f64::max)
        .max(1e-9);
    let root = canvas(path)?;
    let e = draw_err(path);
    let y_label = if log_y { "log10(1 + count)" } else { "count" };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x_lo..x_hi, 0.0..y_hi * 1.05)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 14))
        .draw()
        .map_err(&e)?;
    chart
        .draw_series(bins.iter().map(|b| {
            Rectangle::new(
                [(b.lo, 0.0), (b.hi, height(b.count))],
                colour(0).mix(0.8).filled(),
            )
        }))
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// A named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Line chart of several series with a legend (training curves).
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let finite = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in finite {
        x_lo = x_lo.min(*x);
        x_hi = x_hi.max(*x);
        y_lo = y_lo.min(*y);
        y_hi = y_hi.max(*y);
    }
    let root = canvas(path)?;
    let e = draw_err(path);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(padded_range(x_lo, x_hi), padded_range(y_lo, y_hi))
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 14))
        .draw()
        .map_err(&e)?;
    for (i, s) in series.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(
                s.points
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite()),
                c.stroke_width(2),
            ))
            .map_err(&e)?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// One bar with an optional interval `[lo, hi]`.
#[derive(Debug, Clone)]
pub struct Bar {
    pub label: String,
    pub value: f64,
    pub interval: Option<(f64, f64)>,
}

/// Grouped bar chart: one group per category name, one coloured bar per entry of each group
/// (`groups[g].1[k]` is bar k of group g; every group has the same bar labels).
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<Bar>)],
) -> Result<()> {
    let per_group = groups.first().map_or(0, |g| g.1.len());
    if per_group == 0 || groups.iter().any(|g| g.1.len() != per_group) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            message: "grouped bars need the same non-zero number of bars in every group".into(),
        });
    }
    let y_hi = groups
        .iter()
        .flat_map(|g| g.1.iter())
        .map(|b| b.interval.map_or(b.value, |(_, hi)| hi.max(b.value)))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-9);
    let n = groups.len() as f64;
    let root = canvas(path)?;
    let e = draw_err(path);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n, -y_hi * 0.12..y_hi * 1.15)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc(y_label)
        .label_style((FONT, 13))
        .draw()
        .map_err(&e)?;
    // Category names under their groups, inside the plot area (below zero).
    let names = groups.iter().enumerate().map(|(g, (name, _))| {
        Text::new(
            name.clone(),
            (g as f64 + 0.1, -y_hi * 0.03),
            (FONT, 12).into_font(),
        )
    });
    chart.draw_series(names).map_err(&e)?;
    let width = 0.8 / per_group as f64;
    for k in 0..per_group {
        let c = colour(k);
        let label = groups[0].1[k].label.clone();
        let bars = groups.iter().enumerate().map(|(g, (_, bars))| {
            let x0 = g as f64 + 0.1 + k as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width * 0.9, bars[k].value.max(0.0))],
                c.filled(),
            )
        });
        chart
            .draw_series(bars)
            .map_err(&e)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        let whiskers = groups.iter().enumerate().filter_map(|(g, (_, bars))| {
            let (lo, hi) = bars[k].interval?;
            let xm = g as f64 + 0.1 + (k as f64 + 0.45) * width;
            Some(PathElement::new(
                vec![(xm, lo), (xm, hi)],
                BLACK.stroke_width(2),
            ))
        });
        chart.draw_series(whiskers).map_err(&e)?;
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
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
    let xs = points.iter().map(|p| p.x).filter(|v| v.is_finite());
    let ys = points.iter().map(|p| p.y).filter(|v| v.is_finite());
    let x_range = padded_range(
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    );
    let y_range = padded_range(
        ys.clone().fold(f64::INFINITY, f64::min),
        ys.fold(f64::NEG_INFINITY, f64::max),
    );
    let root = canvas(path)?;
    let e = draw_err(path);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x_range, y_range)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 14))
        .draw()
        .map_err(&e)?;
    for (i, p) in points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.x.is_finite() && p.y.is_finite())
    {
        let c = colour(i);
        chart
            .draw_series(std::iter::once(Circle::new((p.x, p.y), 6, c.filled())))
            .map_err(&e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                p.label.clone(),
                (p.x, p.y),
                (FONT, 14),
            )))
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Radar chart: one polygon per series over the named axes; values are drawn as given
/// (normalise them to [0, 1] first, 1 = best on every axis).
pub fn radar(
    path: &Path,
    title: &str,
    axes: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    if axes.len() < 3 || series.iter().any(|s| s.1.len() != axes.len()) {
        return Err(PlotError::Input {
            path: path.to_path_buf(),
            message: "a radar chart needs at least 3 axes and one value per axis in every series"
                .into(),
        });
    }
    let root = canvas(path)?;
    let e = draw_err(path);
    let root = root.titled(title, (FONT, 24)).map_err(&e)?;
    let (w, h) = root.dim_in_pixel();
    let (cx, cy) = (w as f64 * 0.40, h as f64 * 0.52);
    let radius = (h as f64 * 0.38).min(w as f64 * 0.33);
    let at = |k: usize, r: f64| {
        let a =
            std::f64::consts::FRAC_PI_2 - 2.0 * std::f64::consts::PI * k as f64 / axes.len() as f64;
        (
            (cx + r * radius * a.cos()) as i32,
            (cy - r * radius * a.sin()) as i32,
        )
    };
    for ring in [0.25, 0.5, 0.75, 1.0] {
        let mut pts: Vec<_> = (0..axes.len()).map(|k| at(k, ring)).collect();
        pts.push(pts[0]);
        root.draw(&PathElement::new(pts, RGBColor(200, 200, 200)))
            .map_err(&e)?;
    }
    for (k, name) in axes.iter().enumerate() {
        root.draw(&PathElement::new(
            vec![at(k, 0.0), at(k, 1.0)],
            RGBColor(200, 200, 200),
        ))
        .map_err(&e)?;
        let (x, y) = at(k, 1.12);
        root.draw(&Text::new(name.clone(), (x - 30, y - 7), (FONT, 14)))
            .map_err(&e)?;
    }
    for (i, (name, values)) in series.iter().enumerate() {
        let c = colour(i);
        let mut pts: Vec<_> = values
            .iter()
            .enumerate()
            .map(|(k, v)| {
                at(
                    k,
                    if v.is_finite() {
                        v.clamp(0.0, 1.0)
                    } else {
                        0.0
                    },
                )
            })
            .collect();
        pts.push(pts[0]);
        root.draw(&PathElement::new(pts, c.stroke_width(2)))
            .map_err(&e)?;
        let ly = 60 + 22 * i as i32;
        let lx = (w as f64 * 0.80) as i32;
        root.draw(&Rectangle::new([(lx, ly), (lx + 14, ly + 14)], c.filled()))
            .map_err(&e)?;
        root.draw(&Text::new(name.clone(), (lx + 20, ly), (FONT, 14)))
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "not a PNG: {}",
            path.display()
        );
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    #[test]
    fn every_chart_writes_a_png_of_the_expected_size() {
        let dir = std::env::temp_dir().join(format!("plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bins: Vec<Bin> = (0..10)
            .map(|i| Bin {
                lo: i as f64,
                hi: i as f64 + 1.0,
                count: (i * i) as f64,
            })
            .collect();
        histogram(&dir.join("h.png"), "hist", "x", &bins, true).unwrap();
        let s = Series {
            name: "loss".into(),
            points: (0..50).map(|i| (i as f64, (i as f64).sqrt())).collect(),
        };
        lines(&dir.join("l.png"), "curve", "step", "loss", &[s]).unwrap();
        let bars = vec![
            (
                "collision".to_string(),
                vec![Bar {
                    label: "A".into(),
                    value: 3.0,
                    interval: Some((2.0, 4.0)),
                }],
            ),
            (
                "offroad".to_string(),
                vec![Bar {
                    label: "A".into(),
                    value: 1.0,
                    interval: None,
                }],
            ),
        ];
        grouped_bars(&dir.join("b.png"), "bars", "%", &bars).unwrap();
        let pts = vec![LabelledPoint {
            label: "A".into(),
            x: 1.0,
            y: 2.0,
        }];
        labelled_scatter(&dir.join("s.png"), "scatter", "x", "y", &pts).unwrap();
        let axes: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        radar(
            &dir.join("r.png"),
            "radar",
            &axes,
            &[("A".into(), vec![0.2, 0.5, 1.0])],
        )
        .unwrap();
        for f in ["h.png", "l.png", "b.png", "s.png", "r.png"] {
            assert_eq!(png_size(&dir.join(f)), SIZE, "{f}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn malformed_inputs_are_errors_not_panics() {
        let p = std::env::temp_dir().join("never-written.png");
        assert!(histogram(&p, "t", "x", &[], false).is_err());
        let axes: Vec<String> = vec!["a".into(), "b".into()];
        assert!(radar(&p, "t", &axes, &[]).is_err());
        let ragged = vec![("g".to_string(), vec![])];
        assert!(grouped_bars(&p, "t", "y", &ragged).is_err());
    }
}
