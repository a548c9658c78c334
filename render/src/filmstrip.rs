//! The filmstrip of an episode: a PNG grid, one row per panel (driver), one column per
//! chosen step.

use std::path::Path;

use sim::env::INIT_STEPS;

use crate::canvas::Canvas;
use crate::episode::Episode;
use crate::error::{io_err, RenderError, Result};
use crate::palette;

/// Gap between cells (pixels).
const GAP_PX: usize = 4;

/// `frames` evenly spaced steps from the reset step (10) to the last of `num_steps`.
pub fn default_steps(num_steps: usize, frames: usize) -> Vec<usize> {
    let first = INIT_STEPS.saturating_sub(1);
    let last = num_steps.saturating_sub(1).max(first);
    if frames <= 1 {
        return vec![last];
    }
    (0..frames)
        .map(|k| first + (last - first) * k / (frames - 1))
        .collect()
}

/// The grid of `episode`'s panels (rows) at `steps` (columns).
pub fn filmstrip(episode: &mut Episode, steps: &[usize]) -> Result<Canvas> {
    let last = episode.steps().end;
    if steps.is_empty() || steps.iter().any(|&t| t >= last) {
        return Err(RenderError::Input(format!(
            "filmstrip needs steps in 0..{last}, got {steps:?}"
        )));
    }
    let (pw, ph) = episode.panel_size();
    let rows = episode.panel_count();
    let (w, h) = (
        steps.len() * (pw + GAP_PX) - GAP_PX,
        rows * (ph + GAP_PX) - GAP_PX,
    );
    let mut out = Canvas::new(w, h, palette::BLACK);
    for k in 0..rows {
        for (col, &t) in steps.iter().enumerate() {
            let cell = episode.panel(k, t);
            out.blit(&cell, col * (pw + GAP_PX), k * (ph + GAP_PX));
        }
    }
    Ok(out)
}

/// Writes `canvas` as an RGB PNG.
pub fn write_png(path: &Path, canvas: &Canvas) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let enc_err = |e: png::EncodingError| RenderError::Encode {
        path: path.to_path_buf(),
        format: "png",
        message: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(file),
        canvas.width as u32,
        canvas.height as u32,
    );
    enc.set_color(png::ColorType::Indexed);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_palette(palette::gif_table());
    let mut writer = enc.write_header().map_err(enc_err)?;
    writer.write_image_data(&canvas.pixels).map_err(enc_err)?;
    writer.finish().map_err(enc_err)
}

/// Draws the filmstrip of `episode` at `steps` into a PNG at `path`.
pub fn write_filmstrip(path: &Path, episode: &mut Episode, steps: &[usize]) -> Result<()> {
    let canvas = filmstrip(episode, steps)?;
    write_png(path, &canvas)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_steps_span_the_reset_step_to_the_last() {
        assert_eq!(default_steps(91, 6), vec![10, 26, 42, 58, 74, 90]);
        assert_eq!(default_steps(91, 1), vec![90]);
    }
}
