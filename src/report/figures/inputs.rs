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

/// The fast simulator's name on the figures.
pub const FAST_SIMULATOR: &str = "fast simulator";
/// The co-simulation's name on the figures.
pub const COSIMULATION: &str = "rapier2d co-simulation";

/// One flight, everything its figures show.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    pub scenario: &'a Scenario,
    pub trace: &'a Trace,
    pub summary: &'a EpisodeSummary,
    /// Extra contacts to mark (see [`ContactMark`]).
    pub contacts: &'a [ContactMark],
    /// Who recorded `contacts` (named in the legend and the subtitle), `None` when no record was
    /// attached.
    pub contact_source: Option<&'a str>,
    /// Which simulator flew `trace` (named in the subtitle): [`FAST_SIMULATOR`] by default.
    pub simulator: &'a str,
}

impl<'a> Flight<'a> {
    pub fn new(scenario: &'a Scenario, trace: &'a Trace, summary: &'a EpisodeSummary) -> Self {
        Self {
            scenario,
            trace,
            summary,
            contacts: &[],
            contact_source: None,
            simulator: FAST_SIMULATOR,
        }
    }

    /// Attaches rapier2d's contact record (see [`contact_marks`]).
    pub fn with_contacts(self, contacts: &'a [ContactMark]) -> Self {
        self.with_contacts_from(contacts, "rapier2d")
    }

    /// Attaches a contact record and names its source.
    pub fn with_contacts_from(mut self, contacts: &'a [ContactMark], source: &'a str) -> Self {
        self.contacts = contacts;
        self.contact_source = Some(source);
        self
    }

    /// Names the simulator that flew the trace (e.g. [`COSIMULATION`]).
    pub fn with_simulator(mut self, simulator: &'a str) -> Self {
        self.simulator = simulator;
        self
    }

    /// The subtitle: simulator, how the run ended and, with a contact record, its count.
    pub(super) fn subtitle(&self) -> String {
        let mut s = format!("{}: {}", self.simulator, self.outcome_line());
        if let Some(src) = self.contact_source {
            let n = self.contacts.len();
            s += &format!("; {src}: {n} contact{}", if n == 1 { "" } else { "s" });
        }
        s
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
        self.escape_intervals(i)
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    /// ESCAPE intervals of UAV `i`: (entry step, first step back in FREE or the last step).
    pub(super) fn escape_intervals(&self, i: usize) -> Vec<(usize, usize)> {
        let steps = self.trace.steps();
        let mut out = Vec::new();
        let mut open = None;
        for k in 0..steps {
            let esc = self.trace.at(k, i).mode == crate::control::Mode::Escape;
            match (esc, open) {
                (true, None) => open = Some(k),
                (false, Some(k0)) => {
                    out.push((k0, k));
                    open = None;
                }
                _ => {}
            }
        }
        if let Some(k0) = open {
            out.push((k0, steps - 1));
        }
        out
    }

    /// Where UAV `i` ended (its last sample), if the trace has any.
    pub(super) fn end(&self, i: usize) -> Option<[f64; 2]> {
        self.trace
            .steps()
            .checked_sub(1)
            .map(|k| self.trace.at(k, i).x)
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

/// One candidate of a sweep, as the scatter draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    pub wp: f64,
    pub wv: f64,
    /// Share of the fields on which the candidate arrived, in [0, 1].
    pub success_rate: f64,
    /// Mean Reward over the successful episodes (NaN or -inf without one).
    pub reward_success: f64,
    /// Paper-strict mean Reward over every episode (-inf when any failed).
    pub reward_strict: f64,
    /// Whether any episode ended in a collision.
    pub collided: bool,
}

/// What colours the sweep scatter's candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScatterColour {
    /// Mean Reward over the successful episodes (what the ranking uses after the success rate);
    /// every candidate with at least one success gets a colour.
    #[default]
    SuccessReward,
    /// The success rate.
    SuccessRate,
    /// The paper-strict mean Reward: only candidates that succeeded everywhere get a colour.
    StrictReward,
}

impl ScatterColour {
    /// The coloured value of `p`, `None` when it has none in this mode.
    pub(super) fn value(self, p: &SweepPoint) -> Option<f64> {
        let v = match self {
            ScatterColour::SuccessReward if p.success_rate > 0.0 => p.reward_success,
            ScatterColour::SuccessReward => f64::NAN,
            ScatterColour::SuccessRate => p.success_rate,
            ScatterColour::StrictReward => p.reward_strict,
        };
        v.is_finite().then_some(v)
    }

    /// The colour bar's title.
    pub(super) fn label(self) -> &'static str {
        match self {
            ScatterColour::SuccessReward => "mean Reward, successes",
            ScatterColour::SuccessRate => "success rate",
            ScatterColour::StrictReward => "strict mean Reward",
        }
    }
}

/// A sweep over the (wp, wv) plane (wc fixed), as plain data so any tuner can draw it.
#[derive(Debug, Clone)]
pub struct Sweep<'a> {
    pub points: &'a [SweepPoint],
    /// Index of the chosen candidate; `None` picks the highest success rate, then the highest
    /// success-only Reward, then the lowest index.
    pub winner: Option<usize>,
    /// An extra reference point to mark, e.g. the HJB weights `(2, 4)`.
    pub reference: Option<(f64, f64, &'a str)>,
    pub title: &'a str,
    pub colour: ScatterColour,
}

impl Sweep<'_> {
    /// The chosen candidate: `winner` when it is a valid index, else the best by success rate,
    /// then success-only Reward, then index.
    pub(super) fn winner_index(&self) -> Option<usize> {
        let key = |p: &SweepPoint| {
            let r = if p.reward_success.is_nan() {
                f64::NEG_INFINITY
            } else {
                p.reward_success
            };
            (p.success_rate, r)
        };
        self.winner.filter(|&w| w < self.points.len()).or_else(|| {
            let mut best: Option<usize> = None;
            for (i, p) in self.points.iter().enumerate() {
                if p.success_rate.is_nan() || p.success_rate <= 0.0 {
                    continue;
                }
                match best {
                    Some(b)
                        if {
                            let (kb, kp) = (key(&self.points[b]), key(p));
                            kb.0 > kp.0 || (kb.0 == kp.0 && kb.1 >= kp.1)
                        } => {}
                    _ => best = Some(i),
                }
            }
            best
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(rate: f64, r: f64) -> SweepPoint {
        SweepPoint {
            wp: 1.0,
            wv: 1.0,
            success_rate: rate,
            reward_success: r,
            reward_strict: if rate == 1.0 { r } else { f64::NEG_INFINITY },
            collided: rate < 1.0,
        }
    }

    #[test]
    fn winner_defaults_to_success_rate_then_reward() {
        let pts = [
            pt(0.5, -1.0),
            pt(0.0, f64::NAN),
            pt(1.0, -3.0),
            pt(1.0, -2.0),
        ];
        let s = Sweep {
            points: &pts,
            winner: None,
            reference: None,
            title: "t",
            colour: ScatterColour::default(),
        };
        assert_eq!(s.winner_index(), Some(3));
        let s = Sweep {
            winner: Some(0),
            ..s
        };
        assert_eq!(s.winner_index(), Some(0));
        let none = [pt(0.0, f64::NAN)];
        assert_eq!(
            Sweep {
                points: &none,
                winner: None,
                ..s
            }
            .winner_index(),
            None
        );
    }

    #[test]
    fn every_candidate_with_a_success_has_a_success_reward_colour() {
        let partial = pt(0.5, -1.0);
        assert_eq!(ScatterColour::SuccessReward.value(&partial), Some(-1.0));
        assert_eq!(ScatterColour::StrictReward.value(&partial), None);
        assert_eq!(ScatterColour::SuccessRate.value(&partial), Some(0.5));
        assert_eq!(ScatterColour::SuccessReward.value(&pt(0.0, f64::NAN)), None);
    }
}
