//! The path map: every UAV's trajectory on an equal-scale x-y map, start, target and end markers,
//! obstacles with their field radius d0, ESCAPE entries and contacts.

use super::frame::{
    curve, fmt_num, frame, save, thin, uav_rows, Chart, DrawResult, Glyph, StaticFigure,
};
use super::inputs::{ContactMark, Flight};
use super::layout::{Ctx, Legend, Notes};
use super::map::{draw_obstacles, map_chart, map_fit, tolerance_px};
use super::options::Page;
use super::style::{self, size};
use super::PATH_MAP;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Writes `path_map.{svg,png}` into `dir`: trajectories, start and target markers, obstacles and
/// their field radius d0, ESCAPE entries and contacts.
pub fn path_map(dir: &Path, f: &Flight, page: &Page) -> Result<Vec<PathBuf>> {
    save(&PathMap(f), &dir.join(PATH_MAP), page)
}

/// Radius of the end mark (px).
const END_PX: i32 = 6;

/// Most contacts the legend lists one by one.
const MAX_CONTACT_ROWS: usize = 4;

struct PathMap<'a>(&'a Flight<'a>);

impl StaticFigure for PathMap<'_> {
    const SIZE: (u32, u32) = (1120, 940);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.0;
        let raster = ctx.raster;
        let contacts = f.all_contacts();
        let framed = frame(
            root,
            ctx,
            &format!("Path map: {}", f.title()),
            &f.subtitle(),
            &Legend::new("", legend_rows(f, &contacts)),
            map_fit(f, ctx),
        )?;
        let (mut chart, ppm) = map_chart(&framed.plot, f, ctx, size::TICK, size::AXIS)?;
        let mut notes = Notes::new(&chart);
        draw_obstacles(&mut chart, f, ppm, Some(&mut notes), &[])?;
        for i in 0..f.scenario.n() {
            curve(
                &mut chart,
                &thin(f.path(i), ppm, ppm, 2.0),
                style::uav_color(i),
                3,
                raster,
            )?;
        }
        if f.trace.has_measurements() {
            draw_measured(&mut chart, f)?;
        }
        draw_markers(&mut chart, f, ppm, &contacts)?;
        framed.draw_legend()?;
        Ok(())
    }
}

/// Time between two drawn measurements of a disturbed run (s): dense enough to show the noise,
/// sparse enough not to hide the path.
const MEASURED_EVERY_S: f64 = 0.25;

/// The own positions each UAV measured (and flew on), as small pale dots in its colour.
fn draw_measured<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, f: &Flight) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let stride = measured_stride(f);
    for i in 0..f.scenario.n() {
        let c = style::uav_color(i).mix(0.45);
        let dots = (0..f.trace.steps())
            .step_by(stride)
            .filter_map(|k| f.trace.at(k, i).measured)
            .map(|m| Circle::new((m[0], m[1]), 2, c.filled()));
        chart.draw_series(dots)?;
    }
    Ok(())
}

/// States between two drawn measurements.
fn measured_stride(f: &Flight) -> usize {
    ((MEASURED_EVERY_S / f.scenario.sim.dt).round() as usize).max(1)
}

/// Start squares, target rings, end discs (where each UAV stopped: a trapped run is read from
/// there), ESCAPE triangles and contact crosses.
fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    f: &Flight,
    px_per_m: f64,
    contacts: &[ContactMark],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let tol_px = tolerance_px(f, px_per_m);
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
    for i in 0..f.scenario.n() {
        if let Some(x) = f.end(i) {
            chart.draw_series(std::iter::once(
                EmptyElement::at((x[0], x[1]))
                    + Circle::new((0, 0), END_PX, style::uav_color(i).filled())
                    + Circle::new((0, 0), END_PX, BLACK.stroke_width(2)),
            ))?;
        }
    }
    for i in 0..f.scenario.n() {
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
    for c in contacts {
        chart.draw_series(std::iter::once(Cross::new(
            (c.pos[0], c.pos[1]),
            10,
            style::CONTACT.stroke_width(4),
        )))?;
    }
    Ok(())
}

/// UAVs, start and target, ESCAPE entries (with their times), contacts (with who touched what),
/// obstacles and their field.
fn legend_rows(f: &Flight, contacts: &[ContactMark]) -> Vec<(Glyph, String)> {
    let n = f.scenario.n();
    let mut rows = uav_rows(n, Glyph::Line);
    let grey = RGBColor(0x50, 0x50, 0x50);
    rows.push((Glyph::Square(grey), "start".into()));
    rows.push((Glyph::Ring(grey), "target".into()));
    rows.push((
        Glyph::Note,
        format!(
            "arrival radius {} m",
            fmt_num(f.scenario.sim.arrival_tolerance)
        ),
    ));
    rows.push((Glyph::End(grey), "end of the run".into()));
    if f.trace.has_measurements() {
        rows.push((Glyph::Disc(grey), "measured position".into()));
        rows.push((Glyph::Note, format!("every {MEASURED_EVERY_S} s")));
    }
    let entries: Vec<Vec<usize>> = (0..n).map(|i| f.escape_entries(i)).collect();
    let total: usize = entries.iter().map(Vec::len).sum();
    rows.push((
        Glyph::Triangle(RGBColor(0xFF, 0xFF, 0xFF)),
        format!("entered ESCAPE ({total}x)"),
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
    if let Some(src) = f.contact_source {
        // Contacts by source: the simulator's own collision and the attached record.
        let own = contacts.len() - f.contacts.len();
        rows.push((Glyph::Note, format!("{}: {own}", f.simulator)));
        rows.push((Glyph::Note, format!("{src}: {}", f.contacts.len())));
    }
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
        rows.push((Glyph::Field, "repulsive field".into()));
        rows.push((
            Glyph::Note,
            format!("field d0 = {} m", fmt_num(f.scenario.phys.d0)),
        ));
    }
    rows
}
