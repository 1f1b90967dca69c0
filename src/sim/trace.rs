//! A recorded trajectory: one sample per UAV per state, as the episode runner reports them to
//! an observer. Its file forms (CSV, `.npy`) are in [`crate::output::trace`].

use crate::control::{Memory, Mode};
use crate::real::{Real, V2};
use crate::sim::Observer;
use std::sync::atomic::{AtomicBool, Ordering};

/// One UAV at one state: time (s), position (m), velocity (m/s), control (m/s^2), mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub x: [f64; 2],
    pub v: [f64; 2],
    pub u: [f64; 2],
    pub mode: Mode,
    /// What the UAV measured of itself at this state and flew on, `[x, y, vx, vy]` (m, m/s):
    /// only on runs with a disturbance on, and not for the final state.
    pub measured: Option<[f64; 4]>,
}

impl Sample {
    /// UAV `i` of one state the episode runner reports to an observer.
    pub fn of<T: Real>(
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
            measured: None,
        }
    }
}

/// The measurements of one step as the trace keeps them, `[x, y, vx, vy]` per UAV.
pub fn measured_rows<T: Real>(x: &[V2<T>], v: &[V2<T>], out: &mut Vec<[f64; 4]>) {
    out.clear();
    out.extend(x.iter().zip(v).map(|(x, v)| {
        let (x, v) = (x.to_f64(), v.to_f64());
        [x[0], x[1], v[0], v[1]]
    }));
}

/// Every state of a run, `samples[k * n + i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub n: usize,
    pub samples: Vec<Sample>,
    /// The measurements reported for the state not yet recorded.
    pending: Vec<[f64; 4]>,
}

impl Trace {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            samples: Vec::new(),
            pending: Vec::new(),
        }
    }
    /// Whether the run recorded measurements (a disturbance was on).
    pub fn has_measurements(&self) -> bool {
        self.samples.iter().any(|s| s.measured.is_some())
    }
    pub fn steps(&self) -> usize {
        self.samples.len().checked_div(self.n).unwrap_or(0)
    }
    pub fn at(&self, k: usize, i: usize) -> &Sample {
        &self.samples[k * self.n + i]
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
            let measured = self.pending.get(i).copied();
            self.samples.push(Sample {
                measured,
                ..Sample::of(t, x, v, u, mem, i)
            });
        }
        self.pending.clear();
    }

    fn measured(&mut self, _step: u32, x: &[V2<T>], v: &[V2<T>]) {
        measured_rows(x, v, &mut self.pending);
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

    fn measured(&mut self, step: u32, x: &[V2<T>], v: &[V2<T>]) {
        self.trace.measured(step, x, v);
    }

    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Two observers fed the same states (the CSV and the `.npy` of one flight).
pub struct Both<'a, A, B>(pub &'a mut A, pub &'a mut B);

impl<T: Real, A: Observer<T>, B: Observer<T>> Observer<T> for Both<'_, A, B> {
    fn state(
        &mut self,
        step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        self.0.state(step, t, x, v, u, mem);
        self.1.state(step, t, x, v, u, mem);
    }

    fn measured(&mut self, step: u32, x: &[V2<T>], v: &[V2<T>]) {
        self.0.measured(step, x, v);
        self.1.measured(step, x, v);
    }

    fn stop_requested(&self) -> bool {
        self.0.stop_requested() || self.1.stop_requested()
    }
}
