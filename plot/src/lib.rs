//! PNG figures for the reports of every stage (corpus statistics, score distributions,
//! training curves, the results table, paired effects). Text is drawn with an embedded
//! DejaVu font, so figures render identically on any machine with no system fonts
//! installed.
//!
//! Charts over two value axes live in [`xy`] (histogram, lines, step curves on one chart
//! or in panels, scatter); charts whose vertical axis is a list of named rows live in
//! [`rows`] (grouped bars, forest plot); the radar in [`radar`](mod@radar). They share
//! one frame (the private `frame` module): the title, a legend strip under it that never
//! covers data, and the axis styling.

#![warn(missing_docs)]

mod frame;
pub mod radar;
pub mod rows;
pub mod xy;

use std::io::Read;
use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

pub use radar::radar;
pub use rows::{forest, grouped_bars, row_chart_size, Bar, BarMarks, ForestRow};
pub use xy::{
    histogram, labelled_scatter, line_panels, lines, log_log, log_log_slope, panel_grid_size,
    step_curve_panels, step_curves, Bin, LabelledPoint, LinePanel, Series, StepCurve,
};

/// Errors while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed.
    #[error("cannot draw figure {path}: {message}")]
    Draw {
        /// The figure's file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The data cannot be drawn (empty, not finite, mismatched lengths).
    #[error("figure {path}: {message}")]
    Input {
        /// The figure's file.
        path: PathBuf,
        /// What is wrong with the data.
        message: String,
    },
    /// A written figure cannot be read back.
    #[error("cannot read figure {path}: {source}")]
    Read {
        /// The figure's file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PlotError>;

/// The canvas size of every figure but the row charts that need more height
/// ([`row_chart_size`]).
pub const SIZE: (u32, u32) = (900, 600);

/// A colour-blind-safe qualitative palette, cycled over series: Okabe–Ito's eight, then
/// four of Paul Tol's muted scheme (wine, indigo, olive, grey), so the ten agents of a
/// run get ten distinct colours.
const PALETTE: [RGBColor; 12] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
    RGBColor(136, 34, 85),
    RGBColor(51, 34, 136),
    RGBColor(153, 153, 51),
    RGBColor(128, 128, 128),
];

/// The colour of series `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// `c` darkened when it is too light to read as text on white (the palette's yellow).
fn text_colour(c: RGBColor) -> RGBColor {
    let RGBColor(r, g, b) = c;
    let luma = 0.299 * r as f64 + 0.587 * g as f64 + 0.114 * b as f64;
    if luma < 150.0 {
        return c;
    }
    let darken = |v: u8| (v as f64 * 0.6) as u8;
    RGBColor(darken(r), darken(g), darken(b))
}

/// An input error about the figure at `path`.
fn input_err(path: &Path, message: impl Into<String>) -> PlotError {
    PlotError::Input {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The width and height of the PNG at `path`, read from its header.
pub fn png_size(path: &Path) -> Result<(u32, u32)> {
    const SIGNATURE: &[u8; 8] = b"\x89PNG\r\n\x1a\n";
    let read_err = |source| PlotError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut header = [0u8; 24];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut header))
        .map_err(read_err)?;
    if &header[..8] != SIGNATURE || &header[12..16] != b"IHDR" {
        return Err(input_err(path, "not a PNG file"));
    }
    let be = |at: usize| {
        u32::from_be_bytes([header[at], header[at + 1], header[at + 2], header[at + 3]])
    };
    Ok((be(16), be(20)))
}

/// `lo..hi` widened by 5 % on each side (by 0.5 when empty; `0..1` when not finite).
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

/// The smallest and largest of the finite values (`(inf, -inf)` when there are none).
fn finite_extent(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

#[cfg(test)]
pub(crate) mod test_util {
    use std::path::PathBuf;

    /// A fresh folder for one test's figures, removed when dropped.
    pub struct Scratch(pub PathBuf);

    impl Scratch {
        pub fn new(test: &str) -> Self {
            let dir = std::env::temp_dir().join(format!("plot-{test}-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_size_rejects_what_is_not_a_png() {
        let scratch = test_util::Scratch::new("png-size");
        let p = scratch.0.join("not.png");
        std::fs::write(&p, [0u8; 32]).unwrap();
        assert!(matches!(png_size(&p), Err(PlotError::Input { .. })));
        assert!(matches!(
            png_size(&scratch.0.join("absent.png")),
            Err(PlotError::Read { .. })
        ));
    }

    #[test]
    fn finite_extent_skips_nan_and_infinities() {
        assert_eq!(
            finite_extent([3.0, f64::NAN, -1.0, f64::INFINITY]),
            (-1.0, 3.0)
        );
        let (lo, hi) = finite_extent([f64::NAN]);
        assert!(lo > hi, "no finite value gives an empty extent");
    }

    #[test]
    fn light_colours_are_darkened_for_text_and_dark_ones_kept() {
        assert_eq!(text_colour(colour(0)), colour(0));
        assert_eq!(text_colour(colour(6)), RGBColor(144, 136, 39));
        assert_ne!(colour(8), colour(0), "ten series get distinct colours");
    }
}
