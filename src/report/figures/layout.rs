//! Fitting a figure to its canvas: text measured with the embedded font, titles cut to the
//! width, the legend placed right of the plot or in columns below it (whichever leaves the plot
//! larger, in a compact form when neither fits), tick counts chosen so that labels never touch,
//! and in-plot notes dropped where they would overlap another or leave the plot.
//!
//! Everything is in layout pixels, so the same rules hold for the default canvas and a 3.5-inch
//! journal column (see [`Page`]).

use super::frame::{legend_glyph, text_style, DrawResult, Glyph};
use super::options::{Axis, LegendPlace, Page};
use super::style::{size, FONT};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// What a figure knows about how it is drawn: the backend kind, the page and its file stem.
pub(super) struct Ctx<'a> {
    /// True for bitmap backends (see [`curve`](super::frame::curve)).
    pub raster: bool,
    pub page: &'a Page,
    pub stem: &'a str,
}

impl Ctx<'_> {
    /// The asked range of `axis`, if any.
    pub fn limits(&self, axis: Axis) -> Option<std::ops::Range<f64>> {
        self.page
            .axis(self.stem, axis)
            .and_then(|o| o.range)
            .map(|[a, b]| a..b)
    }

    /// Whether `axis` is logarithmic: as asked, else `auto`.
    pub fn log(&self, axis: Axis, auto: bool) -> bool {
        self.page
            .axis(self.stem, axis)
            .and_then(|o| o.log)
            .unwrap_or(auto)
    }
}

/// Width in layout pixels of `text` at `px` pixels in the embedded font.
pub fn text_width(text: &str, px: f64) -> f64 {
    super::style::ensure_fonts();
    (FONT, px)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as f64)
        // Measuring cannot fail for the embedded font; a rough width keeps the layout going.
        .unwrap_or(0.6 * px * text.chars().count() as f64)
}

/// `text` cut (with "...") to at most `max_w` pixels at `px`.
pub(super) fn fit_text(text: &str, px: f64, max_w: f64) -> String {
    if text_width(text, px) <= max_w {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    // The longest prefix that fits with the ellipsis (binary search: widths grow with length).
    let (mut lo, mut hi) = (0, chars.len());
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        let s: String = chars[..mid].iter().collect::<String>() + "...";
        if text_width(&s, px) <= max_w {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    let mut s: String = chars[..lo].iter().collect();
    s.push_str("...");
    s
}

// ---------------------------------------------------------------------------------------------
// Legend.

/// A figure's legend: an optional heading and rows; a `Glyph::Note` row is a detail of the row
/// above it and stays with it.
pub(super) struct Legend {
    pub heading: String,
    pub rows: Vec<(Glyph, String)>,
}

impl Legend {
    pub fn new(heading: &str, rows: Vec<(Glyph, String)>) -> Self {
        Self {
            heading: heading.to_string(),
            rows,
        }
    }
}

/// One drawn legend line.
#[derive(Clone)]
enum Line {
    Item(Glyph, String),
    Note(String),
    /// Several colour keys on one line ("UAV 1 2 3 ..."): a word, then glyph and label pairs.
    Swatches(String, Vec<(Glyph, String)>),
}

const ROW_H: f64 = size::LEGEND * 1.55;
const NOTE_H: f64 = size::LEGEND * 1.15;
/// Left padding, glyph column and the gap after it (px).
const PAD: f64 = 10.0;
const GLYPH_W: f64 = 40.0;
/// Gap between legend columns (px).
const COL_GAP: f64 = 18.0;

impl Line {
    fn height(&self) -> f64 {
        match self {
            Line::Note(_) => NOTE_H,
            _ => ROW_H,
        }
    }

    fn width(&self) -> f64 {
        match self {
            Line::Item(_, s) => GLYPH_W + text_width(s, size::LEGEND),
            Line::Note(s) => GLYPH_W + text_width(s, size::NOTE),
            Line::Swatches(_, items) => {
                text_width("UAV", size::LEGEND)
                    + items.iter().map(|(_, s)| swatch_w(s)).sum::<f64>()
            }
        }
    }
}

fn swatch_w(label: &str) -> f64 {
    8.0 + 26.0 + 4.0 + text_width(label, size::LEGEND)
}

/// A legend row with its detail notes (kept in one column).
type Block = Vec<Line>;

fn block_h(b: &Block) -> f64 {
    b.iter().map(Line::height).sum()
}

fn block_w(b: &Block) -> f64 {
    b.iter().map(Line::width).fold(0.0, f64::max)
}

/// The rows as blocks. `compact` drops the notes and puts runs of `UAVk` rows on swatch lines
/// no wider than `max_w`.
fn blocks(rows: &[(Glyph, String)], compact: bool, max_w: f64) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    let mut k = 0;
    while k < rows.len() {
        let (g, s) = &rows[k];
        if compact {
            if let Some(run) = uav_run(&rows[k..]) {
                let mut line: Vec<(Glyph, String)> = Vec::new();
                let mut w = text_width("UAV", size::LEGEND);
                // The first line names the rows; continuation lines keep its indent.
                let mut word = "UAV".to_string();
                for (g, s) in &rows[k..k + run] {
                    let label = s.trim_start_matches("UAV").to_string();
                    if !line.is_empty() && w + swatch_w(&label) > max_w {
                        out.push(vec![Line::Swatches(
                            std::mem::take(&mut word),
                            std::mem::take(&mut line),
                        )]);
                        w = text_width("UAV", size::LEGEND);
                    }
                    w += swatch_w(&label);
                    line.push((*g, label));
                }
                out.push(vec![Line::Swatches(word, line)]);
                k += run;
                continue;
            }
        }
        match g {
            Glyph::Note if compact => {}
            Glyph::Note => match out.last_mut() {
                Some(b) => b.push(Line::Note(s.clone())),
                None => out.push(vec![Line::Note(s.clone())]),
            },
            _ => out.push(vec![Line::Item(*g, s.clone())]),
        }
        k += 1;
    }
    out
}

/// Length of the run of `UAVk` rows (k a number) at the start of `rows`, when at least two.
fn uav_run(rows: &[(Glyph, String)]) -> Option<usize> {
    let is_uav = |(g, s): &(Glyph, String)| {
        !matches!(g, Glyph::Note)
            && s.strip_prefix("UAV")
                .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()))
    };
    let n = rows.iter().take_while(|r| is_uav(r)).count();
    (n >= 2).then_some(n)
}

/// Blocks in columns: the lines of each column top to bottom.
#[derive(Clone)]
pub(super) struct Arrangement {
    heading: String,
    columns: Vec<Vec<Line>>,
    col_w: f64,
}

impl Arrangement {
    /// Replaces the text of every line that reads `old` by `new`.
    pub fn replace_text(&mut self, old: &str, new: &str) {
        for line in self.columns.iter_mut().flatten() {
            match line {
                Line::Item(_, s) | Line::Note(s) if s == old => *s = new.to_string(),
                _ => {}
            }
        }
    }

    fn heading_h(&self) -> f64 {
        if self.heading.is_empty() {
            0.0
        } else {
            ROW_H
        }
    }

    /// Size in pixels (width, height), margins included.
    pub fn size(&self) -> (f64, f64) {
        let h = self
            .columns
            .iter()
            .map(|c| c.iter().map(Line::height).sum::<f64>())
            .fold(0.0, f64::max);
        let n = self.columns.len() as f64;
        let w = PAD + n * self.col_w + (n - 1.0).max(0.0) * COL_GAP + PAD;
        (w, self.heading_h() + h + 2.0 * 8.0)
    }
}

/// `blocks` in `cols` columns, filled in order so that no column is much taller than the
/// tallest block over an even share.
fn in_columns(heading: &str, blocks: &[Block], cols: usize) -> Arrangement {
    let total: f64 = blocks.iter().map(block_h).sum();
    let share = total / cols as f64;
    let mut columns: Vec<Vec<Line>> = vec![Vec::new()];
    let mut h = 0.0;
    for (k, b) in blocks.iter().enumerate() {
        let left = blocks.len() - k;
        let open = cols - columns.len();
        // A new column when this one holds its share, or when the rest need every column.
        if h > 0.0 && (h + block_h(b) > share + 0.5 * ROW_H || left <= open) && open > 0 {
            columns.push(Vec::new());
            h = 0.0;
        }
        h += block_h(b);
        columns
            .last_mut()
            .expect("one column")
            .extend(b.iter().cloned());
    }
    let col_w = blocks.iter().map(block_w).fold(0.0, f64::max);
    Arrangement {
        heading: heading.to_string(),
        columns,
        col_w,
    }
}

/// The legend in at most `max_w` x `max_h` pixels, in full, else compact; `None` when it does
/// not fit. It takes the most columns that fit the width (at most `max_cols`), so that a legend
/// below the plot is as low as it can be.
fn arrange(l: &Legend, max_w: f64, max_h: f64, max_cols: usize) -> Option<Arrangement> {
    for compact in [false, true] {
        let bl = blocks(&l.rows, compact, max_w - 2.0 * PAD);
        if bl.is_empty() {
            return None;
        }
        for cols in (1..=max_cols.min(bl.len())).rev() {
            let a = in_columns(&l.heading, &bl, cols);
            let (w, h) = a.size();
            if w <= max_w && h <= max_h {
                return Some(a);
            }
        }
    }
    None
}

/// How a figure uses the space left for its plot, for choosing where its legend goes.
#[derive(Clone, Copy)]
pub(super) enum Fit {
    /// Any shape: the larger plot area wins, as long as neither side gets too short.
    Area,
    /// An equal-scale map of `dx` by `dy` metres: the larger scale wins.
    Map { dx: f64, dy: f64 },
}

/// Where the legend went: right of the plot or below it, and its lines.
pub(super) struct Placement {
    pub below: bool,
    pub arrangement: Arrangement,
    /// Width (right) or height (below) the legend takes from the body (px).
    pub extent: u32,
}

/// Plot area of a body of `w x h` px after a legend of `lw x lh` px right (or below).
fn plot_dims(w: f64, h: f64, legend: (f64, f64), below: bool) -> (f64, f64) {
    if below {
        (w, h - legend.1)
    } else {
        (w - legend.0, h)
    }
}

fn score(fit: Fit, (pw, ph): (f64, f64), (w, h): (f64, f64)) -> f64 {
    match fit {
        Fit::Area => {
            // A plot squeezed below half the width or 40 % of the height reads badly.
            let squeeze = if pw < 0.5 * w || ph < 0.4 * h {
                0.25
            } else {
                1.0
            };
            pw.max(0.0) * ph.max(0.0) * squeeze
        }
        Fit::Map { dx, dy } => {
            let (aw, ah) = (pw - 100.0, ph - 80.0);
            (aw / dx.max(1e-9)).min(ah / dy.max(1e-9)).max(0.0)
        }
    }
}

/// Chooses the legend's place in a body of `w x h` px (see [`LegendPlace`]).
pub(super) fn place(l: &Legend, page: &Page, fit: Fit, (w, h): (u32, u32)) -> Option<Placement> {
    if l.rows.is_empty() || page.legend == LegendPlace::None {
        return None;
    }
    let (w, h) = (w as f64, h as f64);
    let right = |max_w: f64, max_h: f64| arrange(l, max_w, max_h, 1).map(|a| (false, a));
    let below = |max_h: f64| arrange(l, w, max_h, 8).map(|a| (true, a));
    let mut options: Vec<(bool, Arrangement)> = Vec::new();
    match page.legend {
        LegendPlace::Right => options.extend(right(0.6 * w, h)),
        LegendPlace::Below => options.extend(below(0.6 * h)),
        _ => {
            options.extend(right(0.42 * w, h));
            options.extend(below(0.42 * h));
            // A plot narrower or lower than these is better than a legend that does not fit.
            for (fw, fh) in [(0.55, 0.6), (0.7, 0.75)] {
                if options.is_empty() {
                    options.extend(right(fw * w, h));
                    options.extend(below(fh * h));
                }
            }
        }
    }
    let best = options.into_iter().max_by(|a, b| {
        let s = |o: &(bool, Arrangement)| score(fit, plot_dims(w, h, o.1.size(), o.0), (w, h));
        s(a).total_cmp(&s(b))
    });
    let (below, arrangement) = match best {
        Some(b) => b,
        // Nothing fits: every column below, as tall as it takes (the plot keeps what is left).
        None => {
            let bl = blocks(&l.rows, true, w - 2.0 * PAD);
            let cols = ((w - 2.0 * PAD + COL_GAP)
                / (bl.iter().map(block_w).fold(1.0, f64::max) + COL_GAP))
                .floor()
                .max(1.0) as usize;
            (true, in_columns(&l.heading, &bl, cols.min(bl.len().max(1))))
        }
    };
    let (lw, lh) = arrangement.size();
    let extent = if below { lh.ceil() } else { lw.ceil() } as u32;
    Some(Placement {
        below,
        arrangement,
        extent,
    })
}

/// Draws an arranged legend into `area`, from its top left corner.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    a: &Arrangement,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let left = |px: f64| text_style(px).pos(Pos::new(HPos::Left, VPos::Center));
    let mut y0 = 8.0;
    if !a.heading.is_empty() {
        area.draw(&Text::new(
            a.heading.clone(),
            (PAD as i32, (y0 + ROW_H / 2.0) as i32),
            left(size::LEGEND),
        ))?;
        y0 += ROW_H;
    }
    for (c, col) in a.columns.iter().enumerate() {
        let x0 = PAD + c as f64 * (a.col_w + COL_GAP);
        let mut y = y0;
        for line in col {
            let cy = (y + line.height() / 2.0) as i32;
            match line {
                Line::Item(g, s) => {
                    legend_glyph(area, *g, ((x0 + 18.0) as i32, cy))?;
                    area.draw(&Text::new(
                        s.clone(),
                        ((x0 + GLYPH_W) as i32, cy),
                        left(size::LEGEND),
                    ))?;
                }
                Line::Note(s) => {
                    area.draw(&Text::new(
                        s.clone(),
                        ((x0 + GLYPH_W) as i32, cy),
                        left(size::NOTE),
                    ))?;
                }
                Line::Swatches(word, items) => {
                    if !word.is_empty() {
                        area.draw(&Text::new(
                            word.clone(),
                            (x0 as i32, cy),
                            left(size::LEGEND),
                        ))?;
                    }
                    let mut x = x0 + text_width("UAV", size::LEGEND);
                    for (g, s) in items {
                        legend_glyph(area, *g, ((x + 8.0 + 13.0) as i32, cy))?;
                        area.draw(&Text::new(
                            s.clone(),
                            ((x + 8.0 + 26.0 + 4.0) as i32, cy),
                            left(size::LEGEND),
                        ))?;
                        x += swatch_w(s);
                    }
                }
            }
            y += line.height();
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Ticks and in-plot notes.

/// Most tick labels on an axis: beyond this the grid is noise.
const MAX_TICKS: usize = 12;

/// The largest tick count (2 to [`MAX_TICKS`]) whose labels on an axis of `len_px` pixels keep a
/// gap: one tick-label height side by side (`horizontal`, an x axis), half of one stacked. Where
/// that leaves fewer than two labels, the gap shrinks to a twentieth of a label, so that a short
/// axis still shows a scale.
pub(super) fn tick_count(
    range: std::ops::Range<f64>,
    len_px: f64,
    tick_px: f64,
    horizontal: bool,
    fmt: &dyn Fn(&f64) -> String,
) -> usize {
    let span = range.end - range.start;
    // Only ranges that axis_range lets through: plotters' tick search never ends on others.
    if !(span.is_finite() && span >= 1e-6 * range.start.abs().max(range.end.abs()).max(1.0)) {
        return 2;
    }
    let coord = RangedCoordf64::from(range.clone());
    let fits = |n: usize, gap: f64| {
        let pts = coord.key_points(n);
        let at = |v: f64| (v - range.start) / span * len_px;
        let ok = pts.windows(2).all(|p| {
            let room = (at(p[1]) - at(p[0])).abs();
            let need = if horizontal {
                0.5 * (text_width(&fmt(&p[0]), tick_px) + text_width(&fmt(&p[1]), tick_px))
            } else {
                tick_px
            };
            room >= need + gap * tick_px
        });
        ok.then_some(pts.len())
    };
    let best = |gap: f64| {
        (2..=MAX_TICKS)
            .rev()
            .find_map(|n| fits(n, gap).map(|count| (n, count)))
    };
    match best(if horizontal { 1.0 } else { 0.5 }) {
        Some((n, count)) if count >= 2 => n,
        _ => best(0.05).map_or(2, |(n, _)| n),
    }
}

/// Width of the widest tick label of `range` with `n` ticks (px).
pub(super) fn widest_tick(
    range: std::ops::Range<f64>,
    n: usize,
    tick_px: f64,
    fmt: &dyn Fn(&f64) -> String,
) -> f64 {
    let span = range.end - range.start;
    if !(span.is_finite() && span >= 1e-6 * range.start.abs().max(range.end.abs()).max(1.0)) {
        return text_width(&fmt(&range.start), tick_px);
    }
    RangedCoordf64::from(range)
        .key_points(n)
        .iter()
        .map(|v| text_width(&fmt(v), tick_px))
        .fold(0.0, f64::max)
}

/// Text boxes already drawn inside a plot (backend pixels), so that notes never overlap.
pub(super) struct Notes {
    /// The plot's pixel box (x0, y0, x1, y1).
    plot: (i32, i32, i32, i32),
    taken: Vec<(i32, i32, i32, i32)>,
}

impl Notes {
    /// Notes inside `chart`'s plotting area.
    pub fn new<DB: DrawingBackend, X: Ranged, Y: Ranged>(
        chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    ) -> Self {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        Self {
            plot: (xr.start, yr.start, xr.end, yr.end),
            taken: Vec::new(),
        }
    }

    /// Like [`Notes::reserve`], but first shifts the box sideways into the plot when it sticks
    /// out left or right; returns the shift (px) when the box was reserved.
    pub fn reserve_inside(&mut self, text: &str, px: f64, at: (i32, i32), pos: Pos) -> Option<i32> {
        let w = text_width(text, px).ceil() as i32;
        let x0 = match pos.h_pos {
            HPos::Left => at.0,
            HPos::Center => at.0 - w / 2,
            HPos::Right => at.0 - w,
        };
        let (lo, hi) = (self.plot.0 + 3, self.plot.2 - 3);
        let dx = if x0 < lo {
            lo - x0
        } else if x0 + w > hi {
            hi - (x0 + w)
        } else {
            0
        };
        self.reserve(text, px, (at.0 + dx, at.1), pos).then_some(dx)
    }

    /// Reserves the box of `text` at `px` anchored at `at` (backend pixels) with `pos`; false
    /// (nothing reserved) when it would leave the plot or overlap a reserved box.
    pub fn reserve(&mut self, text: &str, px: f64, at: (i32, i32), pos: Pos) -> bool {
        let w = text_width(text, px).ceil() as i32;
        let h = px.ceil() as i32;
        let x0 = match pos.h_pos {
            HPos::Left => at.0,
            HPos::Center => at.0 - w / 2,
            HPos::Right => at.0 - w,
        };
        let y0 = match pos.v_pos {
            VPos::Top => at.1,
            VPos::Center => at.1 - h / 2,
            VPos::Bottom => at.1 - h,
        };
        let b = (x0 - 2, y0 - 1, x0 + w + 2, y0 + h + 1);
        let p = self.plot;
        if b.0 < p.0 || b.1 < p.1 || b.2 > p.2 || b.3 > p.3 {
            return false;
        }
        if self
            .taken
            .iter()
            .any(|t| b.0 < t.2 && t.0 < b.2 && b.1 < t.3 && t.1 < b.3)
        {
            return false;
        }
        self.taken.push(b);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_text_cuts_to_the_width() {
        let s = "a long title that cannot fit in a narrow figure at all";
        let w = text_width(s, 20.0);
        assert_eq!(fit_text(s, 20.0, w + 1.0), s);
        let cut = fit_text(s, 20.0, w / 2.0);
        assert!(cut.ends_with("...") && text_width(&cut, 20.0) <= w / 2.0);
    }

    #[test]
    fn compact_legends_put_uavs_on_swatch_lines_and_drop_notes() {
        let mut rows: Vec<(Glyph, String)> = (1..=8)
            .map(|k| (Glyph::Note, format!("UAV{k}")))
            .map(|(_, s)| (Glyph::Line(RGBColor(0, 0, 0)), s))
            .collect();
        rows.push((Glyph::Square(RGBColor(0, 0, 0)), "start".into()));
        rows.push((Glyph::Note, "a detail".into()));
        let full = blocks(&rows, false, 300.0);
        assert_eq!(full.len(), 9);
        assert_eq!(full[8].len(), 2, "the note stays with its row");
        let compact = blocks(&rows, true, 300.0);
        assert!(compact.len() < 5, "{} blocks", compact.len());
        assert!(compact.iter().all(|b| block_w(b) <= 300.0 + 1e-9));
        assert!(compact
            .iter()
            .flatten()
            .all(|l| !matches!(l, Line::Note(_))));
    }

    #[test]
    fn tick_counts_keep_labels_apart() {
        let f = |x: &f64| format!("{x}");
        let count = |n| RangedCoordf64::from(0.0..40.0).key_points(n).len();
        let narrow = count(tick_count(0.0..40.0, 150.0, 14.5, true, &f));
        let wide = count(tick_count(0.0..40.0, 900.0, 14.5, true, &f));
        assert!(narrow < wide, "{narrow} vs {wide}");
        // 150 px hold "0 10 20 30 40" at most, not the 9 labels of a 5 m step.
        assert!((2..=5).contains(&narrow), "{narrow}");
        // A short vertical axis still gets two labels.
        assert!(
            RangedCoordf64::from(-3.6..3.6)
                .key_points(tick_count(-3.6..3.6, 60.0, 14.5, false, &f))
                .len()
                >= 2
        );
    }
}
