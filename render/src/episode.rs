//! One episode drawn for one or more drivers of the same scenario: a fixed view that holds
//! every driver's SDC path and the logged one, the map drawn once, and a frame per step
//! with the objects, signals, the logged SDC as a ghost, the flagged steps highlighted and
//! each panel's metrics beneath it. Panels sit side by side, one per driver.

use eval::metrics::{waymax::sdc_colliders, EpisodeView, Metric, ProtocolResult};
use eval::Rollout;
use sim::env::INIT_STEPS;

use crate::canvas::Canvas;
use crate::error::{RenderError, Result};
use crate::palette::{self, Colour};
use crate::text::Font;

/// Seconds per step (WOMD's 10 Hz).
const STEP_S: f64 = 0.1;
/// Gap between panels (pixels).
const GAP_PX: usize = 4;
/// Lines of text beneath each panel's map.
const FOOTER_LINES: i64 = 3;

/// One driver's rollout and how its panel is titled.
#[derive(Debug, Clone, Copy)]
pub struct Panel<'a> {
    /// The rollout drawn.
    pub rollout: &'a Rollout,
    /// The panel's title (driver and seed).
    pub label: &'a str,
}

/// Sizes of the pictures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Side of each panel's square map view (pixels).
    pub map_px: usize,
    /// Room around the paths the view must hold (m).
    pub margin_m: f64,
    /// The smallest side of the view (m), so a stopped SDC is not drawn huge.
    pub min_span_m: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            map_px: 400,
            margin_m: 12.0,
            min_span_m: 50.0,
        }
    }
}

/// World → pixel mapping of the fixed view.
#[derive(Debug, Clone, Copy, PartialEq)]
struct View {
    cx: f64,
    cy: f64,
    px_per_m: f64,
    half_px: f64,
}

impl View {
    fn fit(points: impl Iterator<Item = [f64; 2]>, opts: &Options) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points.filter(|p| p[0].is_finite() && p[1].is_finite()) {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let span = ((hi[0] - lo[0]).max(hi[1] - lo[1]) + 2.0 * opts.margin_m).max(opts.min_span_m);
        Self {
            cx: (lo[0] + hi[0]) / 2.0,
            cy: (lo[1] + hi[1]) / 2.0,
            px_per_m: opts.map_px as f64 / span,
            half_px: opts.map_px as f64 / 2.0,
        }
    }

    fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.half_px + (p[0] - self.cx) * self.px_per_m,
            self.half_px - (p[1] - self.cy) * self.px_per_m,
        ]
    }

    fn px32(&self, p: [f32; 2]) -> [f64; 2] {
        self.px([p[0] as f64, p[1] as f64])
    }
}

/// What a panel flags at each step, from its protocol results.
#[derive(Debug, Clone, Default)]
struct StepMarks {
    /// Either protocol flags a collision; the objects the SDC's box overlaps.
    colliders: Vec<Option<Vec<usize>>>,
    /// Waymax's off-road rule.
    offroad: Vec<bool>,
    /// The study protocol's off-road rule.
    offroad_study: Vec<bool>,
    /// Either protocol flags a red-light violation.
    red_light: Vec<bool>,
}

impl StepMarks {
    fn of(r: &Rollout) -> Self {
        let n = r.sim.num_steps;
        let flag = |v: &[bool], t: usize| v.get(t).copied().unwrap_or(false);
        let (w, s) = (&r.waymax.steps, &r.study.steps);
        let view = EpisodeView {
            scene: &r.scene,
            sim: &r.sim,
            map: &r.map,
        };
        Self {
            colliders: (0..n)
                .map(|t| {
                    (flag(&w.collision, t) || flag(&s.collision, t))
                        .then(|| sdc_colliders(&view, t).collect())
                })
                .collect(),
            offroad: (0..n).map(|t| flag(&w.offroad, t)).collect(),
            offroad_study: (0..n).map(|t| flag(&s.offroad, t)).collect(),
            red_light: (0..n)
                .map(|t| flag(&w.red_light, t) || flag(&s.red_light, t))
                .collect(),
        }
    }
}

/// A panel ready to draw.
struct Prepared<'a> {
    panel: Panel<'a>,
    colour: Colour,
    marks: StepMarks,
    footer: [String; 2],
}

/// An episode's panels, their shared view and map, ready to draw frame by frame.
pub struct Episode<'a> {
    panels: Vec<Prepared<'a>>,
    view: View,
    map_layer: Canvas,
    event_actor: Option<usize>,
    opts: Options,
    font: Font,
    small: Font,
}

impl std::fmt::Debug for Episode<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Episode")
            .field("panels", &self.panels.len())
            .field("view", &self.view)
            .finish()
    }
}

/// The time of the first flagged step of `flags` ("4.3 s"), or "–".
fn first_step(flags: &[bool]) -> String {
    match flags.iter().position(|&f| f) {
        Some(t) => format!("{:.1} s", t as f64 * STEP_S),
        None => "–".to_string(),
    }
}

fn footer(r: &Rollout) -> [String; 2] {
    let line = |name: &str, p: &ProtocolResult| {
        let fault = match p.collision_at_fault {
            Some(true) => " at fault",
            Some(false) => " not at fault",
            None => "",
        };
        let prog = p.values[Metric::Progression.index()]
            .map_or("–".to_string(), |v| format!("{v:.0} m"));
        format!(
            "{name}: collision {}{fault} · off-road {} · red {} · {prog}",
            first_step(&p.steps.collision),
            first_step(&p.steps.offroad),
            first_step(&p.steps.red_light),
        )
    };
    let mut study = line("study", &r.study);
    if let Some(f) = &r.failure {
        let at = f.step.map_or("before the first step".to_string(), |s| {
            format!("at step {s}")
        });
        study = format!("FAILED {at}: {} · {study}", f.reason);
    }
    [study, line("waymax", &r.waymax)]
}

impl<'a> Episode<'a> {
    /// Prepares `panels` (one scenario, any drivers); `event_actor` is the scene index of the
    /// generator's event actor, ringed in every frame where it is valid.
    pub fn new(panels: &[Panel<'a>], event_actor: Option<usize>, opts: Options) -> Result<Self> {
        let first = panels
            .first()
            .ok_or_else(|| RenderError::Input("no panel to draw".into()))?
            .rollout;
        for p in panels {
            let r = p.rollout;
            if r.scenario_id != first.scenario_id || r.sim.num_steps != first.sim.num_steps {
                return Err(RenderError::Input(format!(
                    "panels of different episodes: {} ({} steps) and {} ({} steps)",
                    first.scenario_id, first.sim.num_steps, r.scenario_id, r.sim.num_steps
                )));
            }
        }
        if first.sim.num_steps <= INIT_STEPS {
            return Err(RenderError::Input(format!(
                "{}: {} steps, nothing simulated after the reset step",
                first.scenario_id, first.sim.num_steps
            )));
        }
        let sizes_ok = opts.min_span_m.is_finite()
            && opts.min_span_m > 0.0
            && opts.margin_m.is_finite()
            && opts.margin_m >= 0.0;
        if opts.map_px < 64 || !sizes_ok {
            return Err(RenderError::Input(format!(
                "view of {} px, {} m margin, {} m span: need ≥ 64 px and positive sizes",
                opts.map_px, opts.margin_m, opts.min_span_m
            )));
        }
        let reset = INIT_STEPS - 1;
        let mut points: Vec<[f64; 2]> = first.map.sdc_log_path.clone();
        for p in panels {
            let (traj, sdc) = (&p.rollout.sim, p.rollout.scene.sdc_index());
            points.extend(
                (reset..traj.num_steps)
                    .map(|t| traj.kinematic(sdc, t))
                    .filter(|s| s.valid)
                    .map(|s| [s.x as f64, s.y as f64]),
            );
        }
        if points.is_empty() {
            // No valid SDC position at all: show the whole map.
            points.extend(
                first
                    .map
                    .polylines
                    .iter()
                    .flat_map(|p| p.points.iter().copied()),
            );
        }
        let view = View::fit(points.into_iter(), &opts);
        let map_layer = map_layer(first, &view, opts.map_px);
        let panels = panels
            .iter()
            .enumerate()
            .map(|(k, &panel)| Prepared {
                panel,
                colour: palette::driver(k),
                marks: StepMarks::of(panel.rollout),
                footer: footer(panel.rollout),
            })
            .collect();
        Ok(Self {
            panels,
            view,
            map_layer,
            event_actor,
            opts,
            font: Font::new(13.0),
            small: Font::new(11.0),
        })
    }

    /// The steps one frame each is drawn for: every simulated step, 11..=90.
    pub fn steps(&self) -> std::ops::Range<usize> {
        INIT_STEPS..self.panels[0].panel.rollout.sim.num_steps
    }

    /// Pixel size of one panel (map and footer).
    pub fn panel_size(&self) -> (usize, usize) {
        (self.opts.map_px, self.opts.map_px + self.footer_px())
    }

    fn footer_px(&self) -> usize {
        (FOOTER_LINES * self.small.line_px + 6) as usize
    }

    /// Pixel size of a whole frame (every panel side by side).
    pub fn frame_size(&self) -> (usize, usize) {
        let (w, h) = self.panel_size();
        let n = self.panels.len();
        (n * w + (n - 1) * GAP_PX, h)
    }

    /// Panels (drivers) side by side.
    pub fn panel_count(&self) -> usize {
        self.panels.len()
    }

    /// The first step each panel's episode flags a collision (either protocol).
    pub fn first_collision(&self) -> Vec<Option<usize>> {
        self.panels
            .iter()
            .map(|p| p.marks.colliders.iter().position(Option::is_some))
            .collect()
    }

    /// Every panel at step `t`, side by side.
    pub fn frame(&mut self, t: usize) -> Canvas {
        let (w, h) = self.frame_size();
        let mut out = Canvas::new(w, h, palette::BLACK);
        for k in 0..self.panels.len() {
            let panel = self.panel(k, t);
            out.blit(&panel, k * (self.opts.map_px + GAP_PX), 0);
        }
        out
    }

    /// Panel `k` at step `t`: its map view above its footer.
    pub fn panel(&mut self, k: usize, t: usize) -> Canvas {
        let (w, h) = self.panel_size();
        let mut c = Canvas::new(w, h, palette::PANEL);
        let map = self.map_view(k, t);
        c.blit(&map, 0, 0);
        self.draw_footer(&mut c, k);
        c
    }

    /// Panel `k`'s map view at step `t` (clipped to the square).
    fn map_view(&mut self, k: usize, t: usize) -> Canvas {
        let mut c = self.map_layer.clone();
        let view = self.view;
        let p = &self.panels[k];
        let r = p.panel.rollout;
        let (traj, sdc) = (&r.sim, r.scene.sdc_index());
        let t = t.min(traj.num_steps - 1);
        let path: Vec<[f64; 2]> = (INIT_STEPS - 1..=t)
            .map(|k| traj.kinematic(sdc, k))
            .filter(|s| s.valid)
            .map(|s| view.px([s.x as f64, s.y as f64]))
            .collect();
        c.polyline(&path, 2, p.colour);
        draw_signals(&mut c, r, t, &view);
        if let Some(e) = self.event_actor.filter(|&e| e < traj.num_objects) {
            if traj.valid[traj.idx(e, t)] {
                let b = traj.box_at(e, t);
                let centre = view.px([b.x as f64, b.y as f64]);
                let radius = 0.5 * (b.length.hypot(b.width) as f64) * view.px_per_m + 5.0;
                c.ring(centre, radius, 2, palette::EVENT);
                self.small.label(
                    &mut c,
                    (centre[0] + radius) as i64,
                    (centre[1] - radius) as i64,
                    "event",
                    palette::WHITE,
                    palette::EVENT,
                );
            }
        }
        let colliders = p.marks.colliders[t].as_deref().unwrap_or(&[]);
        for o in 0..traj.num_objects {
            if o == sdc || !traj.valid[traj.idx(o, t)] {
                continue;
            }
            let corners = traj.box_at(o, t).corners().map(|q| view.px32(q));
            c.fill_polygon(&corners, object_colour(r.scene.metadata.object_type[o]));
            let (width, colour) = if colliders.contains(&o) {
                (3, palette::COLLISION)
            } else {
                (1, palette::BLACK)
            };
            c.outline(&corners, width, colour);
        }
        let log = &r.scene.log;
        if t < log.num_steps && log.valid[log.idx(sdc, t)] {
            let ghost = log.box_at(sdc, t).corners().map(|q| view.px32(q));
            c.outline(&ghost, 2, palette::GHOST);
        }
        if traj.valid[traj.idx(sdc, t)] {
            let corners = traj.box_at(sdc, t).corners().map(|q| view.px32(q));
            c.fill_polygon(&corners, p.colour);
            if p.marks.offroad[t] {
                c.outline(&corners, 3, palette::OFFROAD);
            } else if p.marks.offroad_study[t] {
                c.outline(&corners, 2, palette::GREY_TEXT);
            } else {
                c.outline(&corners, 1, palette::BLACK);
            }
        }
        self.header(&mut c, k, t);
        c
    }

    fn header(&mut self, c: &mut Canvas, k: usize, t: usize) {
        let p = &self.panels[k];
        let last = p.panel.rollout.sim.num_steps - 1;
        let x = self
            .font
            .label(c, 4, 4, p.panel.label, palette::WHITE, p.colour);
        let clock = format!("step {t}/{last} · {:.1} s", t as f64 * STEP_S);
        self.font
            .label(c, x + 4, 4, &clock, palette::BLACK, palette::WHITE);
        let mut y = 4 + self.font.line_px + 6;
        let marks = [
            (
                p.marks.colliders[t].is_some(),
                "COLLISION",
                palette::COLLISION,
            ),
            (p.marks.offroad[t], "OFF-ROAD", palette::OFFROAD),
            (
                p.marks.offroad_study[t] && !p.marks.offroad[t],
                "off-road (study rule)",
                palette::GREY_TEXT,
            ),
            (p.marks.red_light[t], "RED LIGHT", palette::SIGNAL_RED),
        ];
        for (on, text, bg) in marks {
            if on {
                self.font.label(c, 4, y, text, palette::WHITE, bg);
                y += self.font.line_px + 5;
            }
        }
        // Scale bar, bottom left of the map.
        let bar_m = if self.view.px_per_m * 20.0 > 40.0 {
            20.0
        } else {
            50.0
        };
        let (x0, y0) = (8.0, self.opts.map_px as f64 - 10.0);
        c.line(
            [x0, y0],
            [x0 + bar_m * self.view.px_per_m, y0],
            2,
            palette::BLACK,
        );
        self.small.draw(
            c,
            x0 as i64,
            y0 as i64 - self.small.line_px - 1,
            &format!("{bar_m:.0} m"),
            palette::BLACK,
        );
    }

    fn draw_footer(&mut self, c: &mut Canvas, k: usize) {
        let y0 = self.opts.map_px as i64 + 3;
        let p = &self.panels[k];
        let lh = self.small.line_px;
        let legend = "filled: SDC and its path · green outline: logged SDC";
        let lines = [&p.footer[0], &p.footer[1]];
        for (i, text) in lines.into_iter().enumerate() {
            self.small
                .draw(c, 4, y0 + i as i64 * lh, text, palette::BLACK);
        }
        self.small
            .draw(c, 4, y0 + 2 * lh, legend, palette::GREY_TEXT);
    }
}

fn object_colour(kind: i32) -> Colour {
    match kind {
        1 => palette::VEHICLE,
        2 => palette::PEDESTRIAN,
        3 => palette::CYCLIST,
        _ => palette::OTHER,
    }
}

fn draw_signals(c: &mut Canvas, r: &Rollout, t: usize, view: &View) {
    let tl = &r.scene.traffic_lights;
    if t >= tl.num_steps {
        return;
    }
    for l in 0..tl.num_lights {
        let i = tl.idx(l, t);
        if !tl.valid[i] {
            continue;
        }
        let colour = match womd::SignalState::from_i32(tl.state[i]) {
            s if s.is_red() => palette::SIGNAL_RED,
            womd::SignalState::Caution
            | womd::SignalState::ArrowCaution
            | womd::SignalState::FlashingCaution => palette::SIGNAL_AMBER,
            womd::SignalState::Go | womd::SignalState::ArrowGo => palette::SIGNAL_GREEN,
            _ => palette::SIGNAL_UNKNOWN,
        };
        let p = view.px([tl.stop_x[i] as f64, tl.stop_y[i] as f64]);
        c.disc(p, 4.5, colour);
        c.ring(p, 5.0, 1, palette::BLACK);
    }
}

/// The map of `r`'s scenario in `view`: lanes, road lines, edges, crosswalks, the logged
/// SDC path.
fn map_layer(r: &Rollout, view: &View, side: usize) -> Canvas {
    let mut c = Canvas::new(side, side, palette::WHITE);
    let style = |kind: i32| -> Option<(u32, Colour)> {
        Some(match kind {
            0..=3 => (1, palette::LANE),
            6..=8 => (1, palette::LINE_WHITE),
            9..=13 => (1, palette::LINE_YELLOW),
            15 | 16 => (2, palette::ROAD_EDGE),
            17 | 19 | 20 => (1, palette::MINOR),
            18 => (1, palette::CROSSWALK),
            _ => return None,
        })
    };
    // Lanes first, so lines and edges draw over them.
    let mut order: Vec<&eval::map::Polyline> = r.map.polylines.iter().collect();
    order.sort_by_key(|p| !p.is_lane());
    for p in order {
        let Some((width, colour)) = style(p.kind) else {
            continue;
        };
        let pts: Vec<[f64; 2]> = p.points.iter().map(|&q| view.px(q)).collect();
        if p.kind == 18 {
            c.outline(&pts, width, colour);
        } else {
            c.polyline(&pts, width, colour);
        }
    }
    let log: Vec<[f64; 2]> = r.map.sdc_log_path.iter().map(|&q| view.px(q)).collect();
    c.polyline(&log, 1, palette::GHOST);
    c
}
