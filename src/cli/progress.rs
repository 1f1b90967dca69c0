//! The terminal side of long work: an indicatif bar on a terminal, a plain line every 10 s
//! when stderr is a file or a pipe (so a batch log shows the job is alive), and Ctrl-C.

use super::io::note;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;
use swarmfield::progress::Progress;

/// A progress bar counting `unit`s (episodes, fields, flights).
pub struct Bar {
    bar: ProgressBar,
    unit: &'static str,
    /// Off a terminal: the time of the last plain line and the start.
    plain: Option<Mutex<(Instant, Instant)>>,
}

impl Bar {
    /// A bar with `template` (indicatif syntax) when `show` and stderr is a terminal; the plain
    /// 10-second lines when `show` and `plain_lines` and it is not; nothing otherwise.
    pub fn new(show: bool, template: &str, unit: &'static str, plain_lines: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if show {
            let b = ProgressBar::new(0);
            if let Ok(st) = ProgressStyle::with_template(template) {
                b.set_style(st.progress_chars("=> "));
            }
            b
        } else {
            ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::hidden())
        };
        let now = Instant::now();
        Self {
            bar,
            unit,
            plain: (show && plain_lines && !terminal).then(|| Mutex::new((now, now))),
        }
    }

    /// The one bar of every long command: elapsed time, bar, done/total `unit`, rate and ETA,
    /// then the current message (what is running now), with the plain lines off a terminal.
    pub fn counting(show: bool, unit: &'static str) -> Self {
        let template = format!(
            "{{elapsed_precise}} [{{bar:32.cyan/blue}}] {{human_pos}}/{{human_len}} {unit}  {{per_sec}}  ETA {{eta}}  {{msg}}"
        );
        Self::new(show, &template, unit, true)
    }

    /// The sweep's bar: episodes with rate and ETA.
    pub fn episodes(show: bool) -> Self {
        Self::counting(show, "episodes")
    }
}

impl Progress for Bar {
    fn add_length(&self, n: u64) {
        self.bar.inc_length(n);
    }

    fn inc(&self, n: u64) {
        self.bar.inc(n);
        let Some(plain) = &self.plain else { return };
        let Ok(mut g) = plain.lock() else { return };
        if g.0.elapsed().as_secs_f64() < 10.0 {
            return;
        }
        g.0 = Instant::now();
        let (done, len) = (self.bar.position(), self.bar.length().unwrap_or(0));
        let el = g.1.elapsed().as_secs_f64();
        let rate = if el > 0.0 { done as f64 / el } else { 0.0 };
        let eta = if done > 0 {
            el / done as f64 * len.saturating_sub(done) as f64
        } else {
            0.0
        };
        let unit = self.unit;
        note!("progress: {done}/{len} {unit}, {rate:.0} {unit}/s, ETA {eta:.0} s");
    }

    fn message(&self, msg: &str) {
        self.bar.set_message(msg.to_string());
    }

    fn note(&self, line: &str) {
        self.bar.suspend(|| note!("{line}"));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Installs the Ctrl-C handler for work that cannot stop part-way and resume: Ctrl-C ends the
/// process at once with one line (exit 130). Every file is written atomically, so what was
/// written is whole and nothing half-written is left; `kept` says what survives.
pub fn install_exit_on_ctrlc(what: &'static str, kept: &'static str) {
    let res = ctrlc::set_handler(move || {
        note!("\nerror: interrupted: {what} stopped ({kept})");
        std::process::exit(130);
    });
    if let Err(e) = res {
        note!("warning: cannot install the Ctrl-C handler ({e})");
    }
}

/// Installs the Ctrl-C handler for work that can stop cleanly: the first press sets `stop` (the work ends after its current unit and keeps what finished), the second exits at once.
/// `after` names the unit it stops after ("chunk", "field"), `kept` what survives, e.g. "finished
/// rows are on disk".
pub fn install_ctrlc(stop: &Arc<AtomicBool>, after: &'static str, kept: &'static str) {
    let flag = stop.clone();
    let res = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            note!("\ninterrupted again: exiting now ({kept})");
            std::process::exit(130);
        }
        note!("\nCtrl-C: stopping after the current {after} (press again to quit at once)");
    });
    if let Err(e) = res {
        note!("warning: cannot install the Ctrl-C handler ({e}); Ctrl-C will end the work at once ({kept})");
    }
}
