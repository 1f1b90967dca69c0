//! The robustness study (`swarmfield robustness`): how the outcome rates of one or more
//! controllers change over a grid of scenario settings (disturbance levels, gains, any
//! [`SettingKey`]), each cell flown on the same random fields (or the scenario's own obstacles)
//! times `repeats` noise seeds.
//!
//! A cell is flown as candidates of the tuner ([`Candidate`] carrying the cell's [`Settings`] and
//! the controller's weights), one candidate per repeat, so every [`Evaluator`] (CPU lanes, CPU
//! scalar, GPU) flies it unchanged. Repeat `r` sets `disturbance.seed = seed + r` where the
//! scenario has that key. Cells run in a fixed order (controller, then the grid with the first
//! `--vary` slowest), each reduced over its episodes in (repeat, field) order, so the rows do
//! not depend on the thread count, the chunking or an interruption and resume.
//!
//! Rates come with Wilson score intervals ([`wilson`]). The grid is an ask/tell strategy of the
//! executor ([`crate::tune::exec`]); everything here returns data, and the rows and documents go
//! to a [`CellStore`] (the run directory's, [`crate::output::robustness`], writes the files).

use crate::error::{Error, Result};
use crate::scenario::fields::{generate, Field};
use crate::scenario::{FieldSpec, Scenario, SettingKey, Settings};
use crate::sim::Outcome;
use crate::tune::evaluate::{Candidate, EpisodeResult, Evaluator};
use crate::tune::exec::{drive, Batch, Control, Exec, Strategy};

/// The key that selects the noise draws of an episode (the disturbance engine's seed).
pub const SEED_KEY: &str = "disturbance.seed";

pub use crate::scenario::fields::own_field;
pub use crate::tune::score::{wilson, Z95};

/// Most cells of one study (controllers x grid): bounds the rows held in memory.
pub const MAX_CELLS: u64 = 1 << 20;

/// Most episodes of one cell (repeats x fields): a cell's results are held at once.
pub const MAX_CELL_EPISODES: u64 = 1 << 22;

/// Largest `seed + repeats` when the seed is a setting: the settings are f64, exact up to 2^53.
pub const MAX_NOISE_SEED: u64 = 1 << 53;

/// One varied setting and its levels (in the order given).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: SettingKey,
    pub levels: Vec<f64>,
}

impl Axis {
    /// Parses `KEY=v1,v2,...` (a [`SettingKey`] name and at least one finite number, no
    /// repeats). Whether a level is in range is the scenario's check ([`Grid::check`]).
    pub fn parse(s: &str) -> std::result::Result<Axis, String> {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| format!("--vary `{s}`: give KEY=v1,v2,..., e.g. params.k_c=0.5,1,2"))?;
        let key = SettingKey::parse(k.trim()).map_err(|e| format!("--vary: {e}"))?;
        if SettingKey::parse(SEED_KEY) == Ok(key) {
            return Err(format!(
                "--vary {SEED_KEY}: the noise seeds are set by --seed and --repeats"
            ));
        }
        let mut levels = Vec::new();
        for t in v.split(',') {
            let t = t.trim();
            if t.is_empty() {
                return Err(format!(
                    "--vary {k}: empty level in `{v}`; give a comma-separated list of numbers, e.g. {k}=0,0.1,0.3"
                ));
            }
            let x: f64 = t.parse().map_err(|_| {
                format!("--vary {k}: `{t}` is not a number; give a comma-separated list of numbers")
            })?;
            if !x.is_finite() {
                return Err(format!("--vary {k}: `{t}` is not a finite number"));
            }
            if levels.contains(&x) {
                return Err(format!("--vary {k}: level {t} is given twice"));
            }
            levels.push(x);
        }
        Ok(Axis { key, levels })
    }
}

/// The grid of varied settings: every combination of the axes' levels.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Combinations (1 without axes: the scenario as it is).
    pub fn len(&self) -> u64 {
        self.axes
            .iter()
            .fold(1u64, |n, a| n.saturating_mul(a.levels.len() as u64))
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Level index of each axis of combination `g` (the first axis slowest).
    pub fn levels_of(&self, mut g: u64) -> Vec<usize> {
        let mut idx = vec![0; self.axes.len()];
        for (a, axis) in self.axes.iter().enumerate().rev() {
            let n = axis.levels.len() as u64;
            idx[a] = (g % n) as usize;
            g /= n;
        }
        idx
    }

    /// The setting values of combination `g`, in axis order.
    pub fn values_of(&self, g: u64) -> Vec<f64> {
        self.levels_of(g)
            .iter()
            .zip(&self.axes)
            .map(|(&i, a)| a.levels[i])
            .collect()
    }

    /// Checks the axes against `sc`: distinct keys, at most [`crate::scenario::setting::MAX_SETTINGS`]
    /// with the seed, and every level accepted by the scenario's own check of its block.
    pub fn check(&self, sc: &Scenario, with_seed: bool) -> Result<()> {
        let most = crate::scenario::setting::MAX_SETTINGS - usize::from(with_seed);
        if self.axes.len() > most {
            return Err(Error::Usage(format!(
                "--vary is given {} times; at most {most} settings can be varied at once",
                self.axes.len()
            )));
        }
        for (i, a) in self.axes.iter().enumerate() {
            if self.axes[..i].iter().any(|b| b.key == a.key) {
                return Err(Error::Usage(format!(
                    "--vary {} is given twice; list all its levels in one --vary",
                    a.key
                )));
            }
            for &x in &a.levels {
                let mut s = sc.clone();
                s.set(a.key, x)
                    .map_err(|e| Error::Usage(format!("--vary {}={x}: {}", a.key, e.msg.trim())))?;
            }
        }
        Ok(())
    }
}

/// One controller of the study: a label for the files and the scenario it flies (its preset and
/// weights applied).
#[derive(Debug, Clone)]
pub struct Controller {
    /// Shown in the files and figures (e.g. `iapf-optimal`, `weights best.toml`); no commas.
    pub label: String,
    pub scenario: Scenario,
}

/// What makes two runs the same study (checked by `--resume`).
#[derive(Debug, Clone)]
pub struct Plan {
    pub controllers: Vec<Controller>,
    pub grid: Grid,
    /// Random fields per cell; 0 flies the scenario's own obstacles (one field).
    pub fields: u64,
    pub field_spec: FieldSpec,
    /// Noise seeds per cell and field.
    pub repeats: u32,
    /// Master seed: field k from (seed, k), repeat r with noise seed `seed + r`.
    pub seed: u64,
}

impl Plan {
    /// Cells of the whole study (controllers x grid).
    pub fn cells(&self) -> u64 {
        self.grid
            .len()
            .saturating_mul(self.controllers.len() as u64)
    }

    /// Fields each cell flies (1 for the scenario's own obstacles).
    pub fn field_count(&self) -> u64 {
        self.fields.max(1)
    }

    /// Episodes of one cell.
    pub fn cell_episodes(&self) -> u64 {
        self.field_count().saturating_mul(self.repeats as u64)
    }

    /// The key the repeats set: `disturbance.seed`, when this build has it and some
    /// disturbance can be on (the scenario's, or a varied disturbance key). Without one the
    /// seed changes nothing, and leaving it out keeps the cells flyable on every backend.
    pub fn seed_key(&self) -> Option<SettingKey> {
        let key = SettingKey::parse(SEED_KEY).ok()?;
        let varied = self.grid.axes.iter().any(|a| a.key.block() == key.block());
        let in_scenario = self
            .controllers
            .iter()
            .any(|c| !c.scenario.disturbance.is_off());
        (varied || in_scenario).then_some(key)
    }

    /// Every check that does not fly anything.
    pub fn check(&self) -> Result<()> {
        if self.controllers.is_empty() {
            return Err(Error::Usage(
                "give at least one --controller or --weights".into(),
            ));
        }
        if self.repeats == 0 {
            return Err(Error::Usage("--repeats must be at least 1".into()));
        }
        let seed_key = self.seed_key();
        if self.repeats > 1 && seed_key.is_none() {
            return Err(Error::Usage(format!(
                "--repeats {}: no disturbance is on (in the scenario or a varied disturbance key), so every repeat would fly the same episode; use --repeats 1",
                self.repeats
            )));
        }
        if seed_key.is_some() && self.seed.saturating_add(self.repeats as u64) > MAX_NOISE_SEED {
            return Err(Error::Usage(format!(
                "--seed {} with --repeats {}: the noise seeds seed + r must stay below 2^53",
                self.seed, self.repeats
            )));
        }
        if self.cells() > MAX_CELLS {
            return Err(Error::Usage(format!(
                "{} cells (controllers x every combination of the --vary levels): at most {MAX_CELLS}",
                self.cells()
            )));
        }
        if self.cell_episodes() > MAX_CELL_EPISODES {
            return Err(Error::Usage(format!(
                "--fields {} x --repeats {}: {} episodes per cell, at most {MAX_CELL_EPISODES}",
                self.field_count(),
                self.repeats,
                self.cell_episodes()
            )));
        }
        let most = crate::tune::sweep::max_fields(&self.field_spec);
        if self.fields > most {
            return Err(Error::Usage(format!(
                "--fields {} is too large: at most {most} fields of {} obstacles fit the memory the fields may take",
                self.fields, self.field_spec.count
            )));
        }
        for c in &self.controllers {
            self.grid.check(&c.scenario, seed_key.is_some())?;
        }
        Ok(())
    }

    /// The fields every cell flies: `fields` random fields of the first controller's scenario
    /// (all controllers share starts and targets), or its own obstacles as one field.
    pub fn make_fields(&self) -> Result<Vec<Field>> {
        let sc = &self.controllers[0].scenario;
        if self.fields == 0 {
            return own_field(sc, "--fields 0").map(|f| vec![f]);
        }
        let (starts, targets) = (sc.starts(), sc.targets());
        (0..self.fields)
            .map(|k| {
                generate(&self.field_spec, self.seed, k, &starts, &targets)
                    .map_err(|e| crate::scenario::fields::field_error(e, sc))
            })
            .collect()
    }

    /// Candidates of cell `cell` (global index, controller-major): one per repeat.
    pub fn candidates(&self, cell: u64) -> (usize, Vec<Candidate>) {
        let g = self.grid.len();
        let c = (cell / g) as usize;
        let values = self.grid.values_of(cell % g);
        let weights = self.controllers[c].scenario.controller.weights;
        let seed_key = self.seed_key();
        let cands = (0..self.repeats as u64)
            .map(|r| {
                let mut s = Settings::default();
                for (a, &x) in self.grid.axes.iter().zip(&values) {
                    s.push(a.key, x);
                }
                if let Some(k) = seed_key {
                    s.push(k, (self.seed + r) as f64);
                }
                Candidate {
                    id: cell * self.repeats as u64 + r,
                    weights,
                    settings: s,
                }
            })
            .collect();
        (c, cands)
    }
}

/// The statistics of one cell. Times in s, lengths in m; `mean_tf_s` and `worst_tf_s` are over
/// the arrivals (NaN without any).
#[derive(Debug, Clone, PartialEq)]
pub struct CellStats {
    /// Global cell index (controller-major, then the grid with the first axis slowest).
    pub cell: u64,
    /// Index into [`Plan::controllers`].
    pub controller: usize,
    /// The varied settings' values, in axis order.
    pub values: Vec<f64>,
    pub episodes: u64,
    pub arrived: u64,
    pub collided: u64,
    pub timeout: u64,
    /// Stopped early because nobody moved over the trap window.
    pub trapped: u64,
    pub numeric_fault: u64,
    pub mean_tf_s: f64,
    pub worst_tf_s: f64,
    /// Mean over all episodes of the time-averaged formation error
    /// `(1/t_end) int sum_{i<j} |d_ij - delta_ij| dt` (m); episodes of zero length count 0.
    pub mean_formation_error_m: f64,
    /// Smallest distance between two UAV centres in any episode (m; +inf with one UAV).
    pub min_spacing_m: f64,
    /// UAV-steps flown (throughput bookkeeping).
    pub uav_steps: u64,
}

impl CellStats {
    /// Reduces a cell's episodes (in (repeat, field) order, so the sums are deterministic).
    pub fn from_results(
        cell: u64,
        controller: usize,
        values: Vec<f64>,
        results: &[EpisodeResult],
        n_uavs: usize,
    ) -> Self {
        let mut s = CellStats {
            cell,
            controller,
            values,
            episodes: results.len() as u64,
            arrived: 0,
            collided: 0,
            timeout: 0,
            trapped: 0,
            numeric_fault: 0,
            mean_tf_s: f64::NAN,
            worst_tf_s: f64::NAN,
            mean_formation_error_m: f64::NAN,
            min_spacing_m: f64::INFINITY,
            uav_steps: 0,
        };
        let (mut tf_sum, mut tf_max, mut fe_sum) = (0.0, f64::NEG_INFINITY, 0.0);
        for r in results {
            s.uav_steps += r.steps as u64 * n_uavs as u64;
            match r.outcome() {
                Outcome::Arrived => {
                    s.arrived += 1;
                    let tf = r.t_end as f64;
                    tf_sum += tf;
                    tf_max = tf_max.max(tf);
                }
                Outcome::Collided => s.collided += 1,
                Outcome::Timeout => s.timeout += 1,
                Outcome::Trapped => s.trapped += 1,
                Outcome::NumericFault => s.numeric_fault += 1,
            }
            let t = r.t_end as f64;
            if t > 0.0 && r.formation_error_integral.is_finite() {
                fe_sum += r.formation_error_integral as f64 / t;
            }
            let sp = r.min_spacing as f64;
            if sp < s.min_spacing_m {
                s.min_spacing_m = sp;
            }
        }
        if s.arrived > 0 {
            s.mean_tf_s = tf_sum / s.arrived as f64;
            s.worst_tf_s = tf_max;
        }
        if s.episodes > 0 {
            s.mean_formation_error_m = fe_sum / s.episodes as f64;
        }
        s
    }

    /// Rate and Wilson 95 % interval of `k` of the episodes.
    pub fn rate(&self, k: u64) -> Rate {
        Rate::of(k, self.episodes)
    }
    pub fn success(&self) -> Rate {
        self.rate(self.arrived)
    }
    pub fn collision(&self) -> Rate {
        self.rate(self.collided)
    }
    /// Did not arrive in time: timeouts and trapped runs together.
    pub fn timeout_any(&self) -> Rate {
        self.rate(self.timeout + self.trapped)
    }
    pub fn trapped_rate(&self) -> Rate {
        self.rate(self.trapped)
    }
}

/// A rate `k/n` with its Wilson 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate {
    pub k: u64,
    pub n: u64,
    pub rate: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Rate {
    pub fn of(k: u64, n: u64) -> Rate {
        let (lo, hi) = wilson(k, n, Z95);
        Rate {
            k,
            n,
            rate: if n > 0 { k as f64 / n as f64 } else { 0.0 },
            lo,
            hi,
        }
    }
}

/// One point of a figure's curve: a level of one axis for one controller, the counts pooled
/// over the other axes' levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginalPoint {
    pub level: f64,
    pub success: Rate,
}

/// Success rate against the levels of axis `a` per controller, pooled over the other axes
/// (the counts of every cell at that level are summed, so the interval is the pooled one).
/// Returns `[controller][level]`.
pub fn marginal(plan: &Plan, cells: &[CellStats], a: usize) -> Vec<Vec<MarginalPoint>> {
    let axis = &plan.grid.axes[a];
    (0..plan.controllers.len())
        .map(|c| {
            axis.levels
                .iter()
                .map(|&level| {
                    let (mut k, mut n) = (0, 0);
                    for s in cells
                        .iter()
                        .filter(|s| s.controller == c && s.values[a] == level)
                    {
                        k += s.arrived;
                        n += s.episodes;
                    }
                    MarginalPoint {
                        level,
                        success: Rate::of(k, n),
                    }
                })
                .collect()
        })
        .collect()
}

/// How to run a study (nothing here changes its results): progress, stop flag, cells per
/// evaluator call (default: the backend's `chunk_episodes()` over the episodes of a cell) and the
/// call limit.
pub type RunOptions = Control;

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Report {
    pub backend: String,
    /// Finished cells, in cell order (earlier runs included on resume).
    pub cells: Vec<CellStats>,
    pub complete: bool,
    /// This call: wall time (s), episodes and UAV-steps flown.
    pub wall_s: f64,
    pub episodes_run: u64,
    pub uav_steps_run: u64,
    /// Wall time over every call on this directory (resume adds up).
    pub total_wall_s: f64,
}

impl Report {
    pub fn uav_steps_per_s(&self) -> f64 {
        crate::tune::sweep::rate(self.uav_steps_run as f64, self.wall_s)
    }
    pub fn episodes_per_s(&self) -> f64 {
        crate::tune::sweep::rate(self.episodes_run as f64, self.wall_s)
    }
}

/// What a store held of an earlier part of the same study.
#[derive(Debug, Clone, Default)]
pub struct Before {
    /// Its finished cells, in cell order.
    pub cells: Vec<CellStats>,
    /// The backend to record.
    pub backend: String,
    pub wall_s: f64,
}

/// Where a study keeps its cells and state (the run directory implements it; `()` keeps
/// nothing): [`begin`](Self::begin), [`state`](Self::state), [`rows`](Self::rows) for every
/// finished chunk, [`state`](Self::state) at the end.
pub trait CellStore {
    /// Opens the store: `None` for a fresh study, or what an earlier part of this one finished.
    fn begin(&mut self, plan: &Plan, fields: &[Field], backend: &str) -> Result<Option<Before>>;
    /// The study's state (before its first new row, and at its end).
    fn state(&mut self, plan: &Plan, report: &Report) -> Result<()>;
    /// Finished cells, in cell order; durable when this returns.
    fn rows(&mut self, plan: &Plan, cells: &[CellStats]) -> Result<()>;
}

/// A study kept in memory only.
impl CellStore for () {
    fn begin(&mut self, _: &Plan, _: &[Field], _: &str) -> Result<Option<Before>> {
        Ok(None)
    }
    fn state(&mut self, _: &Plan, _: &Report) -> Result<()> {
        Ok(())
    }
    fn rows(&mut self, _: &Plan, _: &[CellStats]) -> Result<()> {
        Ok(())
    }
}

/// The grid as ask/tell: chunks of cells in order, each within one controller (a job has one
/// scenario).
struct Cells<'a> {
    plan: &'a Plan,
    fields: &'a [Field],
    next: u64,
    chunk: u64,
    store: &'a mut dyn CellStore,
    report: &'a mut Report,
}

impl Strategy for Cells<'_> {
    fn scenario(&self, i: usize) -> &Scenario {
        &self.plan.controllers[i].scenario
    }
    fn fields(&self) -> &[Field] {
        self.fields
    }
    fn ask(&mut self) -> Result<Option<Batch>> {
        let total = self.plan.cells();
        if self.next >= total {
            return Ok(None);
        }
        let g = self.plan.grid.len();
        let controller_end = (self.next / g + 1) * g;
        let end = (self.next + self.chunk).min(total).min(controller_end);
        let mut candidates = Vec::new();
        let mut c = 0;
        for cell in self.next..end {
            let (ci, cs) = self.plan.candidates(cell);
            c = ci;
            candidates.extend(cs);
        }
        let n = candidates.len();
        Ok(Some(Batch {
            scenario: c,
            candidates,
            fields: 0..self.fields.len(),
            per_call: Some(n),
        }))
    }
    fn tell(&mut self, batch: Batch, results: Vec<EpisodeResult>) -> Result<()> {
        let plan = self.plan;
        let per_cell = plan.cell_episodes() as usize;
        let g = plan.grid.len();
        let n = plan.controllers[batch.scenario].scenario.n();
        let cells = (results.len() / per_cell.max(1)) as u64;
        let stats: Vec<CellStats> = (self.next..self.next + cells)
            .enumerate()
            .map(|(q, cell)| {
                CellStats::from_results(
                    cell,
                    batch.scenario,
                    plan.grid.values_of(cell % g),
                    &results[q * per_cell..(q + 1) * per_cell],
                    n,
                )
            })
            .collect();
        self.store.rows(plan, &stats)?;
        self.next += cells;
        self.report.cells.extend(stats);
        Ok(())
    }
}

/// Runs (or continues, from what `store` holds) the study `plan` with `ev`.
pub fn run(
    plan: &Plan,
    opts: &RunOptions,
    ev: &mut dyn Evaluator,
    store: &mut dyn CellStore,
) -> Result<Report> {
    plan.check()?;
    let fields = plan.make_fields()?;
    let total = plan.cells();
    let mut report = Report {
        backend: ev.name(),
        cells: Vec::new(),
        complete: false,
        wall_s: 0.0,
        episodes_run: 0,
        uav_steps_run: 0,
        total_wall_s: 0.0,
    };
    if let Some(b) = store.begin(plan, &fields, &report.backend)? {
        report.backend = b.backend;
        report.total_wall_s = b.wall_s;
        report.cells = b.cells;
    }
    let next = report.cells.len() as u64;
    report.complete = next == total;
    store.state(plan, &report)?;
    let per_cell = plan.cell_episodes();
    opts.progress.add_length((total - next) * per_cell);
    let mut exec = Exec::new(ev, opts);
    let chunk = exec.per_call(per_cell);
    let mut cells = Cells {
        plan,
        fields: &fields,
        next,
        chunk,
        store: &mut *store,
        report: &mut report,
    };
    drive(&mut cells, &mut exec, &mut ())?;
    let next = cells.next;
    opts.progress.finish();
    report.wall_s = exec.wall_s();
    report.episodes_run = exec.episodes;
    report.uav_steps_run = exec.uav_steps;
    report.total_wall_s += report.wall_s;
    report.complete = next == total;
    store.state(plan, &report)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Wilson bounds from the formula written out the other way: the roots p of
    /// (p - k/n)^2 = z^2 p (1 - p) / n.
    fn roots(k: f64, n: f64, z: f64) -> (f64, f64) {
        // (1 + z^2/n) p^2 - (2k/n + z^2/n) p + (k/n)^2 = 0
        let a = 1.0 + z * z / n;
        let b = -(2.0 * k / n + z * z / n);
        let c = (k / n) * (k / n);
        let d = (b * b - 4.0 * a * c).sqrt();
        ((-b - d) / (2.0 * a), (-b + d) / (2.0 * a))
    }

    #[test]
    fn wilson_bounds_are_the_roots_of_the_score_equation() {
        for &(k, n) in &[
            (0u64, 10u64),
            (5, 10),
            (10, 10),
            (1, 3),
            (81, 263),
            (2047, 2048),
        ] {
            let (lo, hi) = wilson(k, n, Z95);
            let (rlo, rhi) = roots(k as f64, n as f64, Z95);
            assert!((lo - rlo.max(0.0)).abs() < 1e-12, "{k}/{n}: {lo} vs {rlo}");
            assert!((hi - rhi.min(1.0)).abs() < 1e-12, "{k}/{n}: {hi} vs {rhi}");
            let p = k as f64 / n as f64;
            assert!(lo <= p && p <= hi, "{k}/{n}");
        }
        // Boundary cases of the formula: k = 0 gives lo = 0 and hi = z^2 / (n + z^2).
        let (lo, hi) = wilson(0, 10, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - Z95 * Z95 / (10.0 + Z95 * Z95)).abs() < 1e-12);
        // Symmetric around 1/2 for k = n/2, and narrower with more trials.
        let (a, b) = wilson(50, 100, Z95);
        assert!((a + b - 1.0).abs() < 1e-12);
        let (c, d) = wilson(500, 1000, Z95);
        assert!(d - c < b - a);
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn vary_parses_levels_and_refuses_bad_lists() {
        let a = Axis::parse("params.k_c=0.5, 1,2").unwrap();
        assert_eq!(a.key.name(), "params.k_c");
        assert_eq!(a.levels, vec![0.5, 1.0, 2.0]);
        for bad in [
            "params.k_c",
            "params.k_c=",
            "params.k_c=1,,2",
            "params.k_c=1,x",
            "params.k_c=1,nan",
            "params.k_c=1,1",
            "params.nope=1",
        ] {
            assert!(Axis::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_grid_walks_every_combination_first_axis_slowest() {
        let g = Grid {
            axes: vec![
                Axis::parse("params.k_c=1,2").unwrap(),
                Axis::parse("params.d0=3,4,5").unwrap(),
            ],
        };
        assert_eq!(g.len(), 6);
        let all: Vec<Vec<f64>> = (0..6).map(|i| g.values_of(i)).collect();
        assert_eq!(all[0], vec![1.0, 3.0]);
        assert_eq!(all[1], vec![1.0, 4.0]);
        assert_eq!(all[3], vec![2.0, 3.0]);
        assert_eq!(all[5], vec![2.0, 5.0]);
        let sc = Scenario::default_paper();
        assert!(g.check(&sc, false).is_ok());
        let bad = Grid {
            axes: vec![Axis::parse("params.d0=1,-1").unwrap()],
        };
        let e = bad.check(&sc, false).unwrap_err().to_string();
        assert!(e.contains("params.d0=-1"), "{e}");
    }

    #[test]
    fn cell_stats_count_outcomes_and_reduce_over_arrivals() {
        let rec = |o: Outcome, t: f32, fe: f32, sp: f32| EpisodeResult {
            outcome: o.code(),
            steps: 10,
            t_end: t,
            formation_error_integral: fe,
            min_spacing: sp,
            ..Default::default()
        };
        let r = [
            rec(Outcome::Arrived, 20.0, 2.0, 1.5),
            rec(Outcome::Arrived, 30.0, 3.0, 1.0),
            rec(Outcome::Collided, 5.0, 1.0, 0.5),
            rec(Outcome::Trapped, 40.0, 0.0, 2.0),
        ];
        let s = CellStats::from_results(3, 0, vec![0.1], &r, 4);
        assert_eq!((s.arrived, s.collided, s.trapped, s.episodes), (2, 1, 1, 4));
        assert_eq!(s.mean_tf_s, 25.0);
        assert_eq!(s.worst_tf_s, 30.0);
        assert_eq!(s.min_spacing_m, 0.5f32 as f64);
        assert!((s.mean_formation_error_m - (0.1 + 0.1 + 0.2 + 0.0) / 4.0).abs() < 1e-7);
        assert_eq!(s.uav_steps, 160);
        assert_eq!(s.success().rate, 0.5);
        assert_eq!(s.timeout_any().k, 1);
    }
}
