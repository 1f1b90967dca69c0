//! How a flight's figures are written: which ones, at which snapshot times, and in which formats.

/// When the formation snapshots are taken.
#[derive(Debug, Clone, PartialEq)]
pub enum Snapshots {
    /// `N` times evenly spaced from t = 0 to the end of the flight, both included (N = 1 is the
    /// end alone).
    Evenly(usize),
    /// The given times, in the given order.
    At(Vec<SnapshotTime>),
}

/// One snapshot time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SnapshotTime {
    /// Seconds after the start; a time past the end of the flight is the end.
    Seconds(f64),
    /// The end of the flight (t_f when the formation arrived).
    End,
}

/// Most snapshots one figure draws: beyond this the formations overlap into a blur.
pub const MAX_SNAPSHOTS: usize = 12;

impl Default for Snapshots {
    fn default() -> Self {
        Snapshots::Evenly(4)
    }
}

impl Snapshots {
    /// The sample indices (ascending, distinct) of a trace with `times` (s, ascending): each
    /// requested time maps to the nearest sample (NaN to the first); at most [`MAX_SNAPSHOTS`].
    pub fn steps(&self, times: &[f64]) -> Vec<usize> {
        let Some(&t_end) = times.last() else {
            return Vec::new();
        };
        let last = times.len() - 1;
        // The sample nearest to t (the earlier one on a tie).
        let at = |t: f64| -> usize {
            if t >= t_end || t.is_nan() {
                return last;
            }
            let k = times.partition_point(|&s| s <= t);
            match k {
                0 => 0,
                k if times[k] - t < t - times[k - 1] => k,
                k => k - 1,
            }
        };
        let mut out: Vec<usize> = match self {
            Snapshots::Evenly(0) => Vec::new(),
            Snapshots::Evenly(1) => vec![last],
            Snapshots::Evenly(n) => {
                let n = (*n).min(MAX_SNAPSHOTS);
                (0..n)
                    .map(|k| at(t_end * k as f64 / (n - 1) as f64))
                    .collect()
            }
            Snapshots::At(ts) => ts
                .iter()
                .take(MAX_SNAPSHOTS)
                .map(|s| match *s {
                    SnapshotTime::Seconds(t) => at(t.max(0.0)),
                    SnapshotTime::End => last,
                })
                .collect(),
        };
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Physical size, resolution and formats of the static figures.
///
/// Figures are laid out in layout pixels: text, markers and margins have fixed layout sizes (tick
/// labels 18 px), and the canvas is as many layout pixels as the figure needs. Without a size the
/// canvas is each figure's own (about 1100 x 900) at 100 layout pixels per inch. With `size_in`
/// the canvas becomes `size_in` inches at `18 px * 72 / font_pt` layout pixels per inch, so that
/// printed at that size the tick labels are `font_pt` points and everything else scales with
/// them. SVG and PDF carry the layout (the PDF page is `size_in` inches); the PNG has one pixel
/// per layout pixel, or `dpi` pixels per inch when set (rendered from the SVG).
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Figure size in inches (width, height).
    pub size_in: Option<[f64; 2]>,
    /// Tick-label size in points at `size_in` (default 8; titles and legends scale with it).
    pub font_pt: f64,
    /// PNG resolution in pixels per inch.
    pub dpi: Option<f64>,
    /// Also write `<stem>.pdf` (vector, text embedded) beside the SVG and PNG.
    pub pdf: bool,
    /// Draw the title and subtitle lines (a journal puts them in the caption instead).
    pub title: bool,
    /// Where the legend goes.
    pub legend: LegendPlace,
    /// Axis limits and log scales of named figures.
    pub axes: Vec<AxisOption>,
}

/// Where a figure's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPlace {
    /// Right of the plot or below it, whichever leaves the plot larger (a map: the larger scale).
    #[default]
    Auto,
    /// A column right of the plot.
    Right,
    /// Columns below the plot.
    Below,
    /// No legend.
    None,
}

impl LegendPlace {
    /// The names `--legend` accepts.
    pub const NAMES: [&'static str; 4] = ["auto", "right", "below", "none"];

    /// Parses one of [`Self::NAMES`].
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(Self::Auto),
            "right" => Some(Self::Right),
            "below" => Some(Self::Below),
            "none" => Some(Self::None),
            _ => None,
        }
    }
}

/// One axis of one figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
}

/// Limits or scale of one axis of the figures with one file stem (`path_map`, `pareto`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisOption {
    /// The figure's file stem; `robustness` names every robustness figure.
    pub figure: String,
    pub axis: Axis,
    /// The axis range (data units); `None` keeps the figure's own.
    pub range: Option<[f64; 2]>,
    /// `Some(true)` draws the axis on a log scale, `Some(false)` linear; `None` keeps the figure's
    /// choice (the Pareto figure's axes are logarithmic where a range spans two decades or more).
    pub log: Option<bool>,
}

/// The figures that take axis options, and whether each axis may be logarithmic.
pub const AXIS_FIGURES: [(&str, [bool; 2]); 7] = [
    ("path_map", [false, false]),
    ("snapshots", [false, false]),
    ("velocity", [false, false]),
    ("spacing", [false, true]),
    ("sweep_scatter", [true, true]),
    ("pareto", [true, true]),
    ("robustness", [true, false]),
];

impl Default for Page {
    fn default() -> Self {
        Self {
            size_in: None,
            font_pt: 8.0,
            dpi: None,
            pdf: false,
            title: true,
            legend: LegendPlace::Auto,
            axes: Vec::new(),
        }
    }
}

/// Tick-label size in layout pixels (the layout's reference text size).
const TICK_LAYOUT_PX: f64 = 18.0;
/// Layout pixels per inch without a size.
const DEFAULT_LAYOUT_PPI: f64 = 100.0;
/// Smallest layout canvas (px): below, the legend column and the axis labels leave no plot.
const MIN_CANVAS: (f64, f64) = (560.0, 420.0);
/// Largest PNG side (px), which bounds the bitmap's memory.
const MAX_PNG_PX: f64 = 8000.0;

impl Page {
    /// The axis option of figure `stem` (a robustness figure's stem starts with `robustness`).
    pub fn axis(&self, stem: &str, axis: Axis) -> Option<&AxisOption> {
        self.axes.iter().rev().find(|o| {
            o.axis == axis
                && (o.figure == stem
                    || (o.figure == "robustness" && stem.starts_with("robustness_")))
        })
    }

    /// Layout pixels per inch.
    pub fn layout_ppi(&self) -> f64 {
        match self.size_in {
            Some(_) => TICK_LAYOUT_PX * 72.0 / self.font_pt,
            None => DEFAULT_LAYOUT_PPI,
        }
    }

    /// The layout canvas (px) of a figure whose own canvas is `own`.
    pub fn canvas(&self, own: (u32, u32)) -> (u32, u32) {
        match self.size_in {
            Some([w, h]) => {
                let ppi = self.layout_ppi();
                ((w * ppi).round() as u32, (h * ppi).round() as u32)
            }
            None => own,
        }
    }

    /// Checks the ranges: size 1 to 40 in, font 4 to 30 pt, dpi 30 to 1200, a layout canvas of at
    /// least 560 x 420 px (the size in inches times `18 * 72 / font_pt`) and a PNG of at most
    /// 8000 px a side. The message names the setting and what is allowed.
    pub fn check(&self) -> std::result::Result<(), String> {
        if let Some([w, h]) = self.size_in {
            if !(1.0..=40.0).contains(&w) || !(1.0..=40.0).contains(&h) {
                return Err(format!("size {w} x {h} in: each side must be 1 to 40 in"));
            }
        }
        if !(4.0..=30.0).contains(&self.font_pt) {
            return Err(format!("font size {} pt: allowed 4 to 30 pt", self.font_pt));
        }
        if let Some([w, h]) = self.size_in {
            let ppi = self.layout_ppi();
            if w * ppi < MIN_CANVAS.0 || h * ppi < MIN_CANVAS.1 {
                let pt = TICK_LAYOUT_PX * 72.0 / (MIN_CANVAS.0 / w).max(MIN_CANVAS.1 / h);
                return Err(format!(
                    "{w} x {h} in leaves no room for {} pt text; allowed: at most {:.1} pt at this size, or a larger size",
                    self.font_pt,
                    pt
                ));
            }
        }
        for o in &self.axes {
            let Some((_, logs)) = AXIS_FIGURES.iter().find(|(n, _)| *n == o.figure) else {
                let names: Vec<&str> = AXIS_FIGURES.iter().map(|f| f.0).collect();
                return Err(format!(
                    "no figure `{}` takes axis options; allowed: {}",
                    o.figure,
                    names.join(", ")
                ));
            };
            let a = match o.axis {
                Axis::X => 0,
                Axis::Y => 1,
            };
            let name = ["x", "y"][a];
            if o.log == Some(true) && !logs[a] {
                return Err(format!(
                    "{}:{name} cannot be logarithmic (its values are signed or metres of a map)",
                    o.figure
                ));
            }
            if let Some([lo, hi]) = o.range {
                if !(lo.is_finite() && hi.is_finite() && lo < hi && lo.abs().max(hi.abs()) <= 1e12)
                {
                    return Err(format!(
                        "{}:{name} = {lo},{hi}: allowed two finite numbers LO < HI within +-1e12",
                        o.figure
                    ));
                }
            }
        }
        if let Some(d) = self.dpi {
            if !(30.0..=1200.0).contains(&d) {
                return Err(format!("dpi {d}: allowed 30 to 1200"));
            }
            let (w, h) = self.canvas((1200, 940));
            let s = d / self.layout_ppi();
            if w as f64 * s > MAX_PNG_PX || h as f64 * s > MAX_PNG_PX {
                return Err(format!(
                    "dpi {d} gives a PNG over {MAX_PNG_PX} px a side; allowed: a smaller --dpi or --size"
                ));
            }
        }
        Ok(())
    }
}

/// What [`flight_figures`](super::flight_figures) writes besides the path map, velocity and
/// spacing figures, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureOptions {
    /// Write `formation.gif`.
    pub gif: bool,
    /// Times of the formation snapshot figure (`snapshots.svg`, `.png`); `Evenly(0)` skips it.
    pub snapshots: Snapshots,
    /// Size, resolution and formats of the static figures.
    pub page: Page,
}

impl Default for FigureOptions {
    /// Every figure: the GIF and four evenly spaced snapshots, SVG and PNG at the default layout.
    fn default() -> Self {
        Self {
            gif: true,
            snapshots: Snapshots::default(),
            page: Page::default(),
        }
    }
}

impl FigureOptions {
    /// The static figures only (no GIF).
    pub fn without_gif(mut self) -> Self {
        self.gif = false;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_wide_page_scales_the_layout_to_the_font() {
        let p = Page {
            size_in: Some([3.5, 2.8]),
            font_pt: 8.0,
            dpi: Some(300.0),
            pdf: true,
            ..Page::default()
        };
        assert_eq!(p.check(), Ok(()));
        // 8 pt ticks: 18 layout px per 8/72 in, so 162 px per inch.
        assert!((p.layout_ppi() - 162.0).abs() < 1e-9);
        assert_eq!(p.canvas((1, 1)), (567, 454));
        assert!(Page {
            font_pt: 12.0,
            ..p.clone()
        }
        .check()
        .is_err());
        assert!(Page {
            dpi: Some(5000.0),
            ..p.clone()
        }
        .check()
        .is_err());
        assert!(Page {
            size_in: Some([0.5, 3.0]),
            ..p.clone()
        }
        .check()
        .is_err());
        assert_eq!(Page::default().canvas((1120, 940)), (1120, 940));
    }

    #[test]
    fn snapshot_steps_map_times_to_samples() {
        let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        assert_eq!(Snapshots::Evenly(3).steps(&times), vec![0, 50, 100]);
        assert_eq!(Snapshots::Evenly(1).steps(&times), vec![100]);
        assert!(Snapshots::Evenly(0).steps(&times).is_empty());
        let at = Snapshots::At(vec![
            SnapshotTime::End,
            SnapshotTime::Seconds(5.0),
            SnapshotTime::Seconds(0.0),
            SnapshotTime::Seconds(99.0),
            SnapshotTime::Seconds(f64::NAN),
        ]);
        assert_eq!(at.steps(&times), vec![0, 50, 100]);
        assert_eq!(Snapshots::Evenly(1000).steps(&times).len(), MAX_SNAPSHOTS);
        assert!(Snapshots::Evenly(4).steps(&[]).is_empty());
    }
}
