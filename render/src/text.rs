//! Text in the embedded DejaVu Sans, rasterised once per glyph and size and stamped into a
//! [`Canvas`] without anti-aliasing (a coverage threshold), so text stays in the palette.

use std::collections::HashMap;

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _};

use crate::canvas::Canvas;
use crate::palette::Colour;

/// Coverage above which a pixel takes the text colour: low enough that the one-pixel
/// crossbars of `f` and `t` at 11 px (coverage ≈ 0.3) are kept.
const INK: f32 = 0.25;

struct Glyph {
    /// Offset of the bitmap's top-left from the pen position at the baseline's top.
    left: i64,
    top: i64,
    width: usize,
    height: usize,
    ink: Vec<bool>,
    advance: f64,
}

/// Glyphs of one pixel size, made on first use.
pub struct Font {
    font: FontRef<'static>,
    scale: PxScale,
    glyphs: HashMap<char, Glyph>,
    /// Line height in pixels.
    pub line_px: i64,
}

impl std::fmt::Debug for Font {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Font")
            .field("line_px", &self.line_px)
            .finish()
    }
}

impl Font {
    /// DejaVu Sans at `px` pixels.
    pub fn new(px: f32) -> Self {
        // The embedded font's bytes are valid; only a corrupt build could fail here.
        let font = FontRef::try_from_slice(dejavu::sans::regular()).expect("embedded DejaVu Sans");
        let scale = PxScale::from(px);
        let s = font.as_scaled(scale);
        let line_px = (s.ascent() - s.descent() + s.line_gap()).ceil() as i64;
        Self {
            font,
            scale,
            glyphs: HashMap::new(),
            line_px,
        }
    }

    fn glyph(&mut self, ch: char) -> &Glyph {
        let (font, scale) = (&self.font, self.scale);
        self.glyphs.entry(ch).or_insert_with(|| {
            let s = font.as_scaled(scale);
            let id = font.glyph_id(ch);
            let advance = s.h_advance(id) as f64;
            let g = id.with_scale_and_position(scale, ab_glyph::point(0.0, s.ascent()));
            let Some(outline) = font.outline_glyph(g) else {
                return Glyph {
                    left: 0,
                    top: 0,
                    width: 0,
                    height: 0,
                    ink: Vec::new(),
                    advance,
                };
            };
            let b = outline.px_bounds();
            let (width, height) = (b.width() as usize, b.height() as usize);
            let mut ink = vec![false; width * height];
            outline.draw(|x, y, c| {
                let (x, y) = (x as usize, y as usize);
                if x < width && y < height && c > INK {
                    ink[y * width + x] = true;
                }
            });
            Glyph {
                left: b.min.x as i64,
                top: b.min.y as i64,
                width,
                height,
                ink,
                advance,
            }
        })
    }

    /// The width of `text` in pixels.
    pub fn width(&mut self, text: &str) -> i64 {
        text.chars()
            .map(|c| self.glyph(c).advance)
            .sum::<f64>()
            .ceil() as i64
    }

    /// Draws `text` with its line's top-left at (`x`, `y`); returns the pen's end x.
    pub fn draw(&mut self, canvas: &mut Canvas, x: i64, y: i64, text: &str, c: Colour) -> i64 {
        let mut pen = x as f64;
        for ch in text.chars() {
            let g = self.glyph(ch);
            let gx = pen.round() as i64 + g.left;
            for row in 0..g.height {
                for col in 0..g.width {
                    if g.ink[row * g.width + col] {
                        let (px, py) = (gx + col as i64, y + g.top + row as i64);
                        if px >= 0 && py >= 0 {
                            let (px, py) = (px as usize, py as usize);
                            if px < canvas.width && py < canvas.height {
                                canvas.pixels[py * canvas.width + px] = c;
                            }
                        }
                    }
                }
            }
            pen += g.advance;
        }
        pen.ceil() as i64
    }

    /// Draws `text` on a filled box `pad` pixels larger than it; returns the box's right edge.
    pub fn label(
        &mut self,
        canvas: &mut Canvas,
        x: i64,
        y: i64,
        text: &str,
        fg: Colour,
        bg: Colour,
    ) -> i64 {
        const PAD: i64 = 3;
        let w = self.width(text);
        canvas.fill_rect(x, y, x + w + 2 * PAD, y + self.line_px + PAD, bg);
        self.draw(canvas, x + PAD, y + PAD / 2, text, fg);
        x + w + 2 * PAD
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_inks_inside_its_measured_box_and_wider_text_measures_wider() {
        let mut f = Font::new(14.0);
        let mut c = Canvas::new(200, 40, 0);
        let end = f.draw(&mut c, 10, 5, "COLLISION t = 4.3 s", 1);
        assert_eq!(end, 10 + f.width("COLLISION t = 4.3 s"));
        let inked: Vec<(usize, usize)> = (0..40)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == Some(1))
            .collect();
        assert!(inked.len() > 100, "{}", inked.len());
        assert!(inked
            .iter()
            .all(|&(x, y)| x >= 10 && (x as i64) <= end && y >= 5 && (y as i64) < 5 + f.line_px));
        assert!(f.width("WWW") > f.width("iii"));
        assert_eq!(f.width(""), 0);
        // The one-pixel crossbars of `f` and `t` at the footer's 11 px survive the threshold:
        // some row of each glyph is inked across at least 3 pixels.
        let mut small = Font::new(11.0);
        for ch in ["f", "t"] {
            let mut c = Canvas::new(20, 20, 0);
            small.draw(&mut c, 2, 2, ch, 1);
            let widest = (0..20)
                .map(|y| (0..20).filter(|&x| c.get(x, y) == Some(1)).count())
                .max()
                .unwrap();
            assert!(widest >= 3, "{ch}: widest inked row {widest} px");
        }
        // A glyph the font lacks advances without ink instead of failing.
        let mut c = Canvas::new(50, 30, 0);
        f.draw(&mut c, 0, 0, "\u{10FFFD}", 1);
    }
}
