//! The figures (plotters): path map, velocity, spacing, the animated formation flight and the
//! sweep scatter. Each static figure is written as SVG and PNG with the same layout: a title, a
//! subtitle (controller and outcome), the plot, and a legend column on the right that never
//! covers data. Axes are in metres and seconds; colours come from [`super::style`] so UAV k has
//! the same colour in every figure.
//!
//! Output is deterministic: the same inputs give the same bytes (no timestamps, no hash order).

use super::style::{self, size, FONT};
use crate::error::{Error, Result};
use crate::model::Weights;
use crate::output::trace::Trace;
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use crate::tune::score::{ranking, CandidateStats};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Result of drawing onto a plotters backend (any backend error, boxed).
type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A plot area and its legend column.
type Split<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// File stems of a flight's figures inside the output directory.
pub const PATH_MAP: &str = "path_map";
pub const VELOCITY: &str = "velocity";
pub const SPACING: &str = "spacing";
pub const ANIMATION: &str = "formation.gif";
pub const SWEEP: &str = "sweep_scatter";

/// A contact to mark on the path map: time (s), position (m) and a short description. The
/// simulator's own collision (from the [`EpisodeSummary`]) is always marked; this list is for
/// other sources, e.g. the rapier co-simulation's contact record.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMark {
    pub t: f64,
    pub pos: [f64; 2],
    pub what: String,
}

/// rapier's contacts as figure marks, placed at the touching UAV's co-simulated position.
pub fn contact_marks(sc: &Scenario, v: &crate::physics::Validation) -> Vec<ContactMark> {
    let trace = v.cosim_trace.as_ref();
    v.contacts
        .iter()
        .map(|c| {
            let uav = match c.a {
                crate::physics::Body::Uav(i) => i,
                crate::physics::Body::Obstacle(_) => 0,
            };
            let pos = trace
                .filter(|t| t.steps() > 0)
                .map(|t| {
                    t.at(((c.t / sc.sim.dt).round() as usize).min(t.steps() - 1), uav)
                        .x
                })
                .unwrap_or([f64::NAN, f64::NAN]);
            ContactMark {
                t: c.t,
                pos,
                what: c.line(),
            }
        })
        .collect()
}

/// One flight, everything its figures show.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    pub scenario: &'a Scenario,
    pub trace: &'a Trace,
    pub summary: &'a EpisodeSummary,
    /// Extra contacts to mark (see [`ContactMark`]).
    pub contacts: &'a [ContactMark],
}

impl<'a> Flight<'a> {
    pub fn new(scenario: &'a Scenario, trace: &'a Trace, summary: &'a EpisodeSummary) -> Self {
        Self {
            scenario,
            trace,
            summary,
            contacts: &[],
        }
    }

    pub fn with_contacts(mut self, contacts: &'a [ContactMark]) -> Self {
        self.contacts = contacts;
        self
    }

    /// "paper_known, iapf-optimal"; weights that differ from the preset's are shown with at most
    /// four decimals, so a tuned candidate's title fits the figure.
    fn title(&self) -> String {
        let sc = self.scenario;
        let w = sc.controller.weights;
        let short = |x: f64| {
            let s = format!("{x:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            s.to_string()
        };
        let label = match sc.preset {
            Some(p) if w == p.config().weights => p.name().to_string(),
            p => format!(
                "{} (wp = {}, wv = {}, wc = {})",
                p.map_or("custom", |p| p.name()),
                short(w.wp),
                short(w.wv),
                short(w.wc)
            ),
        };
        format!("{}, {label}", sc.name)
    }

    /// One line on how the run ended.
    fn outcome_line(&self) -> String {
        let s = self.summary;
        match s.outcome {
            Outcome::Arrived => format!("arrived, mission time t_f = {:.2} s", s.t_end),
            Outcome::Collided => super::text::collision_line(s)
                .map(|l| format!("collided: {l}"))
                .unwrap_or_else(|| "collided".into()),
            Outcome::Trapped => format!("trapped at t = {:.2} s", s.t_end),
            Outcome::Timeout => format!("timed out at t = {:.2} s", s.t_end),
            Outcome::NumericFault => "numeric fault".into(),
        }
    }

    /// Positions (m) of UAV `i` over the run.
    fn path(&self, i: usize) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
        (0..self.trace.steps()).map(move |k| {
            let x = self.trace.at(k, i).x;
            (x[0], x[1])
        })
    }

    /// Every step at which UAV `i` entered ESCAPE (from the trace's mode column).
    fn escape_entries(&self, i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut prev = crate::control::Mode::Free;
        for k in 0..self.trace.steps() {
            let m = self.trace.at(k, i).mode;
            if m == crate::control::Mode::Escape && prev != crate::control::Mode::Escape {
                out.push(k);
            }
            prev = m;
        }
        out
    }

    /// The simulator's collision (where it happened) followed by the extra contacts.
    fn all_contacts(&self) -> Vec<ContactMark> {
        let mut out = Vec::new();
        if let (Some(c), true) = (self.summary.collision, self.trace.steps() > 0) {
            let last = self.trace.steps() - 1;
            let a = self.trace.at(last, c.uav).x;
            let (pos, what) = match c.kind {
                CollisionKind::UavObstacle => {
                    (a, format!("UAV{} - obstacle {}", c.uav + 1, c.other + 1))
                }
                CollisionKind::UavUav => {
                    let b = self.trace.at(last, c.other).x;
                    (
                        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                        format!("UAV{} - UAV{}", c.uav + 1, c.other + 1),
                    )
                }
            };
            out.push(ContactMark { t: c.t, pos, what });
        }
        out.extend(self.contacts.iter().cloned());
        out
    }
}

/// A figure that can be drawn onto any plotters backend.
enum Figure<'a> {
    PathMap(&'a Flight<'a>),
    Velocity(&'a Flight<'a>),
    Spacing(&'a Flight<'a>),
    Sweep(&'a Sweep<'a>),
}

impl Figure<'_> {
    /// Canvas size in pixels.
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::PathMap(_) => (1120, 940),
            Figure::Velocity(_) => (1200, 860),
            Figure::Spacing(_) => (1200, 700),
            Figure::Sweep(_) => (1100, 900),
        }
    }

    /// `raster` is true for bitmap backends (see [`curve`]).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        match self {
            Figure::PathMap(f) => draw_path_map(root, f, raster),
            Figure::Velocity(f) => draw_velocity(root, f, raster),
            Figure::Spacing(f) => draw_spacing(root, f, raster),
            Figure::Sweep(s) => draw_sweep(root, s),
        }
    }

    /// Writes `<stem>.svg` and `<stem>.png`.
    fn save(&self, stem: &Path) -> Result<Vec<PathBuf>> {
        style::ensure_fonts();
        let dims = self.size();
        let svg = stem.with_extension("svg");
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, dims).into_drawing_area();
            self.draw(&root, false)
                .map_err(|e| Error::io(&svg, format!("cannot draw figure: {e}")))?;
            root.present()
                .map_err(|e| Error::io(&svg, format!("cannot draw figure: {e}")))?;
        }
        std::fs::write(&svg, text).map_err(|e| Error::io(&svg, e))?;
        let png = stem.with_extension("png");
        {
            let root = BitMapBackend::new(&png, dims).into_drawing_area();
            self.draw(&root, true)
                .map_err(|e| Error::io(&png, format!("cannot draw figure: {e}")))?;
            root.present()
                .map_err(|e| Error::io(&png, format!("cannot write PNG: {e}")))?;
        }
        Ok(vec![svg, png])
    }
}

/// Writes `path_map.{svg,png}` into `dir`: trajectories, start and target markers, obstacles and
/// their field radius d0, ESCAPE entries and contacts.
pub fn path_map(dir: &Path, f: &Flight) -> Result<Vec<PathBuf>> {
    Figure::PathMap(f).save(&dir.join(PATH_MAP))
}

/// Writes `velocity.{svg,png}`: vx and vy of every UAV over time with +/- vmax.
pub fn velocity(dir: &Path, f: &Flight) -> Result<Vec<PathBuf>> {
    Figure::Velocity(f).save(&dir.join(VELOCITY))
}

/// Writes `spacing.{svg,png}`: every pairwise distance over time with the desired spacings and
/// the collision distance 2 rho.
pub fn spacing(dir: &Path, f: &Flight) -> Result<Vec<PathBuf>> {
    Figure::Spacing(f).save(&dir.join(SPACING))
}

/// Writes the three static figures and, with `animate`, `formation.gif`; returns every file.
pub fn flight_figures(dir: &Path, f: &Flight, animate: bool) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    let mut out = path_map(dir, f)?;
    out.extend(velocity(dir, f)?);
    out.extend(spacing(dir, f)?);
    if animate {
        let p = dir.join(ANIMATION);
        animation(&p, f)?;
        out.push(p);
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Layout helpers.

const LEGEND_W: u32 = 270;
const MARGIN: u32 = 18;
const X_LABEL: u32 = 62;
const Y_LABEL: u32 = 78;

fn text_style(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, px).into_font()).color(&BLACK)
}

/// White canvas, a title and a subtitle; returns (plot area, legend column).
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
    legend_w: u32,
) -> DrawResult<Split<DB>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = root
        .margin(6, 0, 0, 0)
        .titled(title, text_style(size::TITLE))?;
    let body = body.titled(
        subtitle,
        TextStyle::from((FONT, size::SUBTITLE).into_font()).color(&RGBColor(0x40, 0x40, 0x40)),
    )?;
    let (w, _) = body.dim_in_pixel();
    Ok(body.split_horizontally(w.saturating_sub(legend_w)))
}

/// A legend glyph.
#[derive(Clone, Copy)]
enum Glyph {
    Line(RGBColor),
    Dashed(RGBColor),
    Square(RGBColor),
    /// Black square outline (a reference point).
    SquareOutline,
    Ring(RGBColor),
    Disc(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    /// Light disc with a ring: a field region.
    Field,
    /// No glyph: an indented detail line in a smaller font.
    Note,
}

/// Draws legend rows into the right-hand column, top-aligned; returns the y below the last row.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    heading: &str,
    rows: &[(Glyph, String)],
) -> DrawResult<i32>
where
    DB::ErrorType: 'static,
{
    let row_h = 32;
    let mut y = MARGIN as i32 + 14;
    let x0 = 14;
    area.draw(&Text::new(
        heading.to_string(),
        (x0, y),
        text_style(size::LEGEND).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    y += row_h;
    for (g, label) in rows {
        let (gx, gy) = (x0 + 18, y);
        match *g {
            Glyph::Line(c) => area.draw(&PathElement::new(
                vec![(gx - 16, gy), (gx + 16, gy)],
                c.stroke_width(4),
            ))?,
            Glyph::Dashed(c) => {
                for s in 0..3 {
                    let a = gx - 16 + s * 12;
                    area.draw(&PathElement::new(
                        vec![(a, gy), (a + 7, gy)],
                        c.stroke_width(3),
                    ))?;
                }
            }
            Glyph::Square(c) => area.draw(&Rectangle::new(
                [(gx - 7, gy - 7), (gx + 7, gy + 7)],
                c.filled(),
            ))?,
            Glyph::SquareOutline => area.draw(&Rectangle::new(
                [(gx - 9, gy - 9), (gx + 9, gy + 9)],
                BLACK.stroke_width(3),
            ))?,
            Glyph::Ring(c) => area.draw(&Circle::new((gx, gy), 9, c.stroke_width(3)))?,
            Glyph::Disc(c) => area.draw(&Circle::new((gx, gy), 9, c.filled()))?,
            Glyph::Triangle(c) => {
                area.draw(&TriangleMarker::new((gx, gy), 11, BLACK.filled()))?;
                area.draw(&TriangleMarker::new((gx, gy + 1), 7, c.filled()))?;
            }
            Glyph::Cross(c) => area.draw(&Cross::new((gx, gy), 8, c.stroke_width(4)))?,
            Glyph::Field => {
                area.draw(&Circle::new((gx, gy), 12, style::FIELD.mix(0.12).filled()))?;
                area.draw(&Circle::new((gx, gy), 12, style::FIELD.stroke_width(2)))?;
            }
            Glyph::Note => {
                let ty = y - row_h / 4;
                area.draw(&Text::new(
                    label.clone(),
                    (x0 + 46, ty),
                    text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
                y += row_h * 3 / 4;
                continue;
            }
        }
        area.draw(&Text::new(
            label.clone(),
            (x0 + 46, y),
            text_style(size::LEGEND).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += row_h;
    }
    Ok(y)
}

/// Bounds of a path-map-like figure: every position, start, target and obstacle field ring.
fn map_bounds(f: &Flight) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut add = |p: [f64; 2], r: f64| {
        for a in 0..2 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a] - r);
                hi[a] = hi[a].max(p[a] + r);
            }
        }
    };
    for s in &f.trace.samples {
        add(s.x, 0.0);
    }
    for u in &f.scenario.uavs {
        add(u.start, 0.0);
        add(u.target, f.scenario.sim.arrival_tolerance);
    }
    for o in &f.scenario.obstacles {
        add(o.center, f.scenario.phys.d0.max(o.radius));
    }
    if !lo[0].is_finite() {
        return ([0.0, 0.0], [1.0, 1.0]);
    }
    let pad = 0.04 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
}

/// Expands `lo..hi` so that one metre has the same length in pixels on both axes of an area of
/// `w x h` pixels.
fn equal_aspect(lo: [f64; 2], hi: [f64; 2], w: u32, h: u32) -> ([f64; 2], [f64; 2]) {
    let (sx, sy) = (hi[0] - lo[0], hi[1] - lo[1]);
    let want = w.max(1) as f64 / h.max(1) as f64;
    let (nx, ny) = if sx / sy < want {
        (sy * want, sy)
    } else {
        (sx, sx / want)
    };
    let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
    (
        [cx - nx / 2.0, cy - ny / 2.0],
        [cx + nx / 2.0, cy + ny / 2.0],
    )
}

type MapChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Builds an equal-aspect x-y chart on `area` and returns it with its scale (pixels per metre).
fn map_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: &Flight,
    tick_px: f64,
    axis_px: f64,
) -> DrawResult<(MapChart<'a, DB>, f64)>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = map_bounds(f);
    let (w, h) = area.dim_in_pixel();
    let (lo, hi) = equal_aspect(
        lo,
        hi,
        w.saturating_sub(2 * MARGIN + Y_LABEL),
        h.saturating_sub(2 * MARGIN + X_LABEL),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .axis_desc_style((FONT, axis_px))
        .label_style((FONT, tick_px))
        .light_line_style(style::GRID)
        .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
        .max_light_lines(1)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(10)
        .y_labels(10)
        .draw()?;
    let (xr, _) = chart.plotting_area().get_pixel_range();
    let px_per_m = (xr.end - xr.start) as f64 / (hi[0] - lo[0]);
    Ok((chart, px_per_m))
}

/// Obstacles: light field disc of radius d0 with its ring, the body, and a name.
fn draw_obstacles<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    f: &Flight,
    px_per_m: f64,
    names: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let d0 = f.scenario.phys.d0;
    let px = |m: f64| ((m * px_per_m).round() as i32).max(2);
    for o in &f.scenario.obstacles {
        let c = (o.center[0], o.center[1]);
        chart.draw_series(std::iter::once(Circle::new(
            c,
            px(d0),
            style::FIELD.mix(0.10).filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            c,
            px(d0),
            style::FIELD.stroke_width(2),
        )))?;
    }
    for (k, o) in f.scenario.obstacles.iter().enumerate() {
        let c = (o.center[0], o.center[1]);
        chart.draw_series(std::iter::once(Circle::new(
            c,
            px(o.radius),
            style::OBSTACLE.filled(),
        )))?;
        if names {
            let off = px(o.radius) + 6;
            chart.draw_series(std::iter::once(
                EmptyElement::at(c)
                    + Text::new(
                        format!("obstacle {}", k + 1),
                        (off, off),
                        text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Top)),
                    ),
            ))?;
        }
    }
    Ok(())
}

fn draw_path_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Flight,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let (plot, leg) = frame(
        root,
        &format!("Path map: {}", f.title()),
        &f.outcome_line(),
        LEGEND_W,
    )?;
    let (mut chart, ppm) = map_chart(&plot, f, size::TICK, size::AXIS)?;
    draw_obstacles(&mut chart, f, ppm, true)?;
    let tol_px = ((f.scenario.sim.arrival_tolerance * ppm).round() as i32).max(4);
    for i in 0..n {
        curve(
            &mut chart,
            &thin(f.path(i), ppm, ppm, 2.0),
            style::uav_color(i),
            3,
            raster,
        )?;
    }
    for (i, u) in f.scenario.uavs.iter().enumerate() {
        let c = style::uav_color(i);
        chart.draw_series(std::iter::once(
            EmptyElement::at((u.start[0], u.start[1]))
                + Rectangle::new([(-7, -7), (7, 7)], c.filled()),
        ))?;
        chart.draw_series(std::iter::once(Circle::new(
            (u.target[0], u.target[1]),
            tol_px,
            c.stroke_width(3),
        )))?;
    }
    for i in 0..n {
        let c = style::uav_color(i);
        for k in f.escape_entries(i) {
            let x = f.trace.at(k, i).x;
            chart.draw_series(std::iter::once(TriangleMarker::new(
                (x[0], x[1]),
                11,
                BLACK.filled(),
            )))?;
            chart.draw_series(std::iter::once(TriangleMarker::new(
                (x[0], x[1]),
                7,
                c.filled(),
            )))?;
        }
    }
    let contacts = f.all_contacts();
    for c in &contacts {
        chart.draw_series(std::iter::once(Cross::new(
            (c.pos[0], c.pos[1]),
            10,
            style::CONTACT.stroke_width(4),
        )))?;
    }

    let mut rows: Vec<(Glyph, String)> = (0..n)
        .map(|i| (Glyph::Line(style::uav_color(i)), format!("UAV{}", i + 1)))
        .collect();
    rows.push((Glyph::Square(RGBColor(0x50, 0x50, 0x50)), "start".into()));
    rows.push((
        Glyph::Ring(RGBColor(0x50, 0x50, 0x50)),
        format!("target ({} m)", fmt_num(f.scenario.sim.arrival_tolerance)),
    ));
    let entries: Vec<Vec<usize>> = (0..n).map(|i| f.escape_entries(i)).collect();
    let total: usize = entries.iter().map(Vec::len).sum();
    rows.push((
        Glyph::Triangle(RGBColor(0xFF, 0xFF, 0xFF)),
        format!("ESCAPE entry ({total})"),
    ));
    if n <= 8 {
        // Markers of nearby entries overlap on the map, so the legend also lists them.
        for (i, e) in entries.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
            let mut ts: Vec<String> = e
                .iter()
                .take(2)
                .map(|&k| format!("{:.2}", f.trace.at(k, i).t))
                .collect();
            if e.len() > 2 {
                ts.push(format!("+{}", e.len() - 2));
            }
            rows.push((
                Glyph::Triangle(style::uav_color(i)),
                format!("UAV{} {} s", i + 1, ts.join(", ")),
            ));
        }
    }
    rows.push((
        Glyph::Cross(style::CONTACT),
        format!("contact ({})", contacts.len()),
    ));
    const MAX_CONTACT_ROWS: usize = 4;
    for c in contacts.iter().take(MAX_CONTACT_ROWS) {
        // The legend has room for who touched what; details stay in the text record.
        let who = c.what.split(" at t =").next().unwrap_or(&c.what);
        rows.push((Glyph::Note, format!("{:.2} s: {who}", c.t)));
    }
    if contacts.len() > MAX_CONTACT_ROWS {
        rows.push((
            Glyph::Note,
            format!("and {} more", contacts.len() - MAX_CONTACT_ROWS),
        ));
    }
    if !f.scenario.obstacles.is_empty() {
        rows.push((Glyph::Disc(style::OBSTACLE), "obstacle".into()));
        rows.push((
            Glyph::Field,
            format!("field d0 = {} m", fmt_num(f.scenario.phys.d0)),
        ));
    }
    legend(&leg, "Legend", &rows)?;
    Ok(())
}

/// Time axis of a run (s).
fn t_range(f: &Flight) -> (f64, f64) {
    let t1 = f.trace.samples.last().map(|s| s.t).unwrap_or(1.0);
    (0.0, if t1 > 0.0 { t1 } else { 1.0 })
}

fn draw_velocity<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Flight,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let vmax = f.scenario.phys.vmax;
    let (plot, leg) = frame(
        root,
        &format!("Velocity: {}", f.title()),
        &f.outcome_line(),
        LEGEND_W,
    )?;
    let panels = plot.split_evenly((2, 1));
    let (t0, t1) = t_range(f);
    let lim = vmax * 1.2;
    for (axis, panel) in panels.iter().enumerate() {
        let mut chart = ChartBuilder::on(panel)
            .margin(MARGIN)
            .margin_bottom(if axis == 0 { 4 } else { MARGIN })
            .x_label_area_size(if axis == 0 { 36 } else { X_LABEL })
            .y_label_area_size(Y_LABEL)
            .build_cartesian_2d(t0..t1, -lim..lim)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(if axis == 0 { "vx [m/s]" } else { "vy [m/s]" })
            .axis_desc_style((FONT, size::AXIS))
            .label_style((FONT, size::TICK))
            .light_line_style(style::GRID)
            .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
            .max_light_lines(1)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_labels(12)
            .y_labels(7);
        if axis == 1 {
            mesh.x_desc("time t [s]");
        }
        mesh.draw()?;
        for v in [vmax, -vmax] {
            chart.draw_series(DashedLineSeries::new(
                [(t0, v), (t1, v)],
                12,
                8,
                style::LIMIT.stroke_width(2),
            ))?;
        }
        chart.draw_series(std::iter::once(
            EmptyElement::at((t1, vmax))
                + Text::new(
                    format!("+vmax = {} m/s", fmt_num(vmax)),
                    (-8, 6),
                    text_style(size::NOTE)
                        .color(&style::LIMIT)
                        .pos(Pos::new(HPos::Right, VPos::Top)),
                ),
        ))?;
        let (sx, sy) = scales(&chart);
        for i in 0..n {
            let pts = (0..f.trace.steps()).map(|k| {
                let s = f.trace.at(k, i);
                (s.t, s.v[axis])
            });
            curve(
                &mut chart,
                &thin(pts, sx, sy, 2.0),
                style::uav_color(i),
                2,
                raster,
            )?;
        }
    }
    let mut rows: Vec<(Glyph, String)> = (0..n)
        .map(|i| (Glyph::Line(style::uav_color(i)), format!("UAV{}", i + 1)))
        .collect();
    rows.push((
        Glyph::Dashed(style::LIMIT),
        format!("±vmax ({} m/s)", fmt_num(vmax)),
    ));
    legend(&leg, "Legend", &rows)?;
    Ok(())
}

/// Distinct desired pair distances (m), ascending.
fn desired_levels(sc: &Scenario) -> Vec<f64> {
    let mut lv: Vec<f64> = sc.formation::<f64>().desired;
    lv.sort_by(|a, b| a.total_cmp(b));
    lv.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    lv
}

/// Most pairs the spacing figure names one by one in its legend.
const MAX_PAIR_LEGEND: usize = 12;

fn draw_spacing<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Flight,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let coll = 2.0 * f.scenario.phys.body_radius;
    let (plot, leg) = frame(
        root,
        &format!("Pair spacing: {}", f.title()),
        &f.outcome_line(),
        LEGEND_W,
    )?;
    let (t0, t1) = t_range(f);
    let levels = desired_levels(f.scenario);
    let mut ymax = levels.iter().cloned().fold(coll, f64::max);
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
        .collect();
    let dist = |k: usize, i: usize, j: usize| {
        let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    };
    for k in 0..f.trace.steps() {
        for &(i, j) in &pairs {
            ymax = ymax.max(dist(k, i, j));
        }
    }
    let ymax = ymax * 1.08;
    let mut chart = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d(t0..t1, 0.0..ymax)?;
    chart
        .configure_mesh()
        .x_desc("time t [s]")
        .y_desc("pair distance d_ij [m]")
        .axis_desc_style((FONT, size::AXIS))
        .label_style((FONT, size::TICK))
        .light_line_style(style::GRID)
        .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
        .max_light_lines(1)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(12)
        .y_labels(10)
        .draw()?;
    for &d in &levels {
        chart.draw_series(DashedLineSeries::new(
            [(t0, d), (t1, d)],
            12,
            8,
            style::REFERENCE.stroke_width(2),
        ))?;
    }
    chart.draw_series(LineSeries::new(
        [(t0, coll), (t1, coll)],
        style::LIMIT.stroke_width(2),
    ))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((t1, coll))
            + Text::new(
                format!("collision distance 2ρ = {} m", fmt_num(coll)),
                (-8, -6),
                text_style(size::NOTE)
                    .color(&style::LIMIT)
                    .pos(Pos::new(HPos::Right, VPos::Bottom)),
            ),
    ))?;
    let named = pairs.len() <= MAX_PAIR_LEGEND;
    let (sx, sy) = scales(&chart);
    for (q, &(i, j)) in pairs.iter().enumerate() {
        let c = if named {
            style::pair_color(q)
        } else {
            RGBColor(0x60, 0x60, 0x80)
        };
        let pts = (0..f.trace.steps()).map(move |k| (f.trace.at(k, i).t, dist(k, i, j)));
        curve(&mut chart, &thin(pts, sx, sy, 2.0), c, 2, raster)?;
    }
    let mut rows: Vec<(Glyph, String)> = if named {
        pairs
            .iter()
            .enumerate()
            .map(|(q, &(i, j))| {
                (
                    Glyph::Line(style::pair_color(q)),
                    format!("UAV{}-UAV{}", i + 1, j + 1),
                )
            })
            .collect()
    } else {
        vec![(
            Glyph::Line(RGBColor(0x60, 0x60, 0x80)),
            format!("all {} pairs", pairs.len()),
        )]
    };
    // The desired distances, three per line so long lists stay inside the legend column.
    rows.push((Glyph::Dashed(style::REFERENCE), "desired spacing".into()));
    const PER_LINE: usize = 3;
    const MAX_LINES: usize = 3;
    let chunks: Vec<String> = levels
        .chunks(PER_LINE)
        .map(|c| c.iter().map(|d| fmt_num(*d)).collect::<Vec<_>>().join(", "))
        .collect();
    for (k, c) in chunks.iter().take(MAX_LINES).enumerate() {
        let last = k + 1 == chunks.len().min(MAX_LINES);
        let more = if last && chunks.len() > MAX_LINES {
            ", ..."
        } else {
            ""
        };
        rows.push((
            Glyph::Note,
            format!("{c}{}{more}", if last { " m" } else { "," }),
        ));
    }
    rows.push((
        Glyph::Line(style::LIMIT),
        format!("collision {} m", fmt_num(coll)),
    ));
    legend(&leg, "Pairs", &rows)?;
    Ok(())
}

/// Drops points closer than `min_px` pixels to the last kept one (first and last always kept):
/// thick bitmap lines drawn through thousands of sub-pixel steps turn ragged, and the SVG gets
/// large. `sx`, `sy` are pixels per unit on each axis.
fn thin(
    points: impl Iterator<Item = (f64, f64)>,
    sx: f64,
    sy: f64,
    min_px: f64,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut pending = None;
    for p in points {
        match out.last() {
            Some(&q) if ((p.0 - q.0) * sx).hypot((p.1 - q.1) * sy) < min_px => pending = Some(p),
            _ => {
                out.push(p);
                pending = None;
            }
        }
    }
    out.extend(pending);
    out
}

/// Draws a data curve `width` pixels wide. Vector output gets one polyline; bitmap output gets
/// the same 1-pixel polyline stamped with a square brush, because plotters rasterises wide lines
/// as one mitred polygon whose joints spike on the many short, integer-rounded segments of a
/// trajectory.
fn curve<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    pts: &[(f64, f64)],
    color: RGBColor,
    width: u32,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    if !raster || width <= 1 {
        chart.draw_series(LineSeries::new(
            pts.iter().copied(),
            color.stroke_width(width),
        ))?;
        return Ok(());
    }
    let (sx, sy) = scales(chart);
    let lo = -((width as i32 - 1) / 2);
    let hi = width as i32 / 2;
    for dx in lo..=hi {
        for dy in lo..=hi {
            let (ox, oy) = (dx as f64 / sx, dy as f64 / sy);
            chart.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0 + ox, p.1 + oy)),
                color.stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// Pixels per unit of a chart's x and y axes.
fn scales<DB: DrawingBackend>(chart: &MapChart<'_, DB>) -> (f64, f64) {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (x, y) = (chart.x_range(), chart.y_range());
    (
        (xr.end - xr.start) as f64 / (x.end - x.start),
        (yr.end - yr.start) as f64 / (y.end - y.start),
    )
}

/// Tick label without a useless ".0" ("5", "0.5", "-2.5").
fn tick(x: &f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Short number: at most 3 decimals, trailing zeros dropped ("5", "0.1", "1.414").
fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

// ---------------------------------------------------------------------------------------------
// Animation.

/// At most this many distinct frames (the run is sampled evenly).
const MAX_FRAMES: usize = 60;
/// Delay between frames (ms).
const FRAME_DELAY_MS: u32 = 100;
/// Copies of the last frame, so the final formation stays on screen for a moment.
const HOLD_FRAMES: usize = 8;

/// Writes an animated GIF of the formation flying: obstacles with their fields, the trails so
/// far, the current positions (numbered), the formation links of the graph, and a ring around
/// every UAV that is in ESCAPE.
pub fn animation(path: &Path, f: &Flight) -> Result<()> {
    style::ensure_fonts();
    let dims = (720, 660);
    let steps = f.trace.steps();
    if steps == 0 {
        return Err(Error::Usage("cannot animate an empty trace".into()));
    }
    let stride = steps.div_ceil(MAX_FRAMES).max(1);
    let mut frames: Vec<usize> = (0..steps).step_by(stride).collect();
    if *frames.last().unwrap_or(&0) != steps - 1 {
        frames.push(steps - 1);
    }
    frames.extend(std::iter::repeat_n(steps - 1, HOLD_FRAMES));
    let err = |e: &dyn std::fmt::Display| Error::io(path, format!("cannot write GIF: {e}"));
    let root = BitMapBackend::gif(path, dims, FRAME_DELAY_MS)
        .map_err(|e| err(&e))?
        .into_drawing_area();
    for &k in &frames {
        draw_frame(&root, f, k).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(())
}

fn draw_frame<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Flight, k: usize) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let t = f.trace.at(k, 0).t;
    let (plot, leg) = frame(root, &f.title(), &format!("t = {t:.2} s"), 150)?;
    let (mut chart, ppm) = map_chart(&plot, f, 16.0, 18.0)?;
    draw_obstacles(&mut chart, f, ppm, false)?;
    let tol_px = ((f.scenario.sim.arrival_tolerance * ppm).round() as i32).max(4);
    for (i, u) in f.scenario.uavs.iter().enumerate() {
        chart.draw_series(std::iter::once(Circle::new(
            (u.target[0], u.target[1]),
            tol_px,
            style::uav_color(i).stroke_width(2),
        )))?;
    }
    for i in 0..n {
        curve(
            &mut chart,
            &thin(f.path(i).take(k + 1), ppm, ppm, 2.0),
            style::uav_color(i),
            2,
            true,
        )?;
    }
    for i in 0..n {
        for j in f.scenario.graph.neighbours(i).filter(|&j| j > i) {
            let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                style::LINK.stroke_width(1),
            )))?;
        }
    }
    for i in 0..n {
        let s = f.trace.at(k, i);
        let p = (s.x[0], s.x[1]);
        if s.mode == crate::control::Mode::Escape {
            chart.draw_series(std::iter::once(Circle::new(p, 13, BLACK.stroke_width(3))))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            p,
            7,
            style::uav_color(i).filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(p, 7, BLACK.stroke_width(1))))?;
    }
    let mut rows: Vec<(Glyph, String)> = (0..n)
        .map(|i| (Glyph::Disc(style::uav_color(i)), format!("UAV{}", i + 1)))
        .collect();
    rows.push((Glyph::Ring(BLACK), "ESCAPE".into()));
    rows.push((Glyph::Line(style::LINK), "link".into()));
    legend(&leg, "", &rows)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Sweep scatter.

/// A sweep over the (wp, wv) plane (wc fixed), as plain data so any tuner can draw it.
#[derive(Debug, Clone)]
pub struct Sweep<'a> {
    /// One entry per candidate: `(wp, wv, mean Reward or -inf, collided)`. `-inf` marks a
    /// candidate without a successful episode; `collided` says whether any of its episodes ended
    /// in a collision (drawn as a red cross), otherwise a failed candidate is a grey ring.
    pub points: &'a [(f64, f64, f64, bool)],
    /// Index of the chosen candidate; `None` picks the highest finite Reward.
    pub winner: Option<usize>,
    /// An extra reference point to mark, e.g. the HJB weights `(2, 4)`.
    pub reference: Option<(f64, f64, &'a str)>,
    pub title: &'a str,
}

impl Sweep<'_> {
    fn winner_index(&self) -> Option<usize> {
        self.winner.filter(|&w| w < self.points.len()).or_else(|| {
            self.points
                .iter()
                .enumerate()
                .filter(|(_, p)| p.2.is_finite())
                .fold(None, |best: Option<(usize, f64)>, (i, p)| match best {
                    Some((_, r)) if r >= p.2 => best,
                    _ => Some((i, p.2)),
                })
                .map(|(i, _)| i)
        })
    }
}

/// Writes `sweep_scatter.{svg,png}` into `dir`.
pub fn sweep_scatter(dir: &Path, s: &Sweep) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    Figure::Sweep(s).save(&dir.join(SWEEP))
}

fn draw_sweep<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &Sweep) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let finite: Vec<f64> = s
        .points
        .iter()
        .map(|p| p.2)
        .filter(|r| r.is_finite())
        .collect();
    let (rmin, rmax) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
            (a.min(r), b.max(r))
        });
    let ok = finite.len();
    let collided = s.points.iter().filter(|p| !p.2.is_finite() && p.3).count();
    let failed = s.points.len() - ok - collided;
    let subtitle = format!("{} candidates: {ok} with a finite mean Reward, {collided} collided, {failed} failed otherwise", s.points.len());
    let (plot, leg) = frame(root, s.title, &subtitle, LEGEND_W)?;
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let refpt = s.reference.map(|r| (r.0, r.1));
    for p in s.points.iter().map(|p| (p.0, p.1)).chain(refpt) {
        lo = [lo[0].min(p.0), lo[1].min(p.1)];
        hi = [hi[0].max(p.0), hi[1].max(p.1)];
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let pad = |a: usize| ((hi[a] - lo[a]) * 0.05).max(0.1);
    let (px, py) = (pad(0), pad(1));
    let mut chart = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d((lo[0] - px)..(hi[0] + px), (lo[1] - py)..(hi[1] + py))?;
    chart
        .configure_mesh()
        .x_desc("position weight wp")
        .y_desc("velocity weight wv")
        .axis_desc_style((FONT, size::AXIS))
        .label_style((FONT, size::TICK))
        .light_line_style(style::GRID)
        .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
        .max_light_lines(1)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()?;
    let frac = |r: f64| {
        if rmax > rmin {
            (r - rmin) / (rmax - rmin)
        } else {
            1.0
        }
    };
    // Failures first, so the successful candidates are drawn on top of them.
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| !p.2.is_finite() && !p.3)
            .map(|p| Circle::new((p.0, p.1), 6, style::FAILED.stroke_width(2))),
    )?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| !p.2.is_finite() && p.3)
            .map(|p| Cross::new((p.0, p.1), 6, style::CONTACT.stroke_width(2))),
    )?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| p.2.is_finite())
            .map(|p| Circle::new((p.0, p.1), 7, style::sequential(frac(p.2)).filled())),
    )?;
    // Names go to the legend: in-plot labels of nearby points would overlap.
    if let Some((x, y, _)) = s.reference {
        chart.draw_series(std::iter::once(
            EmptyElement::at((x, y)) + Rectangle::new([(-9, -9), (9, 9)], BLACK.stroke_width(3)),
        ))?;
    }
    let win = s.winner_index();
    if let Some(w) = win {
        let p = s.points[w];
        chart.draw_series(std::iter::once(Circle::new(
            (p.0, p.1),
            15,
            BLACK.stroke_width(3),
        )))?;
    }
    let mut rows = vec![
        (
            Glyph::Disc(style::sequential(0.75)),
            "mean Reward".to_string(),
        ),
        (Glyph::Cross(style::CONTACT), "collided".to_string()),
        (
            Glyph::Ring(style::FAILED),
            "failed, no collision".to_string(),
        ),
    ];
    if let Some(w) = win {
        let p = s.points[w];
        rows.push((Glyph::Ring(BLACK), "winner".into()));
        rows.push((
            Glyph::Note,
            format!("wp = {}, wv = {}", fmt_num(p.0), fmt_num(p.1)),
        ));
        if p.2.is_finite() {
            rows.push((Glyph::Note, format!("mean Reward {:.3}", p.2)));
        }
    }
    if let Some((x, y, label)) = s.reference {
        rows.push((Glyph::SquareOutline, label.to_string()));
        rows.push((
            Glyph::Note,
            format!("wp = {}, wv = {}", fmt_num(x), fmt_num(y)),
        ));
    }
    let below = legend(&leg, "Legend", &rows)?;
    // Colour bar below the legend rows.
    if ok > 0 {
        let top = below + 34;
        let (bh, bx) = (260, 24);
        for q in 0..bh {
            let c = style::sequential(1.0 - q as f64 / (bh - 1) as f64);
            leg.draw(&Rectangle::new(
                [(bx, top + q), (bx + 26, top + q + 1)],
                c.filled(),
            ))?;
        }
        leg.draw(&Rectangle::new(
            [(bx, top), (bx + 26, top + bh)],
            BLACK.stroke_width(1),
        ))?;
        let lab = |r: f64| format!("{r:.3}");
        let st = text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center));
        leg.draw(&Text::new(
            format!("{} (best)", lab(rmax)),
            (bx + 36, top),
            st.clone(),
        ))?;
        leg.draw(&Text::new(lab(rmin), (bx + 36, top + bh), st))?;
        leg.draw(&Text::new(
            "mean Reward".to_string(),
            (bx, top - 22),
            text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// Draws `sweep_scatter.{svg,png}` into `dir`: every candidate in the (wp, wv) plane, coloured by
/// its paper-strict mean Reward when it succeeded on every field, a red cross when it collided
/// anywhere, a grey ring for other failures; the winner (ranking order) ringed and the HJB
/// weights (2, 4) marked when the sweep's wc is theirs (0.5). Returns the files written.
pub fn sweep_scatter_of(dir: &Path, stats: &[CandidateStats], title: &str) -> Result<Vec<PathBuf>> {
    let points: Vec<(f64, f64, f64, bool)> = stats
        .iter()
        .map(|s| (s.weights.wp, s.weights.wv, s.mean_reward, s.collided > 0))
        .collect();
    let winner = ranking(stats).first().copied();
    let hjb = Weights::OPTIMAL;
    let reference =
        stats
            .iter()
            .any(|s| s.weights.wc == hjb.wc)
            .then_some((hjb.wp, hjb.wv, "HJB (2, 4, 0.5)"));
    sweep_scatter(
        dir,
        &Sweep {
            points: &points,
            winner,
            reference,
            title,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_same_scale_on_both_axes() {
        let (lo, hi) = equal_aspect([0.0, 0.0], [10.0, 20.0], 800, 400);
        let sx = 800.0 / (hi[0] - lo[0]);
        let sy = 400.0 / (hi[1] - lo[1]);
        assert!((sx - sy).abs() < 1e-9);
        // The original box is still inside.
        assert!(lo[0] <= 0.0 && lo[1] <= 0.0 && hi[0] >= 10.0 && hi[1] >= 20.0);
    }

    #[test]
    fn winner_defaults_to_best_finite_reward() {
        let pts = [
            (1.0, 1.0, -3.0, false),
            (2.0, 2.0, f64::NEG_INFINITY, true),
            (3.0, 3.0, -2.0, false),
        ];
        let s = Sweep {
            points: &pts,
            winner: None,
            reference: None,
            title: "t",
        };
        assert_eq!(s.winner_index(), Some(2));
        let s = Sweep {
            winner: Some(0),
            ..s
        };
        assert_eq!(s.winner_index(), Some(0));
        let none = [(1.0, 1.0, f64::NEG_INFINITY, true)];
        assert_eq!(
            Sweep {
                points: &none,
                winner: None,
                reference: None,
                title: "t"
            }
            .winner_index(),
            None
        );
    }

    #[test]
    fn fmt_num_is_short() {
        assert_eq!(fmt_num(5.0), "5");
        assert_eq!(fmt_num(0.1), "0.1");
        assert_eq!(fmt_num(2f64.sqrt()), "1.414");
    }
}
