//! A PNG filmstrip of one rollout: a few frames side by side, each centred on the SDC,
//! with the road edges, road lines, lanes, signals, every valid object's box, the SDC's
//! logged path and its simulated path so far.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::episode::Rollout;
use crate::error::{EvalError, Result};
use crate::map::Polyline;

/// Pixels per frame side.
pub const FRAME_PX: u32 = 420;
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Only fails on malformed font bytes; the embedded DejaVu font is valid.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// World → pixel mapping of one frame.
#[derive(Debug, Clone, Copy)]
struct View {
    cx: f64,
    cy: f64,
    px_per_m: f64,
    half_m: f64,
}

impl View {
    fn px(&self, p: [f64; 2]) -> (i32, i32) {
        let h = FRAME_PX as f64 / 2.0;
        (
            (h + (p[0] - self.cx) * self.px_per_m).round() as i32,
            (h - (p[1] - self.cy) * self.px_per_m).round() as i32,
        )
    }
    fn near(&self, p: [f64; 2]) -> bool {
        (p[0] - self.cx).abs() <= self.half_m * 1.5 && (p[1] - self.cy).abs() <= self.half_m * 1.5
    }
}

fn polyline_style(p: &Polyline) -> Option<ShapeStyle> {
    let c = match p.kind {
        0..=3 => RGBColor(185, 185, 185),
        5..=8 => RGBColor(150, 150, 150),
        9..=13 => RGBColor(220, 170, 0),
        14..=16 => RGBColor(20, 20, 20),
        18 => RGBColor(120, 160, 210),
        _ => return None,
    };
    let width = if p.is_road_edge() { 2 } else { 1 };
    Some(c.stroke_width(width))
}

fn draw_err(path: &Path) -> impl Fn(String) -> EvalError + '_ {
    move |message| {
        EvalError::Plot(plot::PlotError::Draw {
            path: path.to_path_buf(),
            message,
        })
    }
}

fn draw_frame(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    r: &Rollout,
    t: usize,
    view_m: f64,
) -> std::result::Result<(), String> {
    let e = |x: DrawingAreaErrorKind<_>| x.to_string();
    let traj = &r.sim;
    let sdc = r.scene.sdc_index();
    let centre = {
        let s = traj.kinematic(sdc, t);
        if s.valid {
            [s.x as f64, s.y as f64]
        } else {
            r.map.sdc_log_path.first().copied().unwrap_or([0.0, 0.0])
        }
    };
    let view = View {
        cx: centre[0],
        cy: centre[1],
        px_per_m: FRAME_PX as f64 / view_m,
        half_m: view_m / 2.0,
    };
    area.fill(&WHITE).map_err(e)?;
    for p in &r.map.polylines {
        let Some(style) = polyline_style(p) else {
            continue;
        };
        if !p.points.iter().any(|&q| view.near(q)) {
            continue;
        }
        let pts: Vec<(i32, i32)> = p.points.iter().map(|&q| view.px(q)).collect();
        area.draw(&PathElement::new(pts, style)).map_err(e)?;
    }
    let log_path: Vec<(i32, i32)> = r.map.sdc_log_path.iter().map(|&q| view.px(q)).collect();
    area.draw(&PathElement::new(
        log_path,
        RGBColor(0, 158, 115).stroke_width(1),
    ))
    .map_err(e)?;
    let sim_path: Vec<(i32, i32)> = (0..=t)
        .map(|k| traj.kinematic(sdc, k))
        .filter(|s| s.valid)
        .map(|s| view.px([s.x as f64, s.y as f64]))
        .collect();
    area.draw(&PathElement::new(
        sim_path,
        RGBColor(213, 94, 0).stroke_width(2),
    ))
    .map_err(e)?;
    let tl = &r.scene.traffic_lights;
    for l in 0..tl.num_lights {
        let i = tl.idx(l, t);
        if t < tl.num_steps && tl.valid[i] {
            let c = match womd::SignalState::from_i32(tl.state[i]) {
                s if s.is_red() => RGBColor(220, 0, 0),
                womd::SignalState::Caution
                | womd::SignalState::ArrowCaution
                | womd::SignalState::FlashingCaution => RGBColor(240, 180, 0),
                womd::SignalState::Go | womd::SignalState::ArrowGo => RGBColor(0, 170, 0),
                _ => RGBColor(120, 120, 120),
            };
            let p = view.px([tl.stop_x[i] as f64, tl.stop_y[i] as f64]);
            area.draw(&Circle::new(p, 4, c.filled())).map_err(e)?;
        }
    }
    for o in 0..traj.num_objects {
        let b = traj.box_at(o, t);
        if !traj.valid[traj.idx(o, t)] || !view.near([b.x as f64, b.y as f64]) {
            continue;
        }
        let corners: Vec<(i32, i32)> = b
            .corners()
            .iter()
            .map(|c| view.px([c[0] as f64, c[1] as f64]))
            .collect();
        let fill = if o == sdc {
            RGBColor(213, 30, 30)
        } else {
            match r.scene.metadata.object_type[o] {
                2 => RGBColor(230, 159, 0),
                3 => RGBColor(0, 158, 115),
                _ => RGBColor(0, 114, 178),
            }
        };
        area.draw(&Polygon::new(corners.clone(), fill.mix(0.85).filled()))
            .map_err(e)?;
        let mut outline = corners;
        outline.push(outline[0]);
        area.draw(&PathElement::new(outline, BLACK.stroke_width(1)))
            .map_err(e)?;
    }
    let mut label = format!("t = {:.1} s (step {t})", t as f64 * 0.1);
    let w = &r.waymax.steps;
    if w.collision.get(t).copied().unwrap_or(false) {
        label.push_str("  COLLISION");
    }
    if w.offroad.get(t).copied().unwrap_or(false) {
        label.push_str("  OFF-ROAD");
    }
    area.draw(&Text::new(
        label,
        (8, 8),
        (FONT, 16).into_font().color(&BLACK),
    ))
    .map_err(e)?;
    area.draw(&Rectangle::new(
        [(0, 0), (FRAME_PX as i32 - 1, FRAME_PX as i32 - 1)],
        BLACK.stroke_width(1),
    ))
    .map_err(e)?;
    Ok(())
}

/// Draws the frames at `steps` (each a `view_m` × `view_m` window centred on the SDC) side
/// by side into a PNG at `path`.
pub fn write_filmstrip(path: &Path, r: &Rollout, steps: &[usize], view_m: f64) -> Result<()> {
    if steps.is_empty()
        || steps.iter().any(|&t| t >= r.sim.num_steps)
        || view_m.is_nan()
        || view_m <= 0.0
    {
        return Err(EvalError::Input(format!(
            "filmstrip needs steps in 0..{} and a positive view size, got {steps:?} and {view_m}",
            r.sim.num_steps
        )));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(crate::error::io_err(dir))?;
    }
    register_font();
    let err = draw_err(path);
    let root =
        BitMapBackend::new(path, (FRAME_PX * steps.len() as u32, FRAME_PX)).into_drawing_area();
    let panels = root.split_evenly((1, steps.len()));
    for (area, &t) in panels.iter().zip(steps) {
        draw_frame(area, r, t, view_m).map_err(&err)?;
    }
    root.present().map_err(|x| err(x.to_string()))?;
    Ok(())
}

/// Evenly spaced frame steps from the reset step (10) to the last step.
pub fn default_steps(num_steps: usize, frames: usize) -> Vec<usize> {
    let first = sim::env::INIT_STEPS.saturating_sub(1);
    let last = num_steps.saturating_sub(1).max(first);
    if frames <= 1 {
        return vec![last];
    }
    (0..frames)
        .map(|k| first + (last - first) * k / (frames - 1))
        .collect()
}
