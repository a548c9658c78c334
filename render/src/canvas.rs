//! An indexed-colour raster (one palette byte a pixel) and the few primitives the pictures
//! need: clipped lines of a given width, filled and outlined polygons, discs, rectangles.
//! Coordinates are pixels as `f64`, y down; nothing is anti-aliased, so every pixel holds
//! one palette colour exactly.

use crate::palette::Colour;

/// A `width × height` picture of palette indices, row by row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `height` rows of `width` indices.
    pub pixels: Vec<Colour>,
}

impl Canvas {
    /// A canvas filled with `fill`.
    pub fn new(width: usize, height: usize, fill: Colour) -> Self {
        Self {
            width,
            height,
            pixels: vec![fill; width * height],
        }
    }

    /// The colour at (`x`, `y`); `None` outside.
    pub fn get(&self, x: usize, y: usize) -> Option<Colour> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    #[inline]
    fn put(&mut self, x: i64, y: i64, c: Colour) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = c;
        }
    }

    /// Fills the pixels `x0..x1 × y0..y1` (clipped).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Colour) {
        let (x0, x1) = (x0.max(0) as usize, x1.clamp(0, self.width as i64) as usize);
        let (y0, y1) = (y0.max(0) as usize, y1.clamp(0, self.height as i64) as usize);
        if x0 >= x1 {
            return;
        }
        for y in y0..y1 {
            self.pixels[y * self.width + x0..y * self.width + x1].fill(c);
        }
    }

    /// Copies `src` into this canvas with its top-left corner at (`x`, `y`) (clipped).
    pub fn blit(&mut self, src: &Canvas, x: usize, y: usize) {
        if x >= self.width || y >= self.height {
            return;
        }
        let w = src.width.min(self.width - x);
        for row in 0..src.height.min(self.height - y) {
            let to = (y + row) * self.width + x;
            self.pixels[to..to + w].copy_from_slice(&src.pixels[row * src.width..][..w]);
        }
    }

    /// A straight line `width` pixels thick from `a` to `b`, clipped to the canvas.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], width: u32, c: Colour) {
        let pad = width as f64;
        let Some((a, b)) = clip(
            a,
            b,
            -pad,
            -pad,
            self.width as f64 + pad,
            self.height as f64 + pad,
        ) else {
            return;
        };
        let (mut x, mut y) = (a[0].round() as i64, a[1].round() as i64);
        let (x1, y1) = (b[0].round() as i64, b[1].round() as i64);
        let (dx, dy) = ((x1 - x).abs(), -(y1 - y).abs());
        let (sx, sy) = (if x < x1 { 1 } else { -1 }, if y < y1 { 1 } else { -1 });
        let (lo, hi) = (-((width as i64 - 1) / 2), width as i64 / 2);
        let mut err = dx + dy;
        loop {
            if width <= 1 {
                self.put(x, y, c);
            } else {
                for oy in lo..=hi {
                    for ox in lo..=hi {
                        self.put(x + ox, y + oy, c);
                    }
                }
            }
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Lines through consecutive points.
    pub fn polyline(&mut self, points: &[[f64; 2]], width: u32, c: Colour) {
        for w in points.windows(2) {
            self.line(w[0], w[1], width, c);
        }
    }

    /// The closed outline of a polygon.
    pub fn outline(&mut self, points: &[[f64; 2]], width: u32, c: Colour) {
        self.polyline(points, width, c);
        if let (Some(&first), Some(&last)) = (points.first(), points.last()) {
            self.line(last, first, width, c);
        }
    }

    /// Fills a simple polygon (even-odd rule, pixel centres), clipped to the canvas.
    pub fn fill_polygon(&mut self, points: &[[f64; 2]], c: Colour) {
        if points.len() < 3 {
            return;
        }
        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in points {
            ymin = ymin.min(p[1]);
            ymax = ymax.max(p[1]);
        }
        let y0 = (ymin - 0.5).ceil().max(0.0) as i64;
        let y1 = (ymax - 0.5).floor().min(self.height as f64 - 1.0) as i64;
        let mut xs: Vec<f64> = Vec::with_capacity(points.len());
        for y in y0..=y1 {
            let yc = y as f64 + 0.5;
            xs.clear();
            for (i, p) in points.iter().enumerate() {
                let q = points[(i + 1) % points.len()];
                if (p[1] <= yc) != (q[1] <= yc) {
                    xs.push(p[0] + (yc - p[1]) / (q[1] - p[1]) * (q[0] - p[0]));
                }
            }
            xs.sort_by(f64::total_cmp);
            for span in xs.chunks_exact(2) {
                let xa = (span[0] - 0.5).ceil() as i64;
                let xb = (span[1] - 0.5).floor() as i64;
                self.fill_rect(xa, y, xb + 1, y + 1, c);
            }
        }
    }

    /// A filled disc of radius `r` pixels.
    pub fn disc(&mut self, centre: [f64; 2], r: f64, c: Colour) {
        let (cx, cy) = (centre[0], centre[1]);
        let y0 = (cy - r).floor() as i64;
        let y1 = (cy + r).ceil() as i64;
        for y in y0..=y1 {
            let dy = y as f64 + 0.5 - cy;
            let h = r * r - dy * dy;
            if h < 0.0 {
                continue;
            }
            let w = h.sqrt();
            self.fill_rect(
                (cx - w - 0.5).ceil() as i64,
                y,
                (cx + w - 0.5).floor() as i64 + 1,
                y + 1,
                c,
            );
        }
    }

    /// A circle `width` pixels thick with outer radius `r`.
    pub fn ring(&mut self, centre: [f64; 2], r: f64, width: u32, c: Colour) {
        let n = ((r * 0.8).ceil() as usize).clamp(12, 64);
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                [centre[0] + r * a.cos(), centre[1] + r * a.sin()]
            })
            .collect();
        self.outline(&pts, width, c);
    }
}

/// Liang–Barsky: the part of segment `a`–`b` inside the rectangle, `None` when none is.
fn clip(
    a: [f64; 2],
    b: [f64; 2],
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
) -> Option<([f64; 2], [f64; 2])> {
    if !(a[0].is_finite() && a[1].is_finite() && b[0].is_finite() && b[1].is_finite()) {
        return None;
    }
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d[0], a[0] - x0),
        (d[0], x1 - a[0]),
        (-d[1], a[1] - y0),
        (d[1], y1 - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    Some((at(t0), at(t1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(c: &Canvas, colour: Colour) -> usize {
        c.pixels.iter().filter(|&&p| p == colour).count()
    }

    #[test]
    fn a_filled_square_covers_exactly_its_pixels() {
        let mut c = Canvas::new(20, 20, 0);
        c.fill_polygon(&[[2.0, 3.0], [12.0, 3.0], [12.0, 8.0], [2.0, 8.0]], 5);
        assert_eq!(count(&c, 5), 10 * 5);
        assert_eq!(c.get(2, 3), Some(5));
        assert_eq!(c.get(11, 7), Some(5));
        assert_eq!(c.get(12, 7), Some(0));
        assert_eq!(c.get(2, 8), Some(0));
    }

    #[test]
    fn a_rotated_box_fills_its_area_to_within_its_perimeter() {
        let mut c = Canvas::new(100, 100, 0);
        let (s, co) = (0.6f64.sin(), 0.6f64.cos());
        let corners: Vec<[f64; 2]> = [[-20.0, -8.0], [20.0, -8.0], [20.0, 8.0], [-20.0, 8.0]]
            .iter()
            .map(|p| [50.0 + p[0] * co - p[1] * s, 50.0 + p[0] * s + p[1] * co])
            .collect();
        c.fill_polygon(&corners, 3);
        let area = 40.0 * 16.0;
        let n = count(&c, 3) as f64;
        assert!(
            (n - area).abs() < 0.5 * 2.0 * (40.0 + 16.0),
            "{n} vs {area}"
        );
    }

    #[test]
    fn lines_are_clipped_and_connect_their_end_points() {
        let mut c = Canvas::new(10, 10, 0);
        c.line([-1e9, 5.0], [1e9, 5.0], 1, 7);
        assert_eq!(count(&c, 7), 10);
        let mut c = Canvas::new(10, 10, 0);
        c.line([1.0, 1.0], [8.0, 6.0], 1, 7);
        assert_eq!(c.get(1, 1), Some(7));
        assert_eq!(c.get(8, 6), Some(7));
        assert_eq!(
            count(&c, 7),
            8,
            "one pixel per column of the steep-free line"
        );
        let mut c = Canvas::new(10, 10, 0);
        c.line([f64::NAN, 0.0], [5.0, 5.0], 1, 7);
        c.line([20.0, 20.0], [30.0, 30.0], 3, 7);
        assert_eq!(count(&c, 7), 0);
        let mut c = Canvas::new(10, 10, 0);
        c.line([2.0, 5.0], [7.0, 5.0], 3, 7);
        // A square brush: three rows, one column of cap past each end.
        assert_eq!(count(&c, 7), (6 + 2) * 3);
    }

    #[test]
    fn discs_rings_and_blits_stay_inside_the_canvas() {
        let mut c = Canvas::new(30, 30, 0);
        c.disc([15.0, 15.0], 5.0, 2);
        let n = count(&c, 2) as f64;
        assert!((n - std::f64::consts::PI * 25.0).abs() < 12.0, "{n}");
        c.disc([0.0, 0.0], 50.0, 4);
        assert_eq!(count(&c, 4), 900);
        let mut c = Canvas::new(30, 30, 0);
        c.ring([15.0, 15.0], 10.0, 1, 6);
        assert_eq!(c.get(15, 15), Some(0));
        assert!(count(&c, 6) > 40);
        let mut big = Canvas::new(8, 6, 0);
        let small = Canvas::new(4, 4, 9);
        big.blit(&small, 6, 4);
        assert_eq!(count(&big, 9), 2 * 2);
        assert_eq!(big.get(7, 5), Some(9));
    }
}
