//! ESCAPE intervals on a time axis: every interval a UAV spent in ESCAPE shaded lightly in its
//! colour over the whole plot height, the same interval as a solid band in the UAV's own lane at
//! the top of the plot (overlapping intervals of different UAVs stay apart there), and every
//! entry marked with a triangle at the band's start.

use super::frame::{scales, Chart, DrawResult, Glyph};
use super::inputs::Flight;
use super::style;
use plotters::prelude::*;

/// Height of one UAV's lane (px).
const LANE_PX: f64 = 6.0;

/// Draws the ESCAPE shading, lanes and entry marks of every UAV onto a chart whose x axis is
/// time (s).
pub(super) fn draw_escape<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, f: &Flight) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (_, sy) = scales(chart);
    let y = chart.y_range();
    let t = |k: usize| f.trace.at(k, 0).t;
    for i in 0..f.scenario.n() {
        let iv = f.escape_intervals(i);
        if iv.is_empty() {
            continue;
        }
        let c = style::uav_color(i);
        chart.draw_series(iv.iter().map(|&(a, b)| {
            Rectangle::new([(t(a), y.start), (t(b), y.end)], c.mix(0.10).filled())
        }))?;
        let top = y.end - i as f64 * LANE_PX / sy;
        let bottom = top - (LANE_PX - 1.0) / sy;
        chart.draw_series(
            iv.iter()
                .map(|&(a, b)| Rectangle::new([(t(a), top), (t(b), bottom)], c.filled())),
        )?;
        chart.draw_series(iv.iter().map(|&(a, _)| {
            EmptyElement::at((t(a), bottom))
                + TriangleMarker::new((0, 7), 6, BLACK.filled())
                + TriangleMarker::new((0, 7), 4, c.filled())
        }))?;
    }
    Ok(())
}

/// Legend rows for the shading, when any UAV entered ESCAPE.
pub(super) fn legend_rows(f: &Flight) -> Vec<(Glyph, String)> {
    let entries: usize = (0..f.scenario.n())
        .map(|i| f.escape_intervals(i).len())
        .sum();
    if entries == 0 {
        return Vec::new();
    }
    vec![
        (
            Glyph::Square(style::faint(style::FAILED)),
            "in ESCAPE".into(),
        ),
        (Glyph::Note, "shaded, one lane per UAV".into()),
        (
            Glyph::Triangle(RGBColor(0xFF, 0xFF, 0xFF)),
            format!("entered ESCAPE ({entries}x)"),
        ),
    ]
}
