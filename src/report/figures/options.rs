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

/// What [`flight_figures`](super::flight_figures) writes besides the path map, velocity and
/// spacing figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureOptions {
    /// Write `formation.gif`.
    pub gif: bool,
    /// Times of the formation snapshot figure (`snapshots.svg`, `.png`); `Evenly(0)` skips it.
    pub snapshots: Snapshots,
}

impl Default for FigureOptions {
    /// Every figure: the GIF and four evenly spaced snapshots.
    fn default() -> Self {
        Self {
            gif: true,
            snapshots: Snapshots::default(),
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
