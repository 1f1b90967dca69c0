//! A failed run that is a limit cycle rather than a standstill: UAVs swinging back and forth
//! between close obstacles go nowhere, so the trap test (or the timeout) ends the run, while
//! they fly at speed. Read from the last trap window of the flight (docs/model.md 8.20).

use crate::control::Memory;
use crate::error::Result;
use crate::real::{Real, V2};
use crate::scenario::Scenario;
use crate::sim::{EpisodeSummary, Observer, Outcome};
use std::collections::VecDeque;

/// A UAV whose path over the window is at least this long (m) is moving, not standing.
pub const MOVING_PATH_M: f64 = 1.0;
/// ... and it oscillates when its net displacement is at most this share of that path.
pub const NET_SHARE: f64 = 0.25;

/// The positions of every UAV over the last `window` states.
pub struct WindowWatch {
    window: usize,
    last: Vec<VecDeque<[f64; 2]>>,
}

impl WindowWatch {
    pub fn new(n: usize, window: usize) -> Self {
        Self {
            window: window.max(1),
            last: vec![VecDeque::new(); n],
        }
    }

    /// `(path, net displacement)` of UAV `i` over the window (m).
    pub fn motion(&self, i: usize) -> (f64, f64) {
        let q = &self.last[i];
        let d = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let path = q.iter().zip(q.iter().skip(1)).map(|(a, b)| d(a, b)).sum();
        let net = match (q.front(), q.back()) {
            (Some(a), Some(b)) => d(a, b),
            _ => 0.0,
        };
        (path, net)
    }
}

impl<T: Real> Observer<T> for WindowWatch {
    fn state(
        &mut self,
        _step: u32,
        _t: f64,
        x: &[V2<T>],
        _v: &[V2<T>],
        _u: &[V2<T>],
        _mem: &[Memory<T>],
    ) {
        for (q, p) in self.last.iter_mut().zip(x) {
            if q.len() > self.window {
                q.pop_front();
            }
            q.push_back(p.to_f64());
        }
    }
}

/// The UAVs (0-based) of a trapped or timed-out run `s` of `sc` that were in a limit cycle over
/// its last trap window (5 s by default; 5 s when the trap test is off): short of their
/// targets, flying at least [`MOVING_PATH_M`] while ending within [`NET_SHARE`] of that path
/// from where the window began. Empty for every other run, and for a formation trapped
/// standing. Re-flies `sc` (deterministic, the same run) only when `s` failed that way.
pub fn oscillating_uavs(sc: &Scenario, s: &EpisodeSummary) -> Result<Vec<usize>> {
    if !matches!(s.outcome, Outcome::Trapped | Outcome::Timeout) || s.stuck.is_empty() {
        return Ok(Vec::new());
    }
    let window = if sc.sim.trap_window > 0.0 {
        sc.trap_steps() as usize
    } else {
        (5.0 / sc.sim.dt).round() as usize
    };
    let mut w = WindowWatch::new(sc.n(), window);
    crate::study::fly::<f64, _>(sc, &mut w);
    Ok(s.stuck
        .iter()
        .copied()
        .filter(|&i| {
            let (path, net) = w.motion(i);
            path >= MOVING_PATH_M && net <= NET_SHARE * path
        })
        .collect())
}
