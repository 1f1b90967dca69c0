//! Output: trajectory traces, CSV and JSON writers.

pub mod trace;
