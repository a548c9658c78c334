//! The radar chart: one polygon per series over named axes.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::frame::{self, draw_err, label_style, LegendEntry, Swatch};
use crate::{colour, input_err, Result, SIZE};

const RING_GREY: RGBColor = RGBColor(200, 200, 200);

/// Radar chart: one polygon per series over the named axes; values are drawn as given
/// (normalise them to [0, 1] first, 1 = best on every axis), clamped to [0, 1], and an
/// undefined value at the centre.
pub fn radar(
    path: &Path,
    title: &str,
    axes: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    if axes.len() < 3 || series.iter().any(|s| s.1.len() != axes.len()) {
        return Err(input_err(
            path,
            "a radar chart needs at least 3 axes and one value per axis in every series",
        ));
    }
    let legend: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .map(|(i, (name, _))| LegendEntry::new(name.clone(), Swatch::Block(colour(i))))
        .collect();
    let (root, area) = frame::frame(path, SIZE, title, &legend)?;
    let e = draw_err(path);
    let (w, h) = area.dim_in_pixel();
    let (cx, cy) = (w as f64 * 0.5, h as f64 * 0.5);
    let radius = (h as f64 * 0.36).min(w as f64 * 0.33);
    let at = |k: usize, r: f64| {
        let a = FRAC_PI_2 - 2.0 * PI * k as f64 / axes.len() as f64;
        (
            (cx + r * radius * a.cos()) as i32,
            (cy - r * radius * a.sin()) as i32,
        )
    };
    let closed = |pts: Vec<(i32, i32)>| {
        let first = pts[0];
        pts.into_iter().chain([first]).collect::<Vec<_>>()
    };
    for ring in [0.25, 0.5, 0.75, 1.0] {
        let pts = closed((0..axes.len()).map(|k| at(k, ring)).collect());
        area.draw(&PathElement::new(pts, RING_GREY)).map_err(&e)?;
    }
    let name_style = label_style().pos(Pos::new(HPos::Center, VPos::Center));
    for (k, name) in axes.iter().enumerate() {
        area.draw(&PathElement::new(vec![at(k, 0.0), at(k, 1.0)], RING_GREY))
            .map_err(&e)?;
        area.draw(&Text::new(name.clone(), at(k, 1.14), name_style.clone()))
            .map_err(&e)?;
    }
    for (i, (_, values)) in series.iter().enumerate() {
        let radius_of = |v: f64| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        let pts = closed(
            values
                .iter()
                .enumerate()
                .map(|(k, &v)| at(k, radius_of(v)))
                .collect(),
        );
        area.draw(&PathElement::new(pts, colour(i).stroke_width(2)))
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
    fn radar_writes_a_png_and_refuses_too_few_axes() {
        let scratch = Scratch::new("radar");
        let axes: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let p = scratch.0.join("r.png");
        radar(
            &p,
            "radar",
            &axes,
            &[("A".into(), vec![0.2, f64::NAN, 1.0])],
        )
        .unwrap();
        assert_eq!(png_size(&p).unwrap(), SIZE);
        let two: Vec<String> = vec!["a".into(), "b".into()];
        assert!(radar(&p, "t", &two, &[]).is_err());
    }
}
