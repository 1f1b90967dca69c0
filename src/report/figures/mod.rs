//! The figures (plotters): path map, formation snapshots, velocity, spacing, the animated
//! formation flight, the sweep scatter and the Pareto panels, one per module. Each static figure
//! is written as SVG and PNG with the same layout (the shared `frame` module): a title, a
//! subtitle (controller and outcome), the plot, and a legend column on the right that never
//! covers data. Axes are in metres and seconds; colours come from [`style`] so UAV k has the
//! same colour in every figure.
//!
//! Output is deterministic: the same inputs give the same bytes (no timestamps, no hash order).

mod animation;
mod escape;
mod frame;
mod inputs;
mod layout;
mod map;
mod options;
mod pareto;
mod path_map;
mod publish;
mod robustness;
mod snapshots;
mod spacing;
pub mod style;
mod sweep_scatter;
mod velocity;

pub use animation::animation;
pub use inputs::{
    contact_marks, ContactMark, Flight, ScatterColour, Sweep, SweepPoint, COSIMULATION,
    FAST_SIMULATOR,
};
pub use layout::text_width;
pub use options::{
    Axis, AxisOption, FigureOptions, LegendPlace, Page, SnapshotTime, Snapshots, AXIS_FIGURES,
    MAX_SNAPSHOTS,
};
pub use pareto::{pareto_figure, PARETO};
pub use path_map::path_map;
pub use robustness::{robustness_figures, robustness_stem};
pub use snapshots::snapshots;
pub use spacing::spacing;
pub use sweep_scatter::{sweep_scatter, sweep_scatter_of};
pub use velocity::velocity;

use crate::error::Result;
use std::path::{Path, PathBuf};

/// File stems of a flight's figures inside the output directory.
pub const PATH_MAP: &str = "path_map";
pub const SNAPSHOTS: &str = "snapshots";
pub const VELOCITY: &str = "velocity";
pub const SPACING: &str = "spacing";
pub const ANIMATION: &str = "formation.gif";
pub const SWEEP: &str = "sweep_scatter";

/// Writes the path map, velocity and spacing figures, the snapshot figure (unless
/// `opts.snapshots` selects none) and, with `opts.gif`, `formation.gif`; returns every file.
pub fn flight_figures(dir: &Path, f: &Flight, opts: &FigureOptions) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    let page = &opts.page;
    let mut out = path_map(dir, f, page)?;
    let times: Vec<f64> = (0..f.trace.steps()).map(|k| f.trace.at(k, 0).t).collect();
    let steps = opts.snapshots.steps(&times);
    if !steps.is_empty() {
        out.extend(snapshots(dir, f, &steps, page)?);
    }
    out.extend(velocity(dir, f, page)?);
    out.extend(spacing(dir, f, page)?);
    if opts.gif {
        let p = dir.join(ANIMATION);
        animation(&p, f)?;
        out.push(p);
    }
    Ok(out)
}
