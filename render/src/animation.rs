//! The GIF of an episode: one frame per simulated step at the log's 10 Hz, looping, the
//! last frame held. Every frame after the first stores only the rectangle that changed,
//! with unchanged pixels transparent, so a fixed view costs little beyond what moves.

use std::io::Write;
use std::path::Path;

use crate::canvas::Canvas;
use crate::episode::Episode;
use crate::error::{io_err, RenderError, Result};
use crate::palette;

/// Hundredths of a second per frame (10 Hz), and for the held last frame.
const FRAME_CS: u16 = 10;
const LAST_FRAME_CS: u16 = 200;

/// What [`write_gif`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GifSummary {
    /// Frames (= simulated steps).
    pub frames: usize,
    /// Picture size (pixels).
    pub width: usize,
    /// Picture height (pixels).
    pub height: usize,
    /// File size.
    pub bytes: u64,
}

/// The rectangle of pixels that differ between `prev` and `next` (x, y, w, h), `None` when
/// none does.
fn changed_rect(prev: &Canvas, next: &Canvas) -> Option<(usize, usize, usize, usize)> {
    let w = next.width;
    let rows: Vec<usize> = (0..next.height)
        .filter(|&y| prev.pixels[y * w..(y + 1) * w] != next.pixels[y * w..(y + 1) * w])
        .collect();
    let (&y0, &y1) = (rows.first()?, rows.last()?);
    let (mut x0, mut x1) = (w, 0);
    for &y in &rows {
        let (a, b) = (
            &prev.pixels[y * w..(y + 1) * w],
            &next.pixels[y * w..(y + 1) * w],
        );
        if let Some(first) = (0..w).find(|&x| a[x] != b[x]) {
            x0 = x0.min(first);
            x1 = x1.max((0..w).rev().find(|&x| a[x] != b[x]).unwrap_or(first));
        }
    }
    Some((x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

/// Encodes `frames` (all the same size) as a looping GIF into `out`, one frame at a time:
/// only the previous frame is held.
pub fn encode_gif<W: Write>(
    out: W,
    frames: impl IntoIterator<Item = Canvas>,
) -> std::result::Result<usize, String> {
    let mut frames = frames.into_iter().peekable();
    let first = frames.peek().ok_or("no frame")?;
    let (w, h) = (first.width, first.height);
    let dim = |v: usize| u16::try_from(v).map_err(|_| format!("{v} pixels is too large for a GIF"));
    let mut enc = gif::Encoder::new(out, dim(w)?, dim(h)?, &palette::gif_table())
        .map_err(|e| e.to_string())?;
    enc.set_repeat(gif::Repeat::Infinite)
        .map_err(|e| e.to_string())?;
    let mut prev: Option<Canvas> = None;
    let mut k = 0;
    while let Some(f) = frames.next() {
        if (f.width, f.height) != (w, h) {
            return Err(format!(
                "frame {k} is {}×{}, the first {w}×{h}",
                f.width, f.height
            ));
        }
        let delay = if frames.peek().is_none() {
            LAST_FRAME_CS
        } else {
            FRAME_CS
        };
        let mut frame = match &prev {
            None => gif::Frame::from_indexed_pixels(dim(w)?, dim(h)?, f.pixels.clone(), None),
            Some(p) => {
                // An unchanged frame still shows for its delay: one transparent pixel.
                let (x, y, rw, rh) = changed_rect(p, &f).unwrap_or((0, 0, 1, 1));
                let mut buf = Vec::with_capacity(rw * rh);
                for row in y..y + rh {
                    let (a, b) = (
                        &p.pixels[row * w + x..][..rw],
                        &f.pixels[row * w + x..][..rw],
                    );
                    buf.extend(
                        a.iter()
                            .zip(b)
                            .map(|(&a, &b)| if a == b { palette::TRANSPARENT } else { b }),
                    );
                }
                let mut fr = gif::Frame::from_indexed_pixels(
                    dim(rw)?,
                    dim(rh)?,
                    buf,
                    Some(palette::TRANSPARENT),
                );
                fr.left = dim(x)?;
                fr.top = dim(y)?;
                fr
            }
        };
        frame.delay = delay;
        frame.dispose = gif::DisposalMethod::Keep;
        enc.write_frame(&frame).map_err(|e| e.to_string())?;
        prev = Some(f);
        k += 1;
    }
    Ok(k)
}

/// Draws every step of `episode` and writes the GIF to `path`.
pub fn write_gif(path: &Path, episode: &mut Episode) -> Result<GifSummary> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let mut bytes = Vec::new();
    let steps = episode.steps();
    let frames = encode_gif(&mut bytes, steps.map(|t| episode.frame(t))).map_err(|message| {
        RenderError::Encode {
            path: path.to_path_buf(),
            format: "gif",
            message,
        }
    })?;
    std::fs::write(path, &bytes).map_err(io_err(path))?;
    let (width, height) = episode.frame_size();
    Ok(GifSummary {
        frames,
        width,
        height,
        bytes: bytes.len() as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_changed_rectangle_bounds_exactly_the_differing_pixels() {
        let a = Canvas::new(10, 8, 0);
        let mut b = a.clone();
        assert_eq!(changed_rect(&a, &b), None);
        b.pixels[2 * 10 + 3] = 1;
        b.pixels[5 * 10 + 7] = 1;
        assert_eq!(changed_rect(&a, &b), Some((3, 2, 5, 4)));
    }

    #[test]
    fn frames_decode_back_to_the_pictures_drawn() {
        let mut frames = vec![Canvas::new(12, 9, palette::WHITE)];
        for k in 0..3 {
            let mut f = frames[k].clone();
            f.fill_rect(k as i64 * 3, 2, k as i64 * 3 + 2, 5, palette::VEHICLE);
            frames.push(f);
        }
        frames.push(frames[3].clone());
        let mut bytes = Vec::new();
        encode_gif(&mut bytes, frames.clone()).unwrap();
        let decoded = crate::decode::composite_frames(&bytes).unwrap();
        assert_eq!(decoded.len(), frames.len());
        for (d, f) in decoded.iter().zip(&frames) {
            assert_eq!(d, f);
        }
    }
}
