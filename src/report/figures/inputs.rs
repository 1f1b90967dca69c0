//! What the figures draw, as plain data: one flight ([`Flight`], with extra [`ContactMark`]s)
//! and one sweep over the (wp, wv) plane ([`Sweep`]).

use crate::output::trace::Trace;
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};

/// A contact to mark on the path map: time (s), position (m) and a short description. The
/// simulator's own collision (from the [`EpisodeSummary`]) is always marked; this list is for
/// other sources, e.g. the rapier co-simulation's contact record.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMark {
    pub t: f64,
    pub pos: [f64; 2],
    pub what: String,
}

/// rapier's contacts as figure marks, placed at the touching UAV's co-simulated position.
pub fn contact_marks(sc: &Scenario, v: &crate::physics::Validation) -> Vec<ContactMark> {
    let trace = v.cosim_trace.as_ref();
    v.contacts
        .iter()
        .map(|c| {
            let uav = match c.a {
                crate::physics::Body::Uav(i) => i,
                crate::physics::Body::Obstacle(_) => 0,
            };
            let pos = trace
                .filter(|t| t.steps() > 0)
                .map(|t| {
                    t.at(((c.t / sc.sim.dt).round() as usize).min(t.steps() - 1), uav)
                        .x
                })
                .unwrap_or([f64::NAN, f64::NAN]);
            ContactMark {
                t: c.t,
                pos,
                what: c.line(),
            }
        })
        .collect()
}

/// One flight, everything its figures show.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    pub scenario: &'a Scenario,
    pub trace: &'a Trace,
    pub summary: &'a EpisodeSummary,
    /// Extra contacts to mark (see [`ContactMark`]).
    pub contacts: &'a [ContactMark],
}

impl<'a> Flight<'a> {
    pub fn new(scenario: &'a Scenario, trace: &'a Trace, summary: &'a EpisodeSummary) -> Self {
        Self {
            scenario,
            trace,
            summary,
            contacts: &[],
        }
    }

    pub fn with_contacts(mut self, contacts: &'a [ContactMark]) -> Self {
        self.contacts = contacts;
        self
    }

    /// "paper_known, iapf-optimal"; weights that differ from the preset's are shown with at most
    /// four decimals, so a tuned candidate's title fits the figure.
    pub(super) fn title(&self) -> String {
        let sc = self.scenario;
        let w = sc.controller.weights;
        let short = |x: f64| {
            let s = format!("{x:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            s.to_string()
        };
        let label = match sc.preset {
            Some(p) if w == p.config().weights => p.name().to_string(),
            p => format!(
                "{} (wp = {}, wv = {}, wc = {})",
                p.map_or("custom", |p| p.name()),
                short(w.wp),
                short(w.wv),
                short(w.wc)
            ),
        };
        format!("{}, {label}", sc.name)
    }

    /// One line on how the run ended.
    pub(super) fn outcome_line(&self) -> String {
        let s = self.summary;
        match s.outcome {
            Outcome::Arrived => format!("arrived, mission time t_f = {:.2} s", s.t_end),
            Outcome::Collided => crate::report::text::collision_line(s)
                .map(|l| format!("collided: {l}"))
                .unwrap_or_else(|| "collided".into()),
            Outcome::Trapped => format!("trapped at t = {:.2} s", s.t_end),
            Outcome::Timeout => format!("timed out at t = {:.2} s", s.t_end),
            Outcome::NumericFault => "numeric fault".into(),
        }
    }

    /// Positions (m) of UAV `i` over the run.
    pub(super) fn path(&self, i: usize) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
        (0..self.trace.steps()).map(move |k| {
            let x = self.trace.at(k, i).x;
            (x[0], x[1])
        })
    }

    /// Every step at which UAV `i` entered ESCAPE (from the trace's mode column).
    pub(super) fn escape_entries(&self, i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut prev = crate::control::Mode::Free;
        for k in 0..self.trace.steps() {
            let m = self.trace.at(k, i).mode;
            if m == crate::control::Mode::Escape && prev != crate::control::Mode::Escape {
                out.push(k);
            }
            prev = m;
        }
        out
    }

    /// The simulator's collision (where it happened) followed by the extra contacts.
    pub(super) fn all_contacts(&self) -> Vec<ContactMark> {
        let mut out = Vec::new();
        if let (Some(c), true) = (self.summary.collision, self.trace.steps() > 0) {
            let last = self.trace.steps() - 1;
            let a = self.trace.at(last, c.uav).x;
            let (pos, what) = match c.kind {
                CollisionKind::UavObstacle => {
                    (a, format!("UAV{} - obstacle {}", c.uav + 1, c.other + 1))
                }
                CollisionKind::UavUav => {
                    let b = self.trace.at(last, c.other).x;
                    (
                        [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                        format!("UAV{} - UAV{}", c.uav + 1, c.other + 1),
                    )
                }
            };
            out.push(ContactMark { t: c.t, pos, what });
        }
        out.extend(self.contacts.iter().cloned());
        out
    }
}

/// A sweep over the (wp, wv) plane (wc fixed), as plain data so any tuner can draw it.
#[derive(Debug, Clone)]
pub struct Sweep<'a> {
    /// One entry per candidate: `(wp, wv, mean Reward or -inf, collided)`. `-inf` marks a
    /// candidate without a successful episode; `collided` says whether any of its episodes ended
    /// in a collision (drawn as a red cross), otherwise a failed candidate is a grey ring.
    pub points: &'a [(f64, f64, f64, bool)],
    /// Index of the chosen candidate; `None` picks the highest finite Reward.
    pub winner: Option<usize>,
    /// An extra reference point to mark, e.g. the HJB weights `(2, 4)`.
    pub reference: Option<(f64, f64, &'a str)>,
    pub title: &'a str,
}

impl Sweep<'_> {
    /// The chosen candidate: `winner` when it is a valid index, else the highest finite Reward.
    pub(super) fn winner_index(&self) -> Option<usize> {
        self.winner.filter(|&w| w < self.points.len()).or_else(|| {
            self.points
                .iter()
                .enumerate()
                .filter(|(_, p)| p.2.is_finite())
                .fold(None, |best: Option<(usize, f64)>, (i, p)| match best {
                    Some((_, r)) if r >= p.2 => best,
                    _ => Some((i, p.2)),
                })
                .map(|(i, _)| i)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winner_defaults_to_best_finite_reward() {
        let pts = [
            (1.0, 1.0, -3.0, false),
            (2.0, 2.0, f64::NEG_INFINITY, true),
            (3.0, 3.0, -2.0, false),
        ];
        let s = Sweep {
            points: &pts,
            winner: None,
            reference: None,
            title: "t",
        };
        assert_eq!(s.winner_index(), Some(2));
        let s = Sweep {
            winner: Some(0),
            ..s
        };
        assert_eq!(s.winner_index(), Some(0));
        let none = [(1.0, 1.0, f64::NEG_INFINITY, true)];
        assert_eq!(
            Sweep {
                points: &none,
                winner: None,
                reference: None,
                title: "t"
            }
            .winner_index(),
            None
        );
    }
}
