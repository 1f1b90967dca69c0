//! A recorded trajectory (one row per UAV per state) and its CSV form.

use crate::control::{Memory, Mode};
use crate::real::{Real, V2};
use crate::sim::Observer;
use std::io::Write;

/// One UAV at one state: time (s), position (m), velocity (m/s), control (m/s^2), mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub x: [f64; 2],
    pub v: [f64; 2],
    pub u: [f64; 2],
    pub mode: Mode,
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
        writeln!(w, "t,uav,x,y,vx,vy,ux,uy,mode")?;
        for (q, s) in self.samples.iter().enumerate() {
            writeln!(
                w,
                "{:.4},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{}",
                s.t,
                q % self.n + 1,
                s.x[0],
                s.x[1],
                s.v[0],
                s.v[1],
                s.u[0],
                s.u[1],
                s.mode.name()
            )?;
        }
        Ok(())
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
            self.samples.push(Sample {
                t,
                x: x[i].to_f64(),
                v: v[i].to_f64(),
                u: u[i].to_f64(),
                mode: mem[i].mode,
            });
        }
    }
}
