//! The paper's experiments as data (Li et al., Drones 2024, 8, 714): the known environment (the
//! five controller presets on the paper scenario, paper Tables 2-4, Figs. 7-9), the Fig. 9a flight
//! without the inter-UAV field, and the unknown environment (paper Sec. 4.2): an RSHO sweep with
//! the CPU tuner whose winner flies beside the HJB weights on a random field of the sweep
//! (Experiment 1) and on the Table 4 field (Experiment 2).
//!
//! Every flight runs in the fast simulator (f64, with its trace) and in the rapier2d
//! co-simulation ([`Flown`]). Each qualitative claim of the paper is judged from this run's
//! numbers: a [`Verdict`] and one sentence saying why. Nothing here writes a file; rendering the
//! report is [`crate::report::reproduce`]'s.

use crate::error::{Error, Result};
use crate::model::Weights;
use crate::physics::{validate_episode, ValidateOptions, Validation};
use crate::progress::Progress;
use crate::scenario::fields::Field;
use crate::scenario::{Preset, Scenario};
use crate::sim::trace::Trace;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use crate::study::fly_traced;
use crate::tune::cpu::CpuEvaluator;
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::settings::SweepSettings;
use crate::tune::sweep::{sweep, sweep_fields, SweepOptions, SweepReport};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// One flight of the study: the fast simulator's summary and trace (f64) and the rapier2d
/// co-simulation of the same scenario (default material, traces kept so that its contacts can be
/// placed on the path map).
#[derive(Debug, Clone)]
pub struct Flown {
    pub scenario: Scenario,
    pub summary: EpisodeSummary,
    pub trace: Trace,
    pub validation: Validation,
}

impl Flown {
    /// Flies `sc` ([`fly_traced`]) and validates it ([`validate_episode`]).
    pub fn fly(sc: Scenario) -> Result<Self> {
        let (summary, trace) = fly_traced(&sc)?;
        let opts = ValidateOptions {
            keep_traces: true,
            ..ValidateOptions::default()
        };
        let validation = validate_episode(&sc, &sc.obstacles, &opts)?;
        Ok(Self {
            scenario: sc,
            summary,
            trace,
            validation,
        })
    }

    /// Contacts rapier recorded (touching intervals).
    pub fn contacts(&self) -> usize {
        self.validation.contacts.len()
    }
}

/// How a qualitative claim of the paper fares in this run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Holds,
    Partly,
    DoesNotHold,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Partly => "partly holds",
            Verdict::DoesNotHold => "does not hold",
        }
    }
}

/// What the paper reports for one preset (docs/model.md section 6); `None` where it gives no number.
#[derive(Debug, Clone, Copy)]
pub struct PaperRow {
    pub figures: &'static str,
    pub outcome: &'static str,
    pub t_f: Option<f64>,
    pub max_spacing: Option<f64>,
    pub max_change: Option<f64>,
    /// The qualitative claim, as one short phrase.
    pub claim: &'static str,
}

/// The paper's known-environment results per preset.
pub fn paper_row(p: Preset) -> PaperRow {
    match p {
        Preset::Apf => PaperRow {
            figures: "7a, 8a",
            outcome: "fails: UAV1, UAV4 trapped at obstacle 1",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "conventional APF fails at obstacle 1",
        },
        Preset::ApfOptimal => PaperRow {
            figures: "7b",
            outcome: "fails: UAV3 hits obstacle 2",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "escape clears obstacle 1, then the slow conventional repulsion lets UAV3 hit obstacle 2",
        },
        Preset::IapfNonoptimal => PaperRow {
            figures: "7c, 8c, 9b",
            outcome: "arrives",
            t_f: Some(25.7),
            max_spacing: Some(12.0),
            max_change: Some(10.6),
            claim: "arrives, later than the optimal weights and with a badly deformed formation",
        },
        Preset::IapfOptimal => PaperRow {
            figures: "7d, 8d, 9c",
            outcome: "arrives",
            t_f: Some(17.48),
            max_spacing: Some(1.6),
            max_change: Some(1.18),
            claim: "arrives without collision, each velocity axis within vmax, faster (paper: 32 %) and tighter than non-optimal",
        },
        Preset::IapfOptimalNoInteruav => PaperRow {
            figures: "9a",
            outcome: "UAV2-UAV4 spacings reach zero (collisions)",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "without the inter-UAV field the UAVs collide",
        },
    }
}

/// Judges the paper's claim for preset `p` from this run's results `rows` (all five presets);
/// returns the verdict and one sentence saying why.
pub fn judge(p: Preset, rows: &[(Preset, EpisodeSummary)], vmax: f64) -> (Verdict, String) {
    let get = |q: Preset| rows.iter().find(|(r, _)| *r == q).map(|(_, s)| s);
    let Some(s) = get(p) else {
        return (Verdict::DoesNotHold, "not run".into());
    };
    let opt = get(Preset::IapfOptimal);
    let non = get(Preset::IapfNonoptimal);
    let hit_obstacle = |s: &EpisodeSummary| match s.collision {
        Some(c) if c.kind == CollisionKind::UavObstacle => Some((c.uav, c.other, c.t)),
        _ => None,
    };
    match p {
        Preset::Apf => match (s.outcome, hit_obstacle(s)) {
            (Outcome::Arrived, _) => (Verdict::DoesNotHold, format!("does not hold: the formation arrives at {:.2} s", s.t_end)),
            (Outcome::Collided, Some((u, 0, t))) => (
                Verdict::Holds,
                format!(
                    "holds: the mission fails at obstacle 1; where the paper's UAV1 and UAV4 stop in front of it, here UAV{} reaches the disc at {t:.2} s (with this obstacle radius the conventional trap lies inside the disc, docs/model.md 8.8)",
                    u + 1
                ),
            ),
            (Outcome::Trapped | Outcome::Timeout, _) if s.stuck.iter().any(|&i| i == 0 || i == 3) => {
                (Verdict::Holds, format!("holds: {} stay short of the target ({})", uav_list(&s.stuck), s.outcome.name()))
            }
            _ => (Verdict::Partly, format!("partly holds: the mission fails, but not at obstacle 1 ({})", s.outcome_label())),
        },
        Preset::ApfOptimal => match (s.outcome, hit_obstacle(s)) {
            (Outcome::Arrived, _) => (Verdict::DoesNotHold, format!("does not hold: the formation arrives at {:.2} s", s.t_end)),
            (Outcome::Collided, Some((2, 1, t))) => (Verdict::Holds, format!("holds: UAV3 hits obstacle 2 at {t:.2} s")),
            (Outcome::Collided, Some((u, 1, t))) => {
                (Verdict::Holds, format!("holds: the run ends at obstacle 2 (UAV{} at {t:.2} s; the paper names UAV3)", u + 1))
            }
            (Outcome::Collided, Some((u, o, t))) => (
                Verdict::Partly,
                format!(
                    "partly holds: conventional repulsion with escape still ends in a collision, but already at obstacle {} (UAV{} at {t:.2} s), before obstacle 2",
                    o + 1,
                    u + 1
                ),
            ),
            _ => (Verdict::Partly, format!("partly holds: the mission fails ({}), but not by hitting obstacle 2", s.outcome_label())),
        },
        Preset::IapfNonoptimal => {
            let (Some(o), true) = (opt, s.success()) else {
                return (Verdict::DoesNotHold, format!("does not hold: {}", s.outcome_label()));
            };
            let later = o.success() && s.t_end > o.t_end;
            let looser = s.max_spacing_change > o.max_spacing_change;
            let v = if later && looser { Verdict::Holds } else { Verdict::Partly };
            (
                v,
                format!(
                    "{}: arrives at {:.2} s (paper 25.7 s){}; max change {:.2} m vs {:.2} m with the optimal weights (paper 10.6 m vs 1.18 m)",
                    v.word(),
                    s.t_end,
                    if later { format!(", later than the optimal weights ({:.2} s)", o.t_end) } else { ", not later than the optimal weights".into() },
                    s.max_spacing_change,
                    o.max_spacing_change
                ),
            )
        }
        Preset::IapfOptimal => {
            if !s.success() {
                return (Verdict::DoesNotHold, format!("does not hold: {}", s.outcome_label()));
            }
            let in_limit = s.peak_axis_speed <= vmax + 1e-9;
            let Some(n) = non.filter(|n| n.success()) else {
                return (Verdict::Partly, "partly holds: arrives, but the non-optimal run did not, so there is no time comparison".into());
            };
            let gain = 100.0 * (n.t_end - s.t_end) / n.t_end;
            let better = gain > 0.0 && s.max_spacing_change < n.max_spacing_change;
            let v = if in_limit && better { Verdict::Holds } else { Verdict::Partly };
            (
                v,
                format!(
                    "{}: arrives without collision at {:.2} s with peak |v| per axis {:.2} m/s, {:.1} % faster than non-optimal (paper 32 %) and with the smaller max change ({:.2} m vs {:.2} m)",
                    v.word(),
                    s.t_end,
                    s.peak_axis_speed,
                    gain,
                    s.max_spacing_change,
                    n.max_spacing_change
                ),
            )
        }
        Preset::IapfOptimalNoInteruav => match s.collision {
            Some(c) if c.kind == CollisionKind::UavUav => {
                (Verdict::Holds, format!("holds: UAV{} and UAV{} touch at {:.2} s", c.uav + 1, c.other + 1, c.t))
            }
            _ if s.success() => (
                Verdict::DoesNotHold,
                format!(
                    "does not hold: the formation arrives at {:.2} s and the closest pair stays {:.2} m apart (collision at 2ρ), so the consensus term alone keeps the UAVs apart here",
                    s.t_end, s.min_spacing
                ),
            ),
            _ => (Verdict::Partly, format!("partly holds: the run fails ({}), but not by UAVs touching", s.outcome_label())),
        },
    }
}

fn uav_list(v: &[usize]) -> String {
    v.iter()
        .map(|i| format!("UAV{}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One preset of the known environment: its flight and the verdict on the paper's claim.
#[derive(Debug, Clone)]
pub struct PresetRun {
    pub preset: Preset,
    pub flight: Flown,
    pub verdict: Verdict,
    /// One sentence saying why (see [`judge`]).
    pub reason: String,
}

/// The known environment: the paper scenario and its five presets in [`Preset::ALL`] order.
#[derive(Debug, Clone)]
pub struct KnownEnvironment {
    pub scenario: Scenario,
    pub presets: Vec<PresetRun>,
}

/// Flies every preset on the paper scenario ([`Flown::fly`]) and judges each claim against the
/// other presets' results. One unit of progress per preset.
pub fn known_environment(pb: &dyn Progress) -> Result<KnownEnvironment> {
    known_environment_on(&Scenario::default_paper(), pb)
}

/// [`known_environment`] on `sc` (e.g. a calibrated paper scenario) instead of the built-in one.
pub fn known_environment_on(sc: &Scenario, pb: &dyn Progress) -> Result<KnownEnvironment> {
    let sc = sc.clone();
    pb.add_length(Preset::ALL.len() as u64);
    let mut flights = Vec::new();
    for p in Preset::ALL {
        pb.message(&format!("known environment: flying {}", p.name()));
        flights.push((p, Flown::fly(sc.clone().with_preset(p))?));
        pb.inc(1);
    }
    let rows: Vec<(Preset, EpisodeSummary)> = flights
        .iter()
        .map(|(p, f)| (*p, f.summary.clone()))
        .collect();
    let presets = flights
        .into_iter()
        .map(|(preset, flight)| {
            let (verdict, reason) = judge(preset, &rows, sc.phys.vmax);
            PresetRun {
                preset,
                flight,
                verdict,
                reason,
            }
        })
        .collect();
    Ok(KnownEnvironment {
        scenario: sc,
        presets,
    })
}

/// Fig. 9a: optimal IAPF without the inter-UAV field on the paper scenario. One unit of progress.
pub fn fig9a(pb: &dyn Progress) -> Result<Flown> {
    fig9a_on(&Scenario::default_paper(), pb)
}

/// [`fig9a`] on `sc` instead of the built-in paper scenario.
pub fn fig9a_on(sc: &Scenario, pb: &dyn Progress) -> Result<Flown> {
    pb.add_length(1);
    pb.message("Fig. 9a: no inter-UAV field");
    let f = Flown::fly(sc.clone().with_preset(Preset::IapfOptimalNoInteruav))?;
    pb.inc(1);
    Ok(f)
}

/// Sweep size of the unknown environment: `(candidates, fields)`, full or `quick`.
pub fn sweep_size(quick: bool) -> (u64, u64) {
    if quick {
        (48, 6)
    } else {
        (1024, 64)
    }
}

/// The random field of Experiment 1 (index into the sweep's fields).
pub const EXP1_FIELD: u64 = 0;

/// The RSHO sweep of the unknown environment: docs/model.md section 5 settings
/// ([`SweepSettings::paper`]) of [`sweep_size`]`(quick)`, seeded by `seed`, Reward coefficients
/// `c1`, `c2`, with the HJB weights (2, 4, 0.5) as candidate 0.
pub fn rsho_settings(seed: u64, quick: bool, c1: f64, c2: f64) -> SweepSettings {
    let (candidates, fields) = sweep_size(quick);
    let mut set = SweepSettings::paper(seed, candidates, fields);
    set.c1 = c1;
    set.c2 = c2;
    set.sampler.include = vec![Weights::OPTIMAL];
    set
}

/// A chosen weight at the edge of the sampled box (within 2 % of its width): the box, not the
/// search, may have limited it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxEdge {
    /// "wp" or "wv".
    pub weight: &'static str,
    pub value: f64,
    /// The sampled range `[lo, hi)`.
    pub range: [f64; 2],
    /// At the upper end (else the lower).
    pub upper: bool,
}

impl BoxEdge {
    /// The edge `value` of `weight` lies at within `range`, if any.
    pub fn of(weight: &'static str, value: f64, range: [f64; 2]) -> Option<Self> {
        let m = 0.02 * (range[1] - range[0]);
        let upper = if value < range[0] + m {
            false
        } else if value > range[1] - m {
            true
        } else {
            return None;
        };
        Some(Self {
            weight,
            value,
            range,
            upper,
        })
    }
}

/// The finished RSHO sweep and what the report needs of it.
#[derive(Debug, Clone)]
pub struct RshoSweep {
    /// The scenario swept (the paper scenario, or a calibrated one), the base of both experiments.
    pub scenario: Scenario,
    pub settings: SweepSettings,
    /// The tuner's report: every candidate's statistics (by id), episodes and UAV-steps flown.
    pub report: SweepReport,
    /// The sweep's random fields.
    pub fields: Vec<Field>,
    /// The winner (ranking: success rate, then mean Reward over the successful episodes, then id).
    pub best: CandidateStats,
    /// The HJB weights' rank (1 = best) and statistics.
    pub hjb: Option<(usize, CandidateStats)>,
    /// The winner's weights at the edge of the sampled box.
    pub edges: Vec<BoxEdge>,
}

/// Runs the RSHO sweep `set` on the paper scenario with the CPU tuner (all cores, deterministic for
/// any thread count) and ranks it. Its throughput goes to `pb` as a note (machine-dependent, so
/// it belongs to no result); one unit of progress.
pub fn rsho_sweep(set: &SweepSettings, pb: &dyn Progress) -> Result<RshoSweep> {
    rsho_sweep_on(&Scenario::default_paper(), set, pb, &Default::default())
}

/// [`rsho_sweep`] on `sc` instead of the built-in paper scenario; raising `stop` ends the sweep
/// after its current chunk with [`Error::Interrupted`].
pub fn rsho_sweep_on(
    sc: &Scenario,
    set: &SweepSettings,
    pb: &dyn Progress,
    stop: &Arc<AtomicBool>,
) -> Result<RshoSweep> {
    let sc = sc.clone();
    pb.add_length(1);
    pb.message(&format!(
        "unknown environment: RSHO sweep, {} candidates x {} fields",
        set.candidates, set.fields
    ));
    let mut ev = CpuEvaluator::new(None)?;
    let opts = SweepOptions {
        run: crate::tune::exec::Control {
            stop: stop.clone(),
            ..Default::default()
        },
        ..Default::default()
    };
    let r = sweep(&sc, set, &opts, &mut ev, &mut ())?;
    if !r.complete {
        return Err(Error::Interrupted("the RSHO sweep stopped early".into()));
    }
    pb.note(&format!(
        "reproduce: RSHO sweep {} episodes, {} UAV-steps in {:.2} s: {:.3e} UAV-steps/s ({})",
        r.episodes_run,
        r.uav_steps_run,
        r.wall_s,
        r.uav_steps_per_s(),
        r.backend
    ));
    pb.inc(1);
    let fields = sweep_fields(&sc, set)?;
    let order = ranking(&r.stats);
    let best = r.stats[order[0]].clone();
    let hjb = order
        .iter()
        .position(|&i| r.stats[i].id == 0)
        .map(|k| (k + 1, r.stats[order[k]].clone()));
    let edges = [
        BoxEdge::of("wp", best.weights.wp, set.sampler.wp),
        BoxEdge::of("wv", best.weights.wv, set.sampler.wv),
    ]
    .into_iter()
    .flatten()
    .collect();
    Ok(RshoSweep {
        scenario: sc,
        settings: set.clone(),
        report: r,
        fields,
        best,
        hjb,
        edges,
    })
}

/// The paper's numbers for one flight of an experiment (docs/model.md section 6); `None` where it
/// gives none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperExp {
    pub t_f: Option<f64>,
    pub max_spacing: Option<f64>,
    pub min_spacing: Option<f64>,
    pub max_change: Option<f64>,
}

const NO_PAPER: PaperExp = PaperExp {
    t_f: None,
    max_spacing: None,
    min_spacing: None,
    max_change: None,
};

/// One experiment: the chosen weights and the HJB weights on the same field, the paper's
/// numbers and claim, and the verdict.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub rsho: Flown,
    pub hjb: Flown,
    pub paper_rsho: PaperExp,
    pub paper_hjb: PaperExp,
    /// The paper's result, as one short phrase.
    pub claim: &'static str,
    pub verdict: Verdict,
    /// One sentence saying why ([`judge_exp1`], [`judge_exp2`]).
    pub reason: String,
}

/// The unknown environment: the sweep and both experiments.
#[derive(Debug, Clone)]
pub struct UnknownEnvironment {
    pub sweep: RshoSweep,
    pub exp1: Experiment,
    pub exp2: Experiment,
}

/// Runs the RSHO sweep `set` ([`rsho_sweep`]) and flies its winner beside the HJB weights in
/// both experiments ([`experiment_1`], [`experiment_2`]).
pub fn unknown_environment(set: &SweepSettings, pb: &dyn Progress) -> Result<UnknownEnvironment> {
    unknown_environment_on(&Scenario::default_paper(), set, pb, &Default::default())
}

/// [`unknown_environment`] on `sc` (its settings, its random-field block, its obstacles as the
/// Table 4 field of Experiment 2) instead of the built-in paper scenario.
pub fn unknown_environment_on(
    sc: &Scenario,
    set: &SweepSettings,
    pb: &dyn Progress,
    stop: &Arc<AtomicBool>,
) -> Result<UnknownEnvironment> {
    let sweep = rsho_sweep_on(sc, set, pb, stop)?;
    let exp1 = experiment_1(&sweep, pb)?;
    let exp2 = experiment_2(&sweep, pb)?;
    Ok(UnknownEnvironment { sweep, exp1, exp2 })
}

/// The paper scenario among the obstacles of field [`EXP1_FIELD`] of the sweep.
pub fn exp1_scenario(sweep: &RshoSweep) -> Scenario {
    let field = &sweep.fields[EXP1_FIELD as usize];
    let mut sc = sweep.scenario.clone();
    sc.name = format!("random field {EXP1_FIELD}");
    sc.description = format!(
        "field {EXP1_FIELD} of the sweep (seed {}): {} obstacles, r = {} m",
        sweep.settings.seed,
        field.centers.len(),
        field.radius
    );
    sc.obstacles = field.obstacle_specs();
    sc.random_field = None;
    sc
}

/// Flies the chosen weights, then the HJB weights, on `sc`; two units of progress.
fn fly_both(sweep: &RshoSweep, sc: &Scenario, what: &str, pb: &dyn Progress) -> Result<[Flown; 2]> {
    pb.add_length(2);
    let fly = |w: Weights, who: &str| {
        pb.message(&format!("unknown environment: {what}, {who}"));
        let f = Flown::fly(sc.clone().with_weights(w));
        pb.inc(1);
        f
    };
    Ok([
        fly(sweep.best.weights, "chosen weights")?,
        fly(Weights::OPTIMAL, "HJB weights")?,
    ])
}

/// Experiment 1 (paper Figs. 11-13): both weight sets on field [`EXP1_FIELD`] of the sweep
/// ([`exp1_scenario`]); the paper's own field is not published, so its spacing numbers are a
/// reference for the size, not the digit.
pub fn experiment_1(sweep: &RshoSweep, pb: &dyn Progress) -> Result<Experiment> {
    let sc = exp1_scenario(sweep);
    let [rsho, hjb] = fly_both(sweep, &sc, "Experiment 1", pb)?;
    let (verdict, reason) = judge_exp1(&rsho.summary, rsho.contacts(), sc.phys.vmax);
    Ok(Experiment {
        rsho,
        hjb,
        paper_rsho: PaperExp {
            t_f: None,
            max_spacing: Some(1.46),
            min_spacing: Some(0.76),
            max_change: Some(0.24),
        },
        paper_hjb: NO_PAPER,
        claim: "success without collision, speeds within 3 m/s, spacing between 0.76 m and 1.46 m, max change 0.24 m",
        verdict,
        reason,
    })
}

/// Experiment 2 (paper Figs. 14-15): both weight sets on the Table 4 field (the paper scenario).
pub fn experiment_2(sweep: &RshoSweep, pb: &dyn Progress) -> Result<Experiment> {
    let [rsho, hjb] = fly_both(sweep, &sweep.scenario, "Experiment 2", pb)?;
    let (verdict, reason) = judge_exp2(&rsho.summary, &hjb.summary);
    Ok(Experiment {
        rsho,
        hjb,
        paper_rsho: PaperExp {
            t_f: Some(17.32),
            ..NO_PAPER
        },
        paper_hjb: PaperExp {
            t_f: Some(17.48),
            ..NO_PAPER
        },
        claim: "the RSHO weights arrive in 17.32 s, 0.16 s before the HJB weights (17.48 s), with larger spacing variation",
        verdict,
        reason,
    })
}

/// Judges Experiment 1 (the chosen weights on a random field): success, no collision (fast
/// simulator and rapier, which recorded `contacts`), each velocity axis within `vmax` (m/s).
pub fn judge_exp1(s: &EpisodeSummary, contacts: usize, vmax: f64) -> (Verdict, String) {
    if !s.success() {
        return (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights do not arrive on this field ({})",
                s.outcome_label()
            ),
        );
    }
    let in_limit = s.peak_axis_speed <= vmax + 1e-9;
    let v = if contacts == 0 && in_limit {
        Verdict::Holds
    } else {
        Verdict::Partly
    };
    (
        v,
        format!(
            "{}: the chosen weights arrive at {:.2} s with {} rapier contact(s) and peak |v| per axis {:.2} m/s (limit {vmax}); the spacing numbers belong to another field (the paper's is not published): within [{:.2}, {:.2}] m, max change {:.2} m here (paper [0.76, 1.46] m, 0.24 m)",
            v.word(),
            s.t_end,
            contacts,
            s.peak_axis_speed,
            s.min_spacing,
            s.max_spacing,
            s.max_spacing_change
        ),
    )
}

/// Judges Experiment 2 (Table 4 field): the chosen weights arrive and are faster than HJB.
pub fn judge_exp2(rsho: &EpisodeSummary, hjb: &EpisodeSummary) -> (Verdict, String) {
    if !rsho.success() {
        return (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights do not arrive ({})",
                rsho.outcome_label()
            ),
        );
    }
    if !hjb.success() {
        return (
            Verdict::Partly,
            format!("partly holds: the chosen weights arrive at {:.2} s, but the HJB weights do not ({}), so there is no time comparison", rsho.t_end, hjb.outcome_label()),
        );
    }
    let gain = hjb.t_end - rsho.t_end;
    if gain > 0.0 {
        (
            Verdict::Holds,
            format!(
                "holds: the chosen weights arrive at {:.2} s, {:.2} s before the HJB weights ({:.2} s; paper 17.32 s vs 17.48 s, 0.16 s); max spacing change {:.2} m vs {:.2} m with HJB ({})",
                rsho.t_end,
                gain,
                hjb.t_end,
                rsho.max_spacing_change,
                hjb.max_spacing_change,
                if rsho.max_spacing_change > hjb.max_spacing_change {
                    "larger, as the paper reports"
                } else {
                    "not larger, unlike the paper"
                }
            ),
        )
    } else {
        (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights arrive at {:.2} s, not before the HJB weights ({:.2} s; paper 17.32 s vs 17.48 s)",
                rsho.t_end, hjb.t_end
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Collision;

    fn summary(outcome: Outcome, t: f64, change: f64) -> EpisodeSummary {
        EpisodeSummary {
            outcome,
            steps: (t / 0.01) as u32,
            t_end: t,
            mission_time: (outcome == Outcome::Arrived).then_some(t),
            collision: None,
            formation_error_integral: 1.0,
            min_clearance: 2.0,
            min_obstacle_distance: 2.5,
            min_spacing: 0.5,
            max_spacing: 1.5,
            max_spacing_change: change,
            control_effort: 1.0,
            path_length: vec![28.0; 4],
            peak_speed: 3.0,
            peak_axis_speed: 3.0,
            peak_control: 1.0,
            saturated_time: 0.0,
            mode_time: vec![[0.0; 3]; 4],
            arrival_time: vec![None; 4],
            escape_entry: vec![None; 4],
            escape_last_entry: vec![None; 4],
            escape_entries: vec![0; 4],
            stuck: vec![],
            numeric_fault: None,
        }
    }

    fn collided(t: f64, kind: CollisionKind, uav: usize, other: usize) -> EpisodeSummary {
        let mut s = summary(Outcome::Collided, t, 0.1);
        s.collision = Some(Collision {
            t,
            kind,
            uav,
            other,
        });
        s
    }

    #[test]
    fn verdicts_follow_the_results_not_the_preset() {
        let good = vec![
            (Preset::Apf, collided(2.0, CollisionKind::UavObstacle, 0, 0)),
            (
                Preset::ApfOptimal,
                collided(9.0, CollisionKind::UavObstacle, 2, 1),
            ),
            (Preset::IapfNonoptimal, summary(Outcome::Arrived, 25.0, 3.0)),
            (Preset::IapfOptimal, summary(Outcome::Arrived, 20.0, 0.5)),
            (
                Preset::IapfOptimalNoInteruav,
                collided(5.0, CollisionKind::UavUav, 1, 2),
            ),
        ];
        for p in Preset::ALL {
            assert_eq!(
                judge(p, &good, 3.0).0,
                Verdict::Holds,
                "{p}: {}",
                judge(p, &good, 3.0).1
            );
        }
        // Swap the roles: optimal slower and looser than non-optimal, conventional APF arrives,
        // no-inter-UAV run arrives.
        let bad = vec![
            (Preset::Apf, summary(Outcome::Arrived, 22.0, 0.2)),
            (
                Preset::ApfOptimal,
                collided(2.6, CollisionKind::UavObstacle, 0, 0),
            ),
            (Preset::IapfNonoptimal, summary(Outcome::Arrived, 20.0, 0.5)),
            (Preset::IapfOptimal, summary(Outcome::Arrived, 25.0, 3.0)),
            (
                Preset::IapfOptimalNoInteruav,
                summary(Outcome::Arrived, 23.0, 0.6),
            ),
        ];
        assert_eq!(judge(Preset::Apf, &bad, 3.0).0, Verdict::DoesNotHold);
        assert_eq!(judge(Preset::ApfOptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(judge(Preset::IapfNonoptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(judge(Preset::IapfOptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(
            judge(Preset::IapfOptimalNoInteruav, &bad, 3.0).0,
            Verdict::DoesNotHold
        );
        // A speed above vmax breaks the optimal claim.
        let mut fast = good.clone();
        fast[3].1.peak_axis_speed = 3.5;
        assert_eq!(judge(Preset::IapfOptimal, &fast, 3.0).0, Verdict::Partly);
    }

    #[test]
    fn experiment_verdicts_follow_the_results() {
        let fast = summary(Outcome::Arrived, 17.3, 0.6);
        let slow = summary(Outcome::Arrived, 17.5, 0.5);
        assert_eq!(judge_exp2(&fast, &slow).0, Verdict::Holds);
        assert!(judge_exp2(&fast, &slow)
            .1
            .contains("larger, as the paper reports"));
        assert_eq!(judge_exp2(&slow, &fast).0, Verdict::DoesNotHold);
        let failed = collided(3.0, CollisionKind::UavObstacle, 1, 0);
        assert_eq!(judge_exp2(&failed, &slow).0, Verdict::DoesNotHold);
        assert_eq!(judge_exp2(&fast, &failed).0, Verdict::Partly);

        assert_eq!(judge_exp1(&fast, 0, 3.0).0, Verdict::Holds);
        // A rapier contact or a speed above vmax breaks the claim.
        assert_eq!(judge_exp1(&fast, 1, 3.0).0, Verdict::Partly);
        let mut too_fast = fast.clone();
        too_fast.peak_axis_speed = 3.2;
        assert_eq!(judge_exp1(&too_fast, 0, 3.0).0, Verdict::Partly);
        assert_eq!(judge_exp1(&failed, 0, 3.0).0, Verdict::DoesNotHold);
    }

    #[test]
    fn box_edge_is_within_two_percent_of_either_end() {
        let r = [0.5, 5.0];
        let lower = BoxEdge::of("wp", 0.55, r).expect("lower edge");
        assert!(!lower.upper);
        assert!(BoxEdge::of("wp", 4.95, r).expect("upper edge").upper);
        assert_eq!(BoxEdge::of("wp", 2.0, r), None);
        assert_eq!(
            BoxEdge::of("wp", 0.5 + 0.1, r),
            None,
            "0.1 is more than 2 % of 4.5"
        );
    }
}
