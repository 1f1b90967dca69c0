//! The frame every figure shares: writing SVG and PNG, the white canvas with title, subtitle and
//! legend column, the legend glyphs, the x-y chart and its mesh, data curves, and tick and number
//! formatting.

use super::inputs::Flight;
use super::options::Page;
use super::style::{self, size, FONT};
use crate::error::{Error, Result};
use plotters::chart::MeshStyle;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Result of drawing onto a plotters backend (any backend error, boxed).
pub(super) type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A plot area and its legend column.
type Split<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// An x-y chart with f64 axes (metres, seconds, weights).
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure written as SVG and PNG with the same drawing.
pub(super) trait StaticFigure {
    /// Canvas size in pixels.
    const SIZE: (u32, u32);

    /// `raster` is true for bitmap backends (see [`curve`]).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Writes `<stem>.svg` and `<stem>.png` of `fig` (and `<stem>.pdf` with `page.pdf`) at the size
/// and resolution of `page`; returns the paths.
pub(super) fn save<F: StaticFigure>(fig: &F, stem: &Path, page: &Page) -> Result<Vec<PathBuf>> {
    style::ensure_fonts();
    let size = page.canvas(F::SIZE);
    let svg = stem.with_extension("svg");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        fig.draw(&root, false)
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
                fig.draw(&root, true)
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

/// Width of the legend column (px).
pub(super) const LEGEND_W: u32 = 270;
/// Margin around a chart (px).
pub(super) const MARGIN: u32 = 18;
/// Height of the x label area and width of the y label area (px).
pub(super) const X_LABEL: u32 = 62;
pub(super) const Y_LABEL: u32 = 78;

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
/// side's limit, NaN to 0) and an empty range widened by one unit, so plotters never sees a NaN
/// span. A range that already satisfies this is returned unchanged.
pub(super) fn axis_range(r: Range<f64>) -> Range<f64> {
    let clamp = |x: f64| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(-AXIS_MAX, AXIS_MAX)
        }
    };
    let (lo, hi) = (clamp(r.start), clamp(r.end));
    if hi > lo {
        lo..hi
    } else {
        lo..lo + 1.0
    }
}

/// White canvas, a title and a subtitle; returns (plot area, legend column).
pub(super) fn frame<DB: DrawingBackend>(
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
        .titled(&clip_title(title), text_style(size::TITLE))?;
    let body = body.titled(
        &clip_title(subtitle),
        TextStyle::from((FONT, size::SUBTITLE).into_font()).color(&RGBColor(0x40, 0x40, 0x40)),
    )?;
    let (w, _) = body.dim_in_pixel();
    Ok(body.split_horizontally(w.saturating_sub(legend_w)))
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

/// Draws legend rows into the right-hand column, top-aligned; returns the y below the last row.
pub(super) fn legend<DB: DrawingBackend>(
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
    let bottom = area.dim_in_pixel().1 as i32 - row_h / 2;
    for (k, (g, label)) in rows.iter().enumerate() {
        // Rows that would run off a small canvas are cut, the cut marked.
        if y > bottom && k + 1 < rows.len() {
            area.draw(&Text::new(
                format!("... {} more", rows.len() - k),
                (x0, y - row_h / 2),
                text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            break;
        }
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
            Glyph::End(c) => {
                area.draw(&Circle::new((gx, gy), 6, c.filled()))?;
                area.draw(&Circle::new((gx, gy), 6, BLACK.stroke_width(2)))?;
            }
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
    Ok(ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d(axis_range(x), axis_range(y))?)
}

/// The mesh every chart shares: a light grid with one light line between bold ones, tick labels
/// without a useless ".0" ([`tick`]), tick labels of `tick_px` and axis descriptions of `axis_px`
/// pixels. Callers add the axis descriptions and label counts, then draw it.
pub(super) fn mesh<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut Chart<'a, DB>,
    tick_px: f64,
    axis_px: f64,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, DB> {
    let mut m = chart.configure_mesh();
    m.axis_desc_style((FONT, axis_px))
        .label_style((FONT, tick_px))
        .light_line_style(style::GRID)
        .bold_line_style(RGBColor(0xCC, 0xCC, 0xCC))
        .max_light_lines(1)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick);
    m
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

/// Tick label without a useless ".0" ("5", "0.5", "-2.5").
pub(super) fn tick(x: &f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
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
        ] {
            let a = axis_range(r.clone());
            assert!(
                a.start.is_finite() && a.end.is_finite() && a.end > a.start,
                "{r:?} -> {a:?}"
            );
            assert!((a.end - a.start).is_finite(), "{r:?} -> {a:?}");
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
        assert_eq!(tick(&-0.0000001), "0");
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
