//! The file forms of a recorded trajectory ([`crate::sim::trace`]): `trajectory.csv` and
//! `trajectory.npy`, written as the episode flies or from a [`Trace`].

use crate::control::{Memory, Mode};
use crate::real::{Real, V2};
use crate::scenario::Scenario;
use crate::sim::Observer;
use std::io::{Seek, SeekFrom, Write};

use crate::sim::trace::measured_rows;
pub use crate::sim::trace::{Both, Sample, Trace, TraceUntil};

impl Trace {
    /// `t,uav,x,y,vx,vy,ux,uy,mode` with 1-based UAV numbers, and
    /// `x_meas,y_meas,vx_meas,vy_meas` after them when the run recorded measurements.
    pub fn write_csv<W: Write>(&self, w: W) -> std::io::Result<()> {
        self.write_csv_every(w, 1)
    }

    /// [`Trace::write_csv`] of every `every`-th state (steps 0, K, 2K, ...; `every` >= 1), the
    /// rows [`CsvTrace`] writes with the same `every`.
    pub fn write_csv_every<W: Write>(&self, mut w: W, every: u32) -> std::io::Result<()> {
        let measured = self.has_measurements();
        write_header(&mut w, measured)?;
        for k in (0..self.steps()).step_by(every.max(1) as usize) {
            for i in 0..self.n {
                write_sample_row(&mut w, self.at(k, i), i, measured)?;
            }
        }
        Ok(())
    }

    /// [`NpyTrace`]'s array of every `every`-th state.
    pub fn write_npy_every<W: Write + Seek>(&self, w: W, every: u32) -> std::io::Result<()> {
        let mut npy = NpyTrace::new(w, self.n, 1)?;
        for k in (0..self.steps()).step_by(every.max(1) as usize) {
            for i in 0..self.n {
                npy.row(self.at(k, i))?;
            }
            npy.states += 1;
        }
        npy.finish()
    }
}

/// Code of a mode in `trajectory.npy`, the index of `mode_time` (FREE, APF, ESCAPE).
pub fn mode_code(m: Mode) -> f64 {
    match m {
        Mode::Free => 0.0,
        Mode::Apf => 1.0,
        Mode::Escape => 2.0,
    }
}

/// Columns of the last axis of `trajectory.npy`.
pub const TRAJECTORY_NPY_COLUMNS: [&str; 8] = ["t", "x", "y", "vx", "vy", "ux", "uy", "mode"];

/// Room reserved for the `.npy` header (magic, version, length, dict, padding), so that the
/// shape, known only at the end, is written over it in place: a multiple of 64 as the format
/// asks, with space for any shape of u32 states.
const NPY_HEADER_BYTES: usize = 128;

/// `trajectory.npy` while the episode flies: a NumPy format 1.0 array of little-endian f64 of
/// shape (states, n, 8), the columns [`TRAJECTORY_NPY_COLUMNS`] (mode as [`mode_code`]), of every
/// `every`-th state as [`CsvTrace`] writes it. The header is rewritten with the final shape by
/// [`NpyTrace::finish`].
pub struct NpyTrace<W: Write + Seek> {
    w: W,
    n: usize,
    every: u32,
    states: u64,
    error: Option<std::io::Error>,
}

fn npy_header(states: u64, n: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({states}, {n}, 8), }}");
    let mut h = b"\x93NUMPY\x01\x00".to_vec();
    let len = NPY_HEADER_BYTES - 10;
    h.extend_from_slice(&(len as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.resize(NPY_HEADER_BYTES - 1, b' ');
    h.push(b'\n');
    h
}

impl<W: Write + Seek> NpyTrace<W> {
    /// Writes a header for an empty array at once; `every` >= 1.
    pub fn new(mut w: W, n: usize, every: u32) -> std::io::Result<Self> {
        w.write_all(&npy_header(0, n))?;
        Ok(Self {
            w,
            n,
            every: every.max(1),
            states: 0,
            error: None,
        })
    }

    fn row(&mut self, s: &Sample) -> std::io::Result<()> {
        let vals = [
            s.t,
            s.x[0],
            s.x[1],
            s.v[0],
            s.v[1],
            s.u[0],
            s.u[1],
            mode_code(s.mode),
        ];
        for v in vals {
            self.w.write_all(&v.to_le_bytes())?;
        }
        Ok(())
    }

    /// Writes the final shape into the header; returns the first write error, if any.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.w.seek(SeekFrom::Start(0))?;
        self.w.write_all(&npy_header(self.states, self.n))?;
        self.w.seek(SeekFrom::End(0))?;
        self.w.flush()
    }
}

/// Every UAV's sample of one state through `row` (sample, UAV index), stopping at the first
/// write error: the loop the streaming observers share.
fn write_samples<T: Real>(
    t: f64,
    x: &[V2<T>],
    v: &[V2<T>],
    u: &[V2<T>],
    mem: &[Memory<T>],
    mut row: impl FnMut(&Sample, usize) -> std::io::Result<()>,
) -> std::io::Result<()> {
    for i in 0..x.len() {
        row(&Sample::of(t, x, v, u, mem, i), i)?;
    }
    Ok(())
}

impl<T: Real, W: Write + Seek> Observer<T> for NpyTrace<W> {
    fn state(
        &mut self,
        step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        if self.error.is_some() || step % self.every != 0 {
            return;
        }
        self.error = write_samples(t, x, v, u, mem, |s, _| self.row(s)).err();
        if self.error.is_none() {
            self.states += 1;
        }
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some()
    }
}

/// Header line of `trajectory.csv` (no newline).
pub const TRAJECTORY_CSV_HEADER: &str = "t,uav,x,y,vx,vy,ux,uy,mode";
/// The columns a disturbed run adds after [`TRAJECTORY_CSV_HEADER`]: the measured own state.
pub const TRAJECTORY_CSV_MEASURED: &str = "x_meas,y_meas,vx_meas,vy_meas";

fn write_header<W: Write>(mut w: W, measured: bool) -> std::io::Result<()> {
    if measured {
        writeln!(w, "{TRAJECTORY_CSV_HEADER},{TRAJECTORY_CSV_MEASURED}")
    } else {
        writeln!(w, "{TRAJECTORY_CSV_HEADER}")
    }
}

/// One `trajectory.csv` row of UAV `uav` (0-based; written 1-based) with its newline; with
/// `measured`, the measurement columns (empty where the state has none).
fn write_sample_row<W: Write>(
    mut w: W,
    s: &Sample,
    uav: usize,
    measured: bool,
) -> std::io::Result<()> {
    write!(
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
    )?;
    match (measured, s.measured) {
        (false, _) => writeln!(w),
        (true, None) => writeln!(w, ",,,,"),
        (true, Some(m)) => writeln!(w, ",{:.6},{:.6},{:.6},{:.6}", m[0], m[1], m[2], m[3]),
    }
}

/// Writes `trajectory.csv` while the episode flies, so its memory does not grow with the run;
/// the bytes equal [`Trace::write_csv`]'s. The first write error is kept and asks the episode
/// to stop (see [`Observer::stop_requested`]).
pub struct CsvTrace<W: Write> {
    w: W,
    every: u32,
    error: Option<std::io::Error>,
    /// `None` until the first state; then whether the rows carry measurements (a disturbed
    /// run measures before its first state).
    measured: Option<bool>,
    pending: Vec<[f64; 4]>,
}

impl<W: Write> CsvTrace<W> {
    /// Rows of every state.
    pub fn new(w: W) -> Self {
        Self::every(w, 1)
    }

    /// Rows of steps 0, `every`, 2 `every`, ... (`every` >= 1). The header is written with
    /// the first state, when it is known whether the run measures.
    pub fn every(w: W, every: u32) -> Self {
        Self {
            w,
            every: every.max(1),
            error: None,
            measured: None,
            pending: Vec::new(),
        }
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
        step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    ) {
        let first = self.measured.is_none();
        let measured = *self.measured.get_or_insert(!self.pending.is_empty());
        if first {
            self.error = write_header(&mut self.w, measured).err();
        }
        let pending = std::mem::take(&mut self.pending);
        if self.error.is_some() || step % self.every != 0 {
            return;
        }
        let w = &mut self.w;
        self.error = write_samples(t, x, v, u, mem, |s, i| {
            let s = Sample {
                measured: pending.get(i).copied(),
                ..*s
            };
            write_sample_row(&mut *w, &s, i, measured)
        })
        .err();
    }

    fn measured(&mut self, _step: u32, x: &[V2<T>], v: &[V2<T>]) {
        measured_rows(x, v, &mut self.pending);
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some()
    }
}

/// `obstacles.csv` beside a trajectory: `obstacle,x_m,y_m,radius_m`, 1-based as in the paper.
pub fn write_obstacles_csv<W: Write>(sc: &Scenario, mut w: W) -> std::io::Result<()> {
    writeln!(w, "obstacle,x_m,y_m,radius_m")?;
    for (k, o) in sc.obstacles.iter().enumerate() {
        writeln!(w, "{},{},{},{}", k + 1, o.center[0], o.center[1], o.radius)?;
    }
    Ok(())
}

/// `edges.csv` beside a trajectory: the communication graph's edges `a,b` (1-based, a < b) and
/// the desired spacing `desired_m` from the formation offsets.
pub fn write_edges_csv<W: Write>(sc: &Scenario, mut w: W) -> std::io::Result<()> {
    writeln!(w, "a,b,desired_m")?;
    for i in 0..sc.n() {
        for j in sc.graph.neighbours(i).filter(|&j| j > i) {
            let (p, q) = (sc.uavs[i].offset, sc.uavs[j].offset);
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            writeln!(w, "{},{},{}", i + 1, j + 1, crate::output::sig(d))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::fly;

    #[test]
    fn thinned_csv_and_npy_of_the_flight_equal_those_of_the_recorded_trace() {
        let sc = crate::scenario::Scenario::default_paper();
        let mut trace = Trace::new(sc.n());
        fly::<f64, _>(&sc, &mut trace);
        for every in [1, 7] {
            let mut streamed = CsvTrace::every(Vec::new(), every);
            let mut npy = NpyTrace::new(std::io::Cursor::new(Vec::new()), sc.n(), every).unwrap();
            fly::<f64, _>(&sc, &mut Both(&mut streamed, &mut npy));
            let mut recorded = Vec::new();
            trace.write_csv_every(&mut recorded, every).unwrap();
            assert_eq!(streamed.w, recorded);
            let states = trace.steps().div_ceil(every as usize);
            let rows = String::from_utf8(recorded).unwrap().lines().count() - 1;
            assert_eq!(rows, states * sc.n());
            npy.finish().unwrap();
        }
    }

    #[test]
    fn a_disturbed_flight_records_what_each_uav_measured_beside_its_true_state() {
        let sc = crate::scenario::Scenario::default_paper()
            .with_setting("sensing.position_sigma", 0.2.into())
            .unwrap();
        let mut trace = Trace::new(sc.n());
        fly::<f64, _>(&sc, &mut trace);
        let last = trace.steps() - 1;
        assert!(
            trace.at(last, 0).measured.is_none(),
            "the final state flies no law"
        );
        // Every other state has a measurement, off the true position by the noise and with
        // the true velocity (no velocity noise).
        let mut off = 0.0f64;
        for k in 0..last {
            for i in 0..sc.n() {
                let s = trace.at(k, i);
                let m = s.measured.expect("measured");
                assert_eq!([m[2], m[3]], s.v);
                off = off.max((m[0] - s.x[0]).abs());
            }
        }
        assert!(off > 0.2 && off < 2.0, "largest position error {off} m");
        // The streamed CSV has the same rows and the measurement columns.
        let mut streamed = CsvTrace::every(Vec::new(), 5);
        fly::<f64, _>(&sc, &mut streamed);
        let mut recorded = Vec::new();
        trace.write_csv_every(&mut recorded, 5).unwrap();
        assert_eq!(streamed.w, recorded);
        let text = String::from_utf8(recorded).unwrap();
        assert!(text.starts_with(&format!(
            "{TRAJECTORY_CSV_HEADER},{TRAJECTORY_CSV_MEASURED}\n"
        )));
        // An undisturbed flight keeps the plain header.
        let mut plain = CsvTrace::new(Vec::new());
        fly::<f64, _>(&crate::scenario::Scenario::default_paper(), &mut plain);
        assert!(String::from_utf8(plain.w)
            .unwrap()
            .starts_with(&format!("{TRAJECTORY_CSV_HEADER}\n")));
    }

    #[test]
    fn the_npy_file_has_the_numpy_header_and_the_states() {
        let sc = crate::scenario::Scenario::default_paper();
        let mut trace = Trace::new(sc.n());
        fly::<f64, _>(&sc, &mut trace);
        let mut buf = std::io::Cursor::new(Vec::new());
        trace.write_npy_every(&mut buf, 10).unwrap();
        let bytes = buf.into_inner();
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
        let states = trace.steps().div_ceil(10);
        assert!(
            header.contains(&format!("'shape': ({states}, {}, 8)", sc.n())),
            "{header}"
        );
        assert!(header.ends_with('\n'));
        assert_eq!(bytes.len(), 10 + len + states * sc.n() * 8 * 8);
        // UAV 2 at state 3 (step 30): its x and its mode code.
        let at = |k: usize, i: usize, c: usize| {
            let o = 10 + len + ((k * sc.n() + i) * 8 + c) * 8;
            f64::from_le_bytes(bytes[o..o + 8].try_into().unwrap())
        };
        let s = trace.at(30, 1);
        assert_eq!(at(3, 1, 0), s.t);
        assert_eq!(at(3, 1, 1), s.x[0]);
        assert_eq!(at(3, 1, 7), mode_code(s.mode));
    }
}
