//! The frame every figure shares: writing SVG and PNG, the white canvas with title, subtitle and
//! legend column, the legend glyphs, the x-y chart and its mesh, data curves, and tick and number
//! formatting.

use super::inputs::Flight;
use super::layout::{self, draw_legend, fit_text, Arrangement, Ctx, Fit, Legend};
use super::options::Page;
use super::style::{self, size, FONT};
use crate::error::{Error, Result};
use plotters::chart::MeshStyle;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Result of drawing onto a plotters backend (any backend error, boxed).
pub(super) type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// An x-y chart with f64 axes (metres, seconds, weights).
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure written as SVG and PNG with the same drawing.
pub(super) trait StaticFigure {
    /// Canvas size in pixels.
    const SIZE: (u32, u32);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Writes `<stem>.svg` and `<stem>.png` of `fig` (and `<stem>.pdf` with `page.pdf`) at the size
/// and resolution of `page`; returns the paths.
pub(super) fn save<F: StaticFigure>(fig: &F, stem: &Path, page: &Page) -> Result<Vec<PathBuf>> {
    style::ensure_fonts();
    let size = page.canvas(F::SIZE);
    let name = stem.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let ctx = |raster| Ctx {
        raster,
        page,
        stem: name,
    };
    let svg = stem.with_extension("svg");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        fig.draw(&root, &ctx(false))
            .map_err(|e| Error::io(&svg, format!("cannot draw figure: {e}")))?;
        root.present()
            .map_err(|e| Error::io(&svg, format!("cannot draw figure: {e}")))?;
    }
    crate::output::rundir::write_bytes(&svg, text.as_bytes())?;
    let png = stem.with_extension("png");
    match page.dpi {
        Some(dpi) => super::publish::write_png(&text, dpi / page.layout_ppi(), &png)?,
        None => {
            // Drawn in memory and written as one document: a full disk gives one I/O error
            // naming the file, never a partial image.
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                fig.draw(&root, &ctx(true))
                    .map_err(|e| Error::io(&png, format!("cannot draw figure: {e}")))?;
                root.present()
                    .map_err(|e| Error::io(&png, format!("cannot draw figure: {e}")))?;
            }
            super::publish::write_rgb_png(&rgb, size, &png)?;
        }
    }
    let mut out = vec![svg, png];
    if page.pdf {
        let pdf = stem.with_extension("pdf");
        super::publish::write_pdf(&text, page.layout_ppi(), &pdf)?;
        out.push(pdf);
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Layout.

/// Margin around a chart (px).
pub(super) const MARGIN: u32 = 18;
/// Height of the x label area (px).
pub(super) const X_LABEL: u32 = 62;

/// Black text of `px` pixels.
pub(super) fn text_style(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, px).into_font()).color(&BLACK)
}

/// Longest title or subtitle (characters): a longer one cannot be read on a 1000 px figure and
/// only costs layout time.
pub(super) const TITLE_MAX: usize = 120;

/// `text` cut to [`TITLE_MAX`] characters, the cut marked with "...".
pub(super) fn clip_title(text: &str) -> String {
    if text.chars().count() <= TITLE_MAX {
        return text.to_string();
    }
    let mut out: String = text.chars().take(TITLE_MAX - 3).collect();
    out.push_str("...");
    out
}

/// Largest |axis bound| (data units); far beyond any validated scenario's 5e8 m.
const AXIS_MAX: f64 = 1e12;

/// A finite, non-empty axis range: bounds clamped to +-[`AXIS_MAX`] (a non-finite bound to its
/// side's limit, NaN to 0) and a range narrower than a millionth of its bounds (or of one unit)
/// widened to that about its middle, so plotters never sees a NaN or unresolvable span. A range
/// that already satisfies this is returned unchanged.
pub(super) fn axis_range(r: Range<f64>) -> Range<f64> {
    let clamp = |x: f64| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(-AXIS_MAX, AXIS_MAX)
        }
    };
    let (lo, hi) = (clamp(r.start), clamp(r.end));
    // A span below a millionth of the bounds' size has ticks finer than f64 resolves there, and
    // plotters' tick search never ends on one: widen it about its middle.
    let min_span = 1e-6 * lo.abs().max(hi.abs()).max(1.0);
    if hi - lo >= min_span {
        lo..hi
    } else {
        let mid = if hi > lo { lo + (hi - lo) / 2.0 } else { lo };
        (mid - min_span / 2.0)..(mid + min_span / 2.0)
    }
}

/// A framed figure: its plot area and, when it has one, its legend.
pub(super) struct Framed<DB: DrawingBackend> {
    pub plot: DrawingArea<DB, Shift>,
    pub legend: Option<PlacedLegend<DB>>,
}

/// A legend's area and its laid-out lines.
pub(super) struct PlacedLegend<DB: DrawingBackend> {
    area: DrawingArea<DB, Shift>,
    lines: Arrangement,
}

impl<DB: DrawingBackend> PlacedLegend<DB>
where
    DB::ErrorType: 'static,
{
    /// Replaces a line's text `old` with `new` (a text known only once the plot is drawn; the
    /// layout was made with `old`, so `new` must not be longer).
    pub fn replace_text(&mut self, old: &str, new: &str) {
        self.lines.replace_text(old, new);
    }

    pub fn draw(&self) -> DrawResult {
        draw_legend(&self.area, &self.lines)
    }
}

impl<DB: DrawingBackend> Framed<DB>
where
    DB::ErrorType: 'static,
{
    /// Draws the legend (call last, so nothing is drawn over it).
    pub fn draw_legend(&self) -> DrawResult {
        match &self.legend {
            Some(l) => l.draw(),
            None => Ok(()),
        }
    }
}

/// White canvas, a title and a subtitle (unless the page drops them, each cut to the width),
/// and the legend placed where it leaves the plot the most room ([`layout::place`]).
pub(super) fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ctx: &Ctx,
    title: &str,
    subtitle: &str,
    legend: &Legend,
    fit: Fit,
) -> DrawResult<Framed<DB>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let max_w = w as f64 - 16.0;
    let body = if ctx.page.title {
        let body = root.margin(6, 0, 0, 0).titled(
            &fit_text(&clip_title(title), size::TITLE, max_w),
            text_style(size::TITLE),
        )?;
        body.titled(
            &fit_text(&clip_title(subtitle), size::SUBTITLE, max_w),
            TextStyle::from((FONT, size::SUBTITLE).into_font()).color(&RGBColor(0x40, 0x40, 0x40)),
        )?
    } else {
        root.margin(6, 0, 0, 0)
    };
    let dims = body.dim_in_pixel();
    let Some(p) = layout::place(legend, ctx.page, fit, dims) else {
        return Ok(Framed {
            plot: body,
            legend: None,
        });
    };
    let (plot, leg) = if p.below {
        body.split_vertically(dims.1.saturating_sub(p.extent))
    } else {
        body.split_horizontally(dims.0.saturating_sub(p.extent))
    };
    Ok(Framed {
        plot,
        legend: Some(PlacedLegend {
            area: leg,
            lines: p.arrangement,
        }),
    })
}

/// A legend glyph.
#[derive(Clone, Copy)]
pub(super) enum Glyph {
    Line(RGBColor),
    Dashed(RGBColor),
    Square(RGBColor),
    /// Black square outline (a reference point).
    SquareOutline,
    Ring(RGBColor),
    Disc(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    /// Disc with a black outline: where a UAV ended.
    End(RGBColor),
    /// Light disc with a ring: a field region.
    Field,
    /// No glyph: an indented detail line in a smaller font.
    Note,
}

/// Draws glyph `g` centred at `(gx, gy)` (px in `area`).
pub(super) fn legend_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    g: Glyph,
    (gx, gy): (i32, i32),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match g {
        Glyph::Line(c) => area.draw(&PathElement::new(
            vec![(gx - 13, gy), (gx + 13, gy)],
            c.stroke_width(4),
        ))?,
        Glyph::Dashed(c) => {
            for s in 0..3 {
                let a = gx - 13 + s * 10;
                area.draw(&PathElement::new(
                    vec![(a, gy), (a + 6, gy)],
                    c.stroke_width(3),
                ))?;
            }
        }
        Glyph::Square(c) => area.draw(&Rectangle::new(
            [(gx - 7, gy - 7), (gx + 7, gy + 7)],
            c.filled(),
        ))?,
        Glyph::SquareOutline => area.draw(&Rectangle::new(
            [(gx - 8, gy - 8), (gx + 8, gy + 8)],
            BLACK.stroke_width(3),
        ))?,
        Glyph::Ring(c) => area.draw(&Circle::new((gx, gy), 8, c.stroke_width(3)))?,
        Glyph::Disc(c) => area.draw(&Circle::new((gx, gy), 8, c.filled()))?,
        Glyph::Triangle(c) => {
            area.draw(&TriangleMarker::new((gx, gy), 10, BLACK.filled()))?;
            area.draw(&TriangleMarker::new((gx, gy + 1), 6, c.filled()))?;
        }
        Glyph::Cross(c) => area.draw(&Cross::new((gx, gy), 7, c.stroke_width(4)))?,
        Glyph::End(c) => {
            area.draw(&Circle::new((gx, gy), 6, c.filled()))?;
            area.draw(&Circle::new((gx, gy), 6, BLACK.stroke_width(2)))?;
        }
        Glyph::Field => {
            area.draw(&Circle::new((gx, gy), 10, style::FIELD.mix(0.12).filled()))?;
            area.draw(&Circle::new((gx, gy), 10, style::FIELD.stroke_width(2)))?;
        }
        Glyph::Note => {}
    }
    Ok(())
}

/// One legend row per UAV: its colour as `glyph` and its name.
pub(super) fn uav_rows(n: usize, glyph: fn(RGBColor) -> Glyph) -> Vec<(Glyph, String)> {
    (0..n)
        .map(|i| (glyph(style::uav_color(i)), format!("UAV{}", i + 1)))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Charts.

/// An x-y chart over `x` and `y` with the standard margin and label areas.
pub(super) fn xy_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
) -> DrawResult<Chart<'a, DB>>
where
    DB::ErrorType: 'static,
{
    let (x, y) = (axis_range(x), axis_range(y));
    let y_label = y_label_width(area, y.clone(), &tick);
    Ok(ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(y_label)
        .build_cartesian_2d(x, y)?)
}

/// Width of the y label area of a chart on `area` over `y` (px): the widest tick label that
/// chart draws, the axis description and their gaps, at least [`Y_LABEL_MIN`].
pub(super) fn y_label_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y: Range<f64>,
    fmt: &dyn Fn(&f64) -> String,
) -> u32 {
    let y = axis_range(y);
    let h = area.dim_in_pixel().1.saturating_sub(2 * MARGIN + X_LABEL) as f64;
    let n = layout::tick_count(y.clone(), h, size::TICK, false, fmt);
    let w = layout::widest_tick(y, n, size::TICK, fmt);
    ((w + size::AXIS * 1.4 + 18.0).ceil() as u32).max(Y_LABEL_MIN)
}

/// Narrowest y label area (px).
pub(super) const Y_LABEL_MIN: u32 = 56;

/// The mesh every chart shares: a light grid with one light line between bold ones, tick labels
/// without a useless ".0" ([`tick`]), tick labels of `tick_px` and axis descriptions of `axis_px`
/// pixels. Callers add the axis descriptions and label counts, then draw it.
pub(super) fn mesh<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut Chart<'a, DB>,
    tick_px: f64,
    axis_px: f64,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    mesh_with(chart, tick_px, axis_px, &tick, &tick)
}

/// [`mesh`] with other tick formatters (a log axis: [`log_tick`]); tick counts are chosen from
/// the plot's size so that labels never touch ([`layout::tick_count`]).
pub(super) fn mesh_with<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut Chart<'a, DB>,
    tick_px: f64,
    axis_px: f64,
    x_fmt: &'b dyn Fn(&f64) -> String,
    y_fmt: &'b dyn Fn(&f64) -> String,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (w, h) = ((xr.end - xr.start) as f64, (yr.end - yr.start) as f64);
    let nx = layout::tick_count(chart.x_range(), w, tick_px, true, x_fmt);
    let ny = layout::tick_count(chart.y_range(), h, tick_px, false, y_fmt);
    let mut m = chart.configure_mesh();
    m.x_labels(nx)
        .y_labels(ny)
        .axis_desc_style((FONT, axis_px))
        .label_style((FONT, tick_px))
        .light_line_style(style::GRID)
        .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
        .max_light_lines(1)
        .x_label_formatter(x_fmt)
        .y_label_formatter(y_fmt);
    m
}

/// The axis descriptions of `chart`, each as long as its axis allows: the full one (`.0`), else
/// the short one (`.1`, e.g. the symbol and unit), cut if even that does not fit.
pub(super) fn axis_descs<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    x: (&str, &str),
    y: (&str, &str),
) -> (String, String) {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let fit = |(full, short): (&str, &str), len: f64| {
        if layout::text_width(full, size::AXIS) <= len {
            full.to_string()
        } else {
            fit_text(short, size::AXIS, len)
        }
    };
    (
        fit(x, (xr.end - xr.start) as f64 + 2.0 * MARGIN as f64),
        fit(y, (yr.end - yr.start) as f64 + MARGIN as f64),
    )
}

/// Time axis of a run (s).
pub(super) fn t_range(f: &Flight) -> (f64, f64) {
    let t1 = f.trace.samples.last().map(|s| s.t).unwrap_or(1.0);
    (0.0, if t1 > 0.0 { t1 } else { 1.0 })
}

/// Drops points closer than `min_px` pixels to the last kept one (first and last always kept):
/// thick bitmap lines drawn through thousands of sub-pixel steps turn ragged, and the SVG gets
/// large. `sx`, `sy` are pixels per unit on each axis.
pub(super) fn thin(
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
pub(super) fn curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pts: &[(f64, f64)],
    color: RGBColor,
    width: u32,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let pts = &in_view(chart, pts);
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

/// `pts` with every coordinate clamped to the chart's range widened by ten spans on each side:
/// plotters clips what lies outside anyway, and a point at 1e300 would overflow its pixel
/// arithmetic.
fn in_view<DB: DrawingBackend>(chart: &Chart<'_, DB>, pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let widen = |r: Range<f64>| {
        let span = r.end - r.start;
        (r.start - 10.0 * span, r.end + 10.0 * span)
    };
    let ((x0, x1), (y0, y1)) = (widen(chart.x_range()), widen(chart.y_range()));
    pts.iter()
        .map(|&(x, y)| (x.clamp(x0, x1), y.clamp(y0, y1)))
        .collect()
}

/// Pixels per unit of a chart's x and y axes.
pub(super) fn scales<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> (f64, f64) {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (x, y) = (chart.x_range(), chart.y_range());
    (
        (xr.end - xr.start) as f64 / (x.end - x.start),
        (yr.end - yr.start) as f64 / (y.end - y.start),
    )
}

// ---------------------------------------------------------------------------------------------
// Numbers.

/// Tick label without a useless ".0" ("5", "0.5", "-2.5"); from 10^4 up with an SI prefix and
/// at most three significant digits ("15 k", "800 M"), below 10^-3 in short scientific form
/// ("2.5e-4").
pub(super) fn tick(x: &f64) -> String {
    let x = *x;
    let a = x.abs();
    if a >= 1e4 && a.is_finite() {
        const PREFIXES: [(f64, &str); 4] = [(1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "k")];
        let (scale, p) = PREFIXES
            .iter()
            .copied()
            .find(|(s, _)| a >= *s)
            .unwrap_or((1e3, "k"));
        return format!("{} {p}", significant(x / scale, 3));
    }
    // Below 1e-9 a tick is float noise around zero (no axis here is that fine).
    if a < 1e-9 {
        return "0".into();
    }
    if a < 1e-3 {
        let s = format!("{x:.1e}");
        return s.replace(".0e", "e");
    }
    let r = (x * 1e6).round() / 1e6;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// `x` rounded to `digits` significant digits, without trailing zeros.
fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    let decimals = (digits - 1 - mag).max(0) as usize;
    fmt_trim(&format!("{x:.decimals$}"))
}

fn fmt_trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Tick label of a log10 axis at `v` = log10(value): "10⁸" at whole decades, else the value
/// ([`tick`]).
pub(super) fn log_tick(v: &f64) -> String {
    let r = v.round();
    if (v - r).abs() < 1e-9 {
        const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
        let e = r as i64;
        let mut s = String::from("10");
        if e < 0 {
            s.push('⁻');
        }
        for d in e.unsigned_abs().to_string().bytes() {
            s.push(SUP[(d - b'0') as usize]);
        }
        return s;
    }
    tick(&10f64.powf(*v))
}

/// A value on a (log10 when `log`) axis; a non-positive value on a log axis is NaN (not drawn).
pub(super) fn on_axis(log: bool, x: f64) -> f64 {
    match log {
        false => x,
        true if x > 0.0 => x.log10(),
        true => f64::NAN,
    }
}

/// Whether positive values from `lo` to `hi` span two decades or more (a log axis reads better).
pub(super) fn spans_decades(lo: f64, hi: f64) -> bool {
    lo > 0.0 && hi.is_finite() && hi / lo >= 100.0
}

/// Short number: at most 3 decimals, trailing zeros dropped ("5", "0.1", "1.414").
pub(super) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_ranges_are_finite_and_non_empty() {
        assert_eq!(axis_range(-2.0..3.0), -2.0..3.0);
        for r in [
            f64::NAN..1.0,
            f64::NEG_INFINITY..f64::INFINITY,
            -1e308..1e308,
            5.0..5.0,
            3.0..-3.0,
            f64::NAN..f64::NAN,
            1e11..1e11 + 1e-4,
            -4e8..-4e8 + 1e-7,
        ] {
            let a = axis_range(r.clone());
            assert!(
                a.start.is_finite() && a.end.is_finite() && a.end > a.start,
                "{r:?} -> {a:?}"
            );
            assert!((a.end - a.start).is_finite(), "{r:?} -> {a:?}");
            // plotters' tick search ends on every range this gives.
            assert!(RangedCoordf64::from(a.clone()).key_points(12).len() <= 12);
        }
    }

    #[test]
    fn long_titles_are_clipped_with_an_ellipsis() {
        assert_eq!(clip_title("paper_known"), "paper_known");
        let long = "é".repeat(100_000);
        let t = clip_title(&long);
        assert_eq!(t.chars().count(), TITLE_MAX);
        assert!(t.ends_with("..."));
    }

    #[test]
    fn fmt_num_is_short() {
        assert_eq!(fmt_num(5.0), "5");
        assert_eq!(fmt_num(0.1), "0.1");
        assert_eq!(fmt_num(2f64.sqrt()), "1.414");
    }

    #[test]
    fn tick_drops_the_useless_fraction_and_minus_zero() {
        assert_eq!(tick(&5.0), "5");
        assert_eq!(tick(&-2.5), "-2.5");
        assert_eq!(tick(&0.0), "0");
        assert_eq!(tick(&-0.0), "0");
    }

    #[test]
    fn large_and_small_ticks_are_short() {
        assert_eq!(tick(&800_000_000.0), "800 M");
        assert_eq!(tick(&15_000.0), "15 k");
        assert_eq!(tick(&-2_500_000.0), "-2.5 M");
        assert_eq!(tick(&0.00025), "2.5e-4");
        assert_eq!(tick(&1234.0), "1234");
        assert_eq!(log_tick(&8.0), "10⁸");
        assert_eq!(log_tick(&-3.0), "10⁻³");
        assert_eq!(log_tick(&0.0), "10⁰");
        assert!(on_axis(true, -1.0).is_nan());
        assert!(spans_decades(1e6, 8e8) && !spans_decades(1.0, 50.0) && !spans_decades(0.0, 1e9));
    }

    #[test]
    fn thin_keeps_ends_and_drops_subpixel_steps() {
        let pts: Vec<(f64, f64)> = (0..=101).map(|k| (k as f64 * 0.25, 0.0)).collect();
        // 1 unit = 4 px, so a step is 1 px: every second point is kept, and the last one.
        let out = thin(pts.iter().copied(), 4.0, 4.0, 2.0);
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
        assert_eq!(out.len(), 52);
    }
}
