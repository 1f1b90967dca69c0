//! How long work tells its caller how far it got. The library never draws a bar or prints a
//! line: front ends (the CLI's terminal bar, a notebook, a test) implement [`Progress`].

use std::fmt;
use std::sync::Arc;

/// Receiver of progress from a sweep, a validation run or a report. Units are whatever the work
/// counts (episodes for a sweep, flights for `reproduce`); all methods default to doing nothing.
pub trait Progress: Send + Sync {
    /// `n` more units of work are now known (the total grows by `n`).
    fn add_length(&self, _n: u64) {}
    /// `n` units finished.
    fn inc(&self, _n: u64) {}
    /// What is being worked on now.
    fn message(&self, _msg: &str) {}
    /// A line for the user that belongs to no result file (e.g. a throughput figure).
    fn note(&self, _line: &str) {}
    /// The work ended (finished or stopped).
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

/// A shared [`Progress`] that options structs can hold, clone and print.
#[derive(Clone)]
pub struct ProgressSink(pub Arc<dyn Progress>);

impl ProgressSink {
    pub fn new(p: impl Progress + 'static) -> Self {
        Self(Arc::new(p))
    }
}

impl Default for ProgressSink {
    fn default() -> Self {
        Self::new(Silent)
    }
}

impl fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ProgressSink")
    }
}

impl std::ops::Deref for ProgressSink {
    type Target = dyn Progress;
    fn deref(&self) -> &Self::Target {
        &*self.0
    }
}
