//! Reading a GIF written by [`crate::animation`] back into whole frames (each the picture
//! shown at that point), for tests and checks of what a viewer sees.

use crate::canvas::Canvas;

/// Every frame of `gif` composited over the previous ones (disposal "keep", transparency
/// honoured), as palette indices.
pub fn composite_frames(gif: &[u8]) -> Result<Vec<Canvas>, String> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(gif).map_err(|e| e.to_string())?;
    let (w, h) = (dec.width() as usize, dec.height() as usize);
    let mut screen = Canvas::new(w, h, 0);
    let mut out = Vec::new();
    while let Some(f) = dec.read_next_frame().map_err(|e| e.to_string())? {
        let (fw, left, top) = (f.width as usize, f.left as usize, f.top as usize);
        for (i, &c) in f.buffer.iter().enumerate() {
            if Some(c) == f.transparent {
                continue;
            }
            let (x, y) = (left + i % fw, top + i / fw);
            if x < w && y < h {
                screen.pixels[y * w + x] = c;
            }
        }
        out.push(screen.clone());
    }
    Ok(out)
}
