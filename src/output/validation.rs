//! Output of `validate`: `validation.json` in its two forms (one episode, [`ValidationDoc`]; many
//! random fields, [`FieldsValidationDoc`]) and the CSV files `contacts.csv` and `fields.csv`.
//! Bodies are written as labels (`UAV2`, `obstacle 1`); UAV and obstacle numbers are 1-based as
//! in the paper.

use crate::output::{finite_or_null, sig, WeightsDoc};
use crate::physics::contacts::{Body, Contact, NearMiss};
use crate::physics::crosscheck::{
    Agreement, Disagreement, DivergenceCause, FieldValidation, Validation,
};
use crate::physics::world::PhysicsSettings;
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use serde::Serialize;
use std::io::Write;

/// Format version of `validation.json` (both forms; the many-fields form is the one with
/// `fields`).
///
/// 2: unit suffixes `t_s`, `t_end_s`, `max_force_n`, `max_impulse_ns`, `center_m`, `radius_m`,
/// `wall_s` (was `seconds`); numbers rounded to [`crate::output::SIGNIFICANT_DIGITS`]; the
/// many-fields form gained the outcome rates of both simulators and `rapier_outcome`.
pub const VALIDATION_VERSION: u32 = 2;

/// `validation.json` of one episode. Stable keys: `contacts`, `max_position_diff_before_contact_m`,
/// `verdicts_agree`; more may be added.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ValidationDoc {
    /// States compared before the first contact.
    pub compared_steps: usize,
    pub contacts: Vec<ContactDoc>,
    pub controller: String,
    pub disagreement: Option<DisagreementDoc>,
    pub fast: FastDoc,
    /// Largest position difference between the two simulators before the first contact (m).
    pub max_position_diff_before_contact_m: f64,
    pub near_misses: Vec<NearMissDoc>,
    pub physics: PhysicsDoc,
    pub rapier: RapierDoc,
    pub scenario: String,
    pub verdicts_agree: bool,
    /// [`VALIDATION_VERSION`].
    pub version: u32,
    /// The scenario loader's warnings.
    pub warnings: Vec<String>,
    pub weights: WeightsDoc,
}

/// One touching interval of a body pair (force in N, impulse in N s, times in s).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ContactDoc {
    pub a: String,
    pub a_number: usize,
    pub b: String,
    pub b_number: usize,
    pub duration_s: f64,
    /// "uav-obstacle" | "uav-uav".
    pub kind: &'static str,
    pub max_force_n: f64,
    pub max_impulse_ns: f64,
    pub max_penetration_m: f64,
    pub t_end_s: f64,
    pub t_s: f64,
}

impl From<&Contact> for ContactDoc {
    fn from(c: &Contact) -> Self {
        Self {
            a: c.a.label(),
            a_number: c.a.number(),
            b: c.b.label(),
            b_number: c.b.number(),
            duration_s: sig(c.duration()),
            kind: c.kind.name(),
            max_force_n: sig(c.max_force),
            max_impulse_ns: sig(c.max_impulse),
            max_penetration_m: sig(c.max_penetration),
            t_end_s: sig(c.t_end),
            t_s: sig(c.t),
        }
    }
}

/// A pair that entered rapier's speculative margin without touching.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct NearMissDoc {
    pub a: String,
    pub b: String,
    pub kind: &'static str,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub min_gap_m: f64,
    pub t_s: f64,
}

impl From<&NearMiss> for NearMissDoc {
    fn from(m: &NearMiss) -> Self {
        Self {
            a: m.a.label(),
            b: m.b.label(),
            kind: m.kind.name(),
            min_gap_m: sig(m.min_gap),
            t_s: sig(m.t),
        }
    }
}

/// Why the verdicts differ.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DisagreementDoc {
    pub explanation: String,
    /// "grazing" | "marginal" | "diverged" | "unexplained".
    pub kind: &'static str,
}

impl DisagreementDoc {
    fn of(d: &Option<Disagreement>) -> Option<Self> {
        d.as_ref().map(|d| Self {
            explanation: d.explain(),
            kind: d.kind(),
        })
    }
}

/// The fast simulator's collision (its distance judge).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CollisionDoc {
    pub a: String,
    pub b: String,
    pub kind: &'static str,
    pub t_s: f64,
}

impl CollisionDoc {
    fn of(s: &EpisodeSummary) -> Option<Self> {
        s.collision.as_ref().map(|c| {
            let (kind, other) = match c.kind {
                CollisionKind::UavObstacle => ("uav-obstacle", Body::Obstacle(c.other)),
                CollisionKind::UavUav => ("uav-uav", Body::Uav(c.other)),
            };
            Self {
                a: Body::Uav(c.uav).label(),
                b: other.label(),
                kind,
                t_s: sig(c.t),
            }
        })
    }
}

/// The fast simulator's side of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct FastDoc {
    pub collided: bool,
    pub collision: Option<CollisionDoc>,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub min_clearance_m: f64,
    pub min_spacing_m: f64,
    pub outcome: &'static str,
    pub t_end_s: f64,
}

/// The co-simulation's side of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct RapierDoc {
    pub collided: bool,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub min_clearance_m: f64,
    pub min_spacing_m: f64,
    pub outcome: &'static str,
    pub t_end_s: f64,
}

/// The physics engine and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PhysicsDoc {
    pub ccd: bool,
    pub dt_s: f64,
    pub engine: &'static str,
    pub friction: f64,
    pub restitution: f64,
    pub solver_iterations: usize,
}

impl PhysicsDoc {
    fn new(set: &PhysicsSettings, sc: &Scenario) -> Self {
        Self {
            ccd: set.ccd,
            dt_s: sc.sim.dt,
            engine: "rapier2d 0.36 (f32)",
            friction: set.friction,
            restitution: set.restitution,
            solver_iterations: set.solver_iterations,
        }
    }
}

impl ValidationDoc {
    /// The document of validation `v` of `sc` under the physics settings `set`.
    pub fn new(sc: &Scenario, v: &Validation, set: &PhysicsSettings) -> Self {
        Self {
            compared_steps: v.compared_steps,
            contacts: v.contacts.iter().map(ContactDoc::from).collect(),
            controller: sc.controller_label(),
            disagreement: DisagreementDoc::of(&v.disagreement),
            fast: FastDoc {
                collided: v.fast_collided,
                collision: CollisionDoc::of(&v.fast),
                min_clearance_m: sig(v.fast.min_clearance),
                min_spacing_m: sig(v.fast.min_spacing),
                outcome: v.fast.outcome.name(),
                t_end_s: sig(v.fast.t_end),
            },
            max_position_diff_before_contact_m: sig(v.max_position_diff_before_contact),
            near_misses: v.near_misses.iter().map(NearMissDoc::from).collect(),
            physics: PhysicsDoc::new(set, sc),
            rapier: RapierDoc {
                collided: v.rapier_collided,
                min_clearance_m: sig(v.cosim.min_clearance),
                min_spacing_m: sig(v.cosim.min_spacing),
                outcome: v.cosim.outcome.name(),
                t_end_s: sig(v.cosim.t_end),
            },
            scenario: sc.name.clone(),
            verdicts_agree: v.verdicts_agree(),
            version: VALIDATION_VERSION,
            warnings: sc.warnings.clone(),
            weights: sc.controller.weights.into(),
        }
    }
}

/// Inputs of a many-fields run, for its document and its text.
#[derive(Debug, Clone, Copy)]
pub struct FieldsRun<'a> {
    pub sc: &'a Scenario,
    pub seed: u64,
    /// Fields asked for (more than validated when the run was interrupted).
    pub requested: u64,
    pub physics: &'a PhysicsSettings,
    /// Wall time (s).
    pub seconds: f64,
    pub threads: usize,
}

/// `validation.json` of a many-fields run. Stable keys: `table`, `agreeing`, `episodes`,
/// `disagreements`, `max_position_diff_before_contact_m`, `fields`.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct FieldsValidationDoc {
    /// Episodes whose verdicts agree.
    pub agreeing: u64,
    pub controller: String,
    pub disagreements: DisagreementCounts,
    /// Episodes whose verdicts agree although their trajectories parted before any contact.
    pub diverged_but_agreeing: u64,
    pub episodes: u64,
    /// How the fast simulator's flights ended, as rates.
    pub fast_outcomes: OutcomeRates,
    pub fields: Vec<FieldDoc>,
    /// Largest over all fields (m).
    pub max_position_diff_before_contact_m: f64,
    /// Largest over all fields and whole flights (m).
    pub max_position_diff_m: f64,
    /// Episodes whose two flights ended the same way (the headline: `agreeing` counts the
    /// collision verdicts only).
    pub outcomes_agreeing: u64,
    /// Episodes whose flights parted by more than 1 mm, by what differed first.
    pub parted: PartedCounts,
    pub physics: PhysicsDoc,
    /// How the co-simulated flights ended, as rates.
    pub rapier_outcomes: OutcomeRates,
    pub requested: u64,
    pub scenario: String,
    pub seed: u64,
    pub table: AgreementTable,
    pub threads: usize,
    /// [`VALIDATION_VERSION`].
    pub version: u32,
    /// Wall time (s).
    pub wall_s: f64,
}

/// The share of episodes (0..1) that ended each way; 0 without episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct OutcomeRates {
    pub arrived: f64,
    pub collided: f64,
    pub numeric_fault: f64,
    pub timeout: f64,
    pub trapped: f64,
}

impl OutcomeRates {
    /// The rates of `outcomes`.
    pub fn of(outcomes: impl Iterator<Item = Outcome>) -> Self {
        let mut n = [0u64; 5];
        let mut total = 0u64;
        for o in outcomes {
            let i = match o {
                Outcome::Arrived => 0,
                Outcome::Collided => 1,
                Outcome::NumericFault => 2,
                Outcome::Timeout => 3,
                Outcome::Trapped => 4,
            };
            n[i] += 1;
            total += 1;
        }
        let r = |k: u64| {
            if total == 0 {
                0.0
            } else {
                sig(k as f64 / total as f64)
            }
        };
        Self {
            arrived: r(n[0]),
            collided: r(n[1]),
            numeric_fault: r(n[2]),
            timeout: r(n[3]),
            trapped: r(n[4]),
        }
    }
}

/// Fast verdict x rapier verdict counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct AgreementTable {
    pub fast_clear_rapier_contact: u64,
    pub fast_clear_rapier_none: u64,
    pub fast_collided_rapier_contact: u64,
    pub fast_collided_rapier_none: u64,
}

/// Disagreements by kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DisagreementCounts {
    pub diverged: u64,
    pub grazing: u64,
    pub marginal: u64,
    pub unexplained: u64,
}

/// An obstacle of a random field (centre and radius in m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ObstacleDoc {
    pub center_m: [f64; 2],
    pub radius_m: f64,
}

/// One field's validation.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct FieldDoc {
    /// Number of contacts in the co-simulation.
    pub contacts: usize,
    pub disagreement: Option<DisagreementDoc>,
    pub fast_collided: bool,
    pub fast_outcome: &'static str,
    /// Field index (0-based, the generator's `k`).
    pub field: u64,
    pub first_contact: Option<ContactDoc>,
    pub max_position_diff_before_contact_m: f64,
    /// Largest position difference over the whole of both flights (m), contacts included.
    pub max_position_diff_m: f64,
    pub obstacles: Vec<ObstacleDoc>,
    /// Where the flights first parted by more than 1 mm (null if never): the time and what
    /// differed first (`mode_switch`, `contact` or `rounding`).
    pub parted: Option<PartedDoc>,
    pub rapier_collided: bool,
    pub rapier_outcome: &'static str,
    pub verdicts_agree: bool,
}

/// Where two flights first parted.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PartedDoc {
    /// `mode_switch` | `contact` | `rounding`.
    pub cause: &'static str,
    /// When the first difference of the cause was (s): the step whose modes differ, the
    /// contact; null for rounding.
    pub cause_t_s: Option<f64>,
    pub t_s: f64,
    /// The UAV whose mode differed (1-based); null otherwise.
    pub uav: Option<usize>,
}

impl From<&FieldValidation> for FieldDoc {
    fn from(r: &FieldValidation) -> Self {
        Self {
            contacts: r.contacts,
            disagreement: DisagreementDoc::of(&r.disagreement),
            fast_collided: r.fast_collided,
            fast_outcome: r.fast_outcome.name(),
            field: r.index,
            first_contact: r.first_contact.as_ref().map(ContactDoc::from),
            max_position_diff_before_contact_m: sig(r.max_position_diff_before_contact),
            max_position_diff_m: sig(r.max_position_diff),
            parted: r.divergence.map(|d| PartedDoc {
                cause: d.cause.name(),
                cause_t_s: match d.cause {
                    DivergenceCause::ModeSwitch { t, .. } | DivergenceCause::Contact { t } => {
                        Some(sig(t))
                    }
                    DivergenceCause::Rounding => None,
                },
                t_s: sig(d.t),
                uav: match d.cause {
                    DivergenceCause::ModeSwitch { uav, .. } => Some(uav + 1),
                    _ => None,
                },
            }),
            obstacles: r
                .obstacles
                .iter()
                .map(|o| ObstacleDoc {
                    center_m: o.center.map(sig),
                    radius_m: sig(o.radius),
                })
                .collect(),
            rapier_collided: r.rapier_collided,
            rapier_outcome: r.rapier_outcome.name(),
            verdicts_agree: r.fast_collided == r.rapier_collided,
        }
    }
}

impl FieldsValidationDoc {
    /// The document of the validated fields `rows` of `run`.
    pub fn new(run: &FieldsRun<'_>, rows: &[FieldValidation]) -> Self {
        let a = Agreement::of(rows);
        Self {
            agreeing: a.agreeing(),
            controller: run.sc.controller_label(),
            disagreements: DisagreementCounts {
                diverged: a.diverged,
                grazing: a.grazing,
                marginal: a.marginal,
                unexplained: a.unexplained,
            },
            diverged_but_agreeing: a.diverged_agreeing,
            episodes: a.episodes(),
            fast_outcomes: OutcomeRates::of(rows.iter().map(|r| r.fast_outcome)),
            fields: rows.iter().map(FieldDoc::from).collect(),
            max_position_diff_before_contact_m: sig(a.max_diff),
            max_position_diff_m: sig(a.max_diff_whole),
            outcomes_agreeing: a.outcomes_agreeing,
            parted: PartedCounts {
                contact: a.parted[1],
                mode_switch: a.parted[0],
                rounding: a.parted[2],
            },
            physics: PhysicsDoc::new(run.physics, run.sc),
            rapier_outcomes: OutcomeRates::of(rows.iter().map(|r| r.rapier_outcome)),
            requested: run.requested,
            scenario: run.sc.name.clone(),
            seed: run.seed,
            table: AgreementTable {
                fast_clear_rapier_contact: a.table[0][1],
                fast_clear_rapier_none: a.table[0][0],
                fast_collided_rapier_contact: a.table[1][1],
                fast_collided_rapier_none: a.table[1][0],
            },
            threads: run.threads,
            version: VALIDATION_VERSION,
            wall_s: sig(run.seconds),
        }
    }
}

/// Episodes whose flights parted, by what differed first.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PartedCounts {
    pub contact: u64,
    pub mode_switch: u64,
    pub rounding: u64,
}

/// `contacts.csv`: one row per contact.
pub fn write_contacts_csv<W: Write>(contacts: &[Contact], mut w: W) -> std::io::Result<()> {
    writeln!(
        w,
        "t,t_end,duration_s,kind,a,b,max_force_n,max_impulse_ns,max_penetration_m"
    )?;
    for c in contacts {
        writeln!(
            w,
            "{:.4},{:.4},{:.4},{},{},{},{:.3},{:.5},{:.6}",
            c.t,
            c.t_end,
            c.duration(),
            c.kind.name(),
            c.a.label(),
            c.b.label(),
            c.max_force,
            c.max_impulse,
            c.max_penetration
        )?;
    }
    Ok(())
}

/// Header line of `fields.csv` (no newline).
pub const FIELDS_CSV_HEADER: &str = "field,fast_outcome,rapier_outcome,fast_collided,rapier_collided,agree,contacts,first_contact_t,first_contact_kind,first_contact_a,first_contact_b,max_position_diff_before_contact_m,disagreement,outcomes_agree,max_position_diff_m,parted_t,parted_cause";

/// `fields.csv`: one row per field.
pub fn write_fields_csv<W: Write>(rows: &[FieldValidation], mut w: W) -> std::io::Result<()> {
    writeln!(w, "{FIELDS_CSV_HEADER}")?;
    for r in rows {
        write_field_row(&mut w, r)?;
    }
    Ok(())
}

/// One `fields.csv` row with its newline, so a run can append rows as fields finish.
pub fn write_field_row<W: Write>(mut w: W, r: &FieldValidation) -> std::io::Result<()> {
    let (t, k, a, b) = match &r.first_contact {
        Some(c) => (
            format!("{:.4}", c.t),
            c.kind.name().to_string(),
            c.a.label(),
            c.b.label(),
        ),
        None => Default::default(),
    };
    writeln!(
        w,
        "{},{},{},{},{},{},{},{t},{k},{a},{b},{:.3e},{},{},{:.3e},{},{}",
        r.index,
        r.fast_outcome.name(),
        r.rapier_outcome.name(),
        r.fast_collided,
        r.rapier_collided,
        r.fast_collided == r.rapier_collided,
        r.contacts,
        r.max_position_diff_before_contact,
        r.disagreement.as_ref().map(|d| d.kind()).unwrap_or(""),
        r.outcomes_agree(),
        r.max_position_diff,
        r.divergence
            .map(|d| format!("{:.4}", d.t))
            .unwrap_or_default(),
        r.divergence.map(|d| d.cause.name()).unwrap_or("")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::keys_sorted;
    use crate::physics::{validate_episode, ValidateOptions};
    use crate::scenario::Preset;

    #[test]
    fn episode_document_keys_are_sorted() {
        // apf-optimal hits obstacle 1 on the paper scenario: a contact and a fast collision.
        let sc = Scenario::default_paper().with_preset(Preset::ApfOptimal);
        let set = PhysicsSettings::default();
        let opts = ValidateOptions {
            physics: set,
            keep_traces: false,
            noise_key: 0,
        };
        let v = validate_episode(&sc, &sc.obstacles, &opts).unwrap();
        let doc = ValidationDoc::new(&sc, &v, &set);
        assert!(!doc.contacts.is_empty() && doc.fast.collision.is_some());
        assert!(keys_sorted(&doc));
        assert_eq!(
            serde_json::to_value(&doc).unwrap()["version"],
            VALIDATION_VERSION
        );
    }

    #[test]
    fn fields_document_keys_are_sorted() {
        // One field with a contact and a disagreement, so every nested object is present.
        let contact = Contact {
            t: 2.5,
            t_end: 2.6,
            kind: crate::physics::ContactKind::UavObstacle,
            a: Body::Uav(0),
            b: Body::Obstacle(2),
            max_force: 10.0,
            max_impulse: 0.1,
            max_penetration: 1e-4,
        };
        let row = FieldValidation {
            index: 4,
            obstacles: vec![crate::scenario::ObstacleSpec::still([5.0, 6.0], 0.5)],
            fast_outcome: crate::sim::Outcome::Arrived,
            rapier_outcome: crate::sim::Outcome::Collided,
            fast_collided: false,
            rapier_collided: true,
            first_contact: Some(contact),
            contacts: 1,
            max_position_diff_before_contact: 1e-5,
            max_position_diff: 0.25,
            divergence: Some(crate::physics::crosscheck::Divergence {
                t: 3.5,
                cause: crate::physics::crosscheck::DivergenceCause::Contact { t: 3.4 },
            }),
            disagreement: Some(Disagreement::Grazing {
                a: Body::Uav(0),
                b: Body::Obstacle(2),
                gap_m: 1e-5,
                bound_m: 1e-3,
            }),
        };
        let sc = Scenario::default_paper();
        let set = PhysicsSettings::default();
        let run = FieldsRun {
            sc: &sc,
            seed: 7,
            requested: 2,
            physics: &set,
            seconds: 0.0,
            threads: 1,
        };
        let doc = FieldsValidationDoc::new(&run, &[row]);
        assert_eq!((doc.episodes, doc.agreeing), (1, 0));
        assert_eq!(doc.table.fast_clear_rapier_contact, 1);
        assert_eq!(
            doc.fields[0].first_contact.as_ref().unwrap().b,
            "obstacle 3"
        );
        assert!(keys_sorted(&doc));
    }
}
