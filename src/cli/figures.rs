//! The figure flags: the page of every static figure ([`PageArgs`]: `run`, `validate`, `sweep`,
//! `merge`, `reproduce`) and the flight figures' own ([`FigureArgs`]: `run --plot`, `validate --plot`).

use clap::Args;
use swarmfield::report::figures::{
    Axis, AxisOption, FigureOptions, LegendPlace, Page, SnapshotTime, Snapshots, AXIS_FIGURES,
    MAX_SNAPSHOTS,
};

#[derive(Args, Debug, Clone)]
pub struct FigureArgs {
    /// Times of the formation snapshot figure (snapshots.svg/.png): a comma-separated list of
    /// seconds, `tf` for the end of the flight (e.g. `0,5,10,tf`), or one whole number N for N
    /// times evenly spaced from 0 to the end (`0` draws no snapshot figure). At most 12.
    #[arg(long, value_name = "TIMES|N", default_value = "4", value_parser = parse_snapshots)]
    pub snapshots: Snapshots,
    /// Do not write formation.gif.
    #[arg(long)]
    pub no_gif: bool,
    #[command(flatten)]
    pub page: PageArgs,
}

/// Size, font, resolution and PDF of every static figure a command draws.
#[derive(Args, Debug, Clone)]
pub struct PageArgs {
    /// Size of every static figure in inches, WIDTH,HEIGHT (e.g. 3.5,2.8 for a journal column);
    /// the layout is fitted so that text printed at this size has --font-pt points.
    #[arg(long, value_name = "W,H", value_parser = parse_size)]
    pub size: Option<[f64; 2]>,
    /// Tick-label size in points at --size (titles and legends scale with it).
    #[arg(long, value_name = "PT", default_value_t = 8.0, requires = "size", value_parser = parse_font_pt)]
    pub font_pt: f64,
    /// PNG resolution in pixels per inch (30 to 1200; default: one pixel per layout pixel, about
    /// 100 per inch without --size).
    #[arg(long, value_name = "DPI", value_parser = parse_dpi)]
    pub dpi: Option<f64>,
    /// Also write every static figure as PDF (vector, text embedded) beside its SVG and PNG.
    #[arg(long)]
    pub pdf: bool,
    /// Leave out the title and subtitle lines (a journal puts them in the caption).
    #[arg(long)]
    pub no_title: bool,
    /// Where legends go: `auto` (right of the plot or below it, whichever leaves the plot
    /// larger), `right`, `below` or `none`.
    #[arg(long, value_name = "PLACE", default_value = "auto", value_parser = parse_legend)]
    pub legend: LegendPlace,
    /// Axis range of one figure, FIGURE:AXIS=LO,HI (e.g. `path_map:y=-5,5`, `spacing:x=0,20`);
    /// repeat for more. FIGURE is a file stem (path_map, snapshots, velocity, spacing,
    /// sweep_scatter, pareto, robustness), AXIS x or y.
    #[arg(long = "limits", value_name = "FIG:AXIS=LO,HI", value_parser = parse_limits)]
    pub limits: Vec<AxisOption>,
    /// Log or linear scale of one figure's axis, FIGURE:AXIS[=on|off] (e.g. `pareto:x`,
    /// `sweep_scatter:y=off`); the Pareto figure's axes are logarithmic where the values span two
    /// decades, and no map axis can be.
    #[arg(long = "log", value_name = "FIG:AXIS[=on|off]", value_parser = parse_log)]
    pub log: Vec<AxisOption>,
}

impl PageArgs {
    /// The page, or a usage error naming the flag and what is allowed.
    pub fn page(&self) -> Result<Page, swarmfield::error::Error> {
        let page = Page {
            size_in: self.size,
            font_pt: self.font_pt,
            dpi: self.dpi,
            pdf: self.pdf,
            title: !self.no_title,
            legend: self.legend,
            axes: self.limits.iter().chain(&self.log).cloned().collect(),
        };
        page.check().map_err(|e| {
            swarmfield::error::Error::Usage(format!("--size/--font-pt/--dpi/--limits/--log: {e}"))
        })?;
        Ok(page)
    }
}

impl FigureArgs {
    /// The figure options, or a usage error naming the flag and what is allowed.
    pub fn options(&self) -> Result<FigureOptions, swarmfield::error::Error> {
        Ok(FigureOptions {
            gif: !self.no_gif,
            snapshots: self.snapshots.clone(),
            page: self.page.page()?,
        })
    }
}

/// A number in `[lo, hi]`, or the message naming the range.
fn in_range(s: &str, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => Err(format!("`{s}`: allowed a number in [{lo}, {hi}] {unit}")),
    }
}

/// `--font-pt`: 4 to 30 points (as [`Page::check`]).
fn parse_font_pt(s: &str) -> Result<f64, String> {
    in_range(s, 4.0, 30.0, "pt")
}

/// `--dpi`: 30 to 1200 pixels per inch (as [`Page::check`]).
fn parse_dpi(s: &str) -> Result<f64, String> {
    in_range(s, 30.0, 1200.0, "pixels per inch")
}

/// `--legend`: one of [`LegendPlace::NAMES`].
fn parse_legend(s: &str) -> Result<LegendPlace, String> {
    LegendPlace::parse(s.trim()).ok_or_else(|| {
        format!(
            "`{s}` is not a legend place; allowed: {}",
            LegendPlace::NAMES.join(", ")
        )
    })
}

/// `FIGURE:AXIS` of `--limits` and `--log`: a figure that takes axis options and `x` or `y`.
fn parse_figure_axis(s: &str, flag: &str) -> Result<(String, Axis), String> {
    let names: Vec<&str> = AXIS_FIGURES.iter().map(|f| f.0).collect();
    let (fig, axis) = s.trim().split_once(':').ok_or_else(|| {
        format!(
            "`{s}`: {flag} takes FIGURE:AXIS, e.g. pareto:x; figures: {}",
            names.join(", ")
        )
    })?;
    if !names.contains(&fig) {
        return Err(format!(
            "`{fig}` is not a figure with axes; allowed: {}",
            names.join(", ")
        ));
    }
    let axis = match axis.trim() {
        "x" => Axis::X,
        "y" => Axis::Y,
        a => return Err(format!("axis `{a}`: allowed x or y")),
    };
    Ok((fig.to_string(), axis))
}

/// `--limits FIGURE:AXIS=LO,HI`.
fn parse_limits(s: &str) -> Result<AxisOption, String> {
    let bad = || format!("`{s}`: allowed FIGURE:AXIS=LO,HI with LO < HI, e.g. path_map:y=-5,5");
    let (fa, r) = s.split_once('=').ok_or_else(bad)?;
    let (figure, axis) = parse_figure_axis(fa, "--limits")?;
    let (lo, hi) = r.split_once(',').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad());
    }
    Ok(AxisOption {
        figure,
        axis,
        range: Some([lo, hi]),
        log: None,
    })
}

/// `--log FIGURE:AXIS[=on|off]`.
fn parse_log(s: &str) -> Result<AxisOption, String> {
    let (fa, v) = s.split_once('=').unwrap_or((s, "on"));
    let (figure, axis) = parse_figure_axis(fa, "--log")?;
    let on = match v.trim() {
        "on" => true,
        "off" => false,
        v => return Err(format!("`{v}` in `{s}`: allowed on or off")),
    };
    let o = AxisOption {
        figure,
        axis,
        range: None,
        log: Some(on),
    };
    Page {
        axes: vec![o.clone()],
        ..Page::default()
    }
    .check()?;
    Ok(o)
}

/// `--size W,H` in inches.
fn parse_size(s: &str) -> Result<[f64; 2], String> {
    let bad = || {
        format!(
            "`{s}` is not a size; allowed: WIDTH,HEIGHT in inches, each in [1, 40], e.g. 3.5,2.8"
        )
    };
    let (w, h) = s.split_once(',').ok_or_else(bad)?;
    let (w, h): (f64, f64) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !((1.0..=40.0).contains(&w) && (1.0..=40.0).contains(&h)) {
        return Err(bad());
    }
    Ok([w, h])
}

/// "wrote DIR/{path_map,snapshots,velocity,spacing}.{svg,png} and DIR/formation.gif".
pub fn wrote_line(dir: &std::path::Path, a: &FigureArgs) -> String {
    let d = dir.display();
    let stems = if a.snapshots == Snapshots::Evenly(0) {
        "path_map,velocity,spacing"
    } else {
        "path_map,snapshots,velocity,spacing"
    };
    let ext = if a.page.pdf { "svg,png,pdf" } else { "svg,png" };
    let mut s = format!("wrote {d}/{{{stems}}}.{{{ext}}}");
    if !a.no_gif {
        s += &format!(" and {d}/formation.gif");
    }
    s
}

/// `--snapshots`: `N` (a lone whole number) or `t1,t2,...` with seconds or `tf`.
pub fn parse_snapshots(s: &str) -> Result<Snapshots, String> {
    let s = s.trim();
    let allowed = "a whole number N (N evenly spaced times) or a comma-separated list of seconds \
                   and `tf`, e.g. 0,5,10,tf";
    if !s.contains(',')
        && !s.contains('.')
        && s.chars().all(|c| c.is_ascii_digit())
        && !s.is_empty()
    {
        let n: usize = s
            .parse()
            .map_err(|_| format!("`{s}` is too large; allowed: 0 to {MAX_SNAPSHOTS}"))?;
        if n > MAX_SNAPSHOTS {
            return Err(format!("{n} snapshots; allowed: 0 to {MAX_SNAPSHOTS}"));
        }
        return Ok(Snapshots::Evenly(n));
    }
    let items: Vec<&str> = s.split(',').map(str::trim).collect();
    if items.len() > MAX_SNAPSHOTS {
        return Err(format!(
            "{} snapshot times; allowed: at most {MAX_SNAPSHOTS}",
            items.len()
        ));
    }
    items
        .iter()
        .map(|&t| match t {
            "tf" | "t_f" | "end" => Ok(SnapshotTime::End),
            _ => match t.parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(SnapshotTime::Seconds(x)),
                Ok(x) => Err(format!("time `{x}` must be finite and >= 0 s")),
                Err(_) => Err(format!("`{t}` is not a time; allowed: {allowed}")),
            },
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Snapshots::At)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshots_flag_reads_counts_and_times() {
        assert_eq!(parse_snapshots("6"), Ok(Snapshots::Evenly(6)));
        assert_eq!(parse_snapshots("0"), Ok(Snapshots::Evenly(0)));
        assert_eq!(
            parse_snapshots("0, 5,10.5,tf"),
            Ok(Snapshots::At(vec![
                SnapshotTime::Seconds(0.0),
                SnapshotTime::Seconds(5.0),
                SnapshotTime::Seconds(10.5),
                SnapshotTime::End
            ]))
        );
        assert_eq!(
            parse_snapshots("5.0"),
            Ok(Snapshots::At(vec![SnapshotTime::Seconds(5.0)]))
        );
        for bad in [
            "",
            "13",
            "-1,2",
            "a",
            "1,,2",
            "nan",
            "inf",
            "99999999999999999999999",
        ] {
            assert!(parse_snapshots(bad).is_err(), "{bad}");
        }
    }
}
