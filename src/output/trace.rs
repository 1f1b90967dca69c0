//! A recorded trajectory (one row per UAV per state) and its CSV form.

use crate::control::{Memory, Mode};
use crate::real::{Real, V2};
use crate::sim::Observer;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// One UAV at one state: time (s), position (m), velocity (m/s), control (m/s^2), mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub x: [f64; 2],
    pub v: [f64; 2],
    pub u: [f64; 2],
    pub mode: Mode,
}

impl Sample {
    /// UAV `i` of one state the episode runner reports to an observer.
    fn of<T: Real>(
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
        i: usize,
    ) -> Self {
        Self {
            t,
            x: x[i].to_f64(),
            v: v[i].to_f64(),
            u: u[i].to_f64(),
            mode: mem[i].mode,
        }
    }
}

/// Every state of a run, `samples[k * n + i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub n: usize,
    pub samples: Vec<Sample>,
}

impl Trace {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            samples: Vec::new(),
        }
    }
    pub fn steps(&self) -> usize {
        self.samples.len().checked_div(self.n).unwrap_or(0)
    }
    pub fn at(&self, k: usize, i: usize) -> &Sample {
        &self.samples[k * self.n + i]
    }

    /// `t,uav,x,y,vx,vy,ux,uy,mode` with 1-based UAV numbers.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{TRAJECTORY_CSV_HEADER}")?;
        for (q, s) in self.samples.iter().enumerate() {
            write_sample_row(&mut w, s, q % self.n)?;
        }
        Ok(())
    }
}

/// Header line of `trajectory.csv` (no newline).
pub const TRAJECTORY_CSV_HEADER: &str = "t,uav,x,y,vx,vy,ux,uy,mode";

/// One `trajectory.csv` row of UAV `uav` (0-based; written 1-based) with its newline.
fn write_sample_row<W: Write>(mut w: W, s: &Sample, uav: usize) -> std::io::Result<()> {
    writeln!(
        w,
        "{:.4},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{}",
        s.t,
        uav + 1,
        s.x[0],
        s.x[1],
        s.v[0],
        s.v[1],
        s.u[0],
        s.u[1],
        s.mode.name()
    )
}

/// Writes `trajectory.csv` while the episode flies, so its memory does not grow with the run;
/// the bytes equal [`Trace::write_csv`]'s. The first write error is kept and asks the episode
/// to stop (see [`Observer::stop_requested`]).
pub struct CsvTrace<W: Write> {
    w: W,
    error: Option<std::io::Error>,
}

impl<W: Write> CsvTrace<W> {
    /// Writes the header at once.
    pub fn new(mut w: W) -> Self {
        let error = writeln!(w, "{TRAJECTORY_CSV_HEADER}").err();
        Self { w, error }
    }

    /// The first write error, if any.
    pub fn finish(self) -> std::io::Result<()> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl<T: Real, W: Write> Observer<T> for CsvTrace<W> {
    fn state(
        &mut self,
        _step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        if self.error.is_some() {
            return;
        }
        for i in 0..x.len() {
            let s = Sample::of(t, x, v, u, mem, i);
            if let Err(e) = write_sample_row(&mut self.w, &s, i) {
                self.error = Some(e);
                return;
            }
        }
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some()
    }
}

impl<T: Real> Observer<T> for Trace {
    fn state(
        &mut self,
        _step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        for i in 0..x.len() {
            self.samples.push(Sample::of(t, x, v, u, mem, i));
        }
    }
}

/// A [`Trace`] that asks the episode to stop once `stop` is raised (Ctrl-C in a front end).
pub struct TraceUntil<'a> {
    pub trace: Trace,
    pub stop: &'a AtomicBool,
}

impl<T: Real> Observer<T> for TraceUntil<'_> {
    fn state(
        &mut self,
        step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        self.trace.state(step, t, x, v, u, mem);
    }

    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}
