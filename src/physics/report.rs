//! Output of `validate`: the stable JSON documents (`validation.json`, `--format json`), the CSV
//! files (`contacts.csv`, `fields.csv`) and the readable summaries. UAV and obstacle numbers are
//! 1-based as in the paper.

use crate::physics::contacts::{Body, Contact, NearMiss};
use crate::physics::crosscheck::{
    Agreement, Disagreement, FieldValidation, Validation, DIVERGED_M,
};
use crate::physics::world::PhysicsSettings;
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use serde_json::{json, Value};
use std::io::Write;

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// A body as its label (`UAV2`, `obstacle 1`); contacts carry the 1-based numbers alongside.
fn body(b: Body) -> Value {
    json!(b.label())
}

pub fn contact_json(c: &Contact) -> Value {
    json!({
        "t": c.t,
        "t_end": c.t_end,
        "duration_s": c.duration(),
        "kind": c.kind.name(),
        "a": body(c.a),
        "b": body(c.b),
        "a_number": c.a.number(),
        "b_number": c.b.number(),
        "max_force": c.max_force,
        "max_impulse": c.max_impulse,
        "max_penetration_m": c.max_penetration,
    })
}

fn near_miss_json(m: &NearMiss) -> Value {
    json!({"t": m.t, "kind": m.kind.name(), "a": body(m.a), "b": body(m.b), "min_gap_m": num(m.min_gap)})
}

fn disagreement_json(d: &Option<Disagreement>) -> Value {
    match d {
        None => Value::Null,
        Some(d) => json!({"kind": d.kind(), "explanation": d.explain()}),
    }
}

fn collision_json(s: &EpisodeSummary) -> Value {
    match &s.collision {
        None => Value::Null,
        Some(c) => {
            let (kind, other) = match c.kind {
                CollisionKind::UavObstacle => ("uav-obstacle", Body::Obstacle(c.other)),
                CollisionKind::UavUav => ("uav-uav", Body::Uav(c.other)),
            };
            json!({"t": c.t, "kind": kind, "a": body(Body::Uav(c.uav)), "b": body(other)})
        }
    }
}

fn physics_json(set: &PhysicsSettings, sc: &Scenario) -> Value {
    json!({
        "engine": "rapier2d 0.36 (f32)",
        "dt_s": sc.sim.dt,
        "restitution": set.restitution,
        "friction": set.friction,
        "solver_iterations": set.solver_iterations,
        "ccd": set.ccd,
    })
}

/// The `validation.json` document of one episode. Stable keys: `contacts` (list of `{t, kind,
/// a, b, max_force, max_penetration_m}`), `max_position_diff_before_contact_m`,
/// `verdicts_agree`; more may be added.
pub fn validation_json(sc: &Scenario, v: &Validation, set: &PhysicsSettings) -> Value {
    let w = sc.controller.weights;
    json!({
        "scenario": sc.name,
        "controller": sc.controller_label(),
        "weights": {"wp": w.wp, "wv": w.wv, "wc": w.wc},
        "contacts": v.contacts.iter().map(contact_json).collect::<Vec<_>>(),
        "near_misses": v.near_misses.iter().map(near_miss_json).collect::<Vec<_>>(),
        "max_position_diff_before_contact_m": v.max_position_diff_before_contact,
        "compared_steps": v.compared_steps,
        "verdicts_agree": v.verdicts_agree(),
        "disagreement": disagreement_json(&v.disagreement),
        "fast": {
            "outcome": v.fast.outcome.name(),
            "collided": v.fast_collided,
            "collision": collision_json(&v.fast),
            "t_end_s": v.fast.t_end,
            "min_clearance_m": num(v.fast.min_clearance),
            "min_spacing_m": v.fast.min_spacing,
        },
        "rapier": {
            "outcome": v.cosim.outcome.name(),
            "collided": v.rapier_collided,
            "t_end_s": v.cosim.t_end,
            "min_clearance_m": num(v.cosim.min_clearance),
            "min_spacing_m": v.cosim.min_spacing,
        },
        "physics": physics_json(set, sc),
        "warnings": sc.warnings,
    })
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

fn fast_line(s: &EpisodeSummary) -> String {
    match (s.outcome, &s.collision) {
        (Outcome::Collided, Some(c)) => {
            let other = match c.kind {
                CollisionKind::UavObstacle => Body::Obstacle(c.other),
                CollisionKind::UavUav => Body::Uav(c.other),
            };
            format!(
                "collided: {} reached {} at t = {:.2} s (distance judge)",
                Body::Uav(c.uav).label(),
                other.label(),
                c.t
            )
        }
        (Outcome::Arrived, _) => format!("arrived, t_f = {:.2} s, no collision", s.t_end),
        (o, _) => format!("{} at t = {:.2} s, no collision", o.name(), s.t_end),
    }
}

/// The readable summary of one validated episode.
pub fn summary_text(sc: &Scenario, v: &Validation) -> String {
    let mut o = String::new();
    o += &format!(
        "scenario    {} ({} UAVs, {} obstacles)\ncontroller  {}\n",
        sc.name,
        sc.n(),
        sc.obstacles.len(),
        sc.controller_label()
    );
    o += &format!("fast sim    {}\n", fast_line(&v.fast));
    let end = match v.cosim.outcome {
        Outcome::Arrived => format!("arrived at t = {:.2} s", v.cosim.t_end),
        other => format!("{} at t = {:.2} s", other.name(), v.cosim.t_end),
    };
    if v.contacts.is_empty() {
        o += &format!("rapier      {end}; no contact\n");
    } else {
        o += &format!("rapier      {end}; {} contact(s):\n", v.contacts.len());
        for c in &v.contacts {
            o += &format!("  contact   {}\n", c.line());
        }
    }
    for m in &v.near_misses {
        o += &format!("  {}\n", m.line());
    }
    o += &format!(
        "difference  max position difference before the first contact {:.2e} m over {} states ({:.2} s)\n",
        v.max_position_diff_before_contact,
        v.compared_steps,
        v.compared_steps as f64 * sc.sim.dt
    );
    let verdict = |c: bool| if c { "collided" } else { "no collision" };
    match &v.disagreement {
        None => o += &format!("verdicts    agree ({})\n", verdict(v.fast_collided)),
        Some(d) => {
            o += &format!(
                "verdicts    DISAGREE: fast sim {}, rapier {}\n            {}\n",
                verdict(v.fast_collided),
                verdict(v.rapier_collided),
                d.explain()
            )
        }
    }
    o
}

/// One field as a JSON row.
fn field_json(r: &FieldValidation) -> Value {
    json!({
        "field": r.index,
        "obstacles": r.obstacles.iter().map(|o| json!({"center": o.center, "radius": o.radius})).collect::<Vec<_>>(),
        "fast_outcome": r.fast_outcome.name(),
        "fast_collided": r.fast_collided,
        "rapier_collided": r.rapier_collided,
        "verdicts_agree": r.fast_collided == r.rapier_collided,
        "contacts": r.contacts,
        "first_contact": r.first_contact.as_ref().map(contact_json),
        "max_position_diff_before_contact_m": r.max_position_diff_before_contact,
        "disagreement": disagreement_json(&r.disagreement),
    })
}

/// Inputs of a many-fields run, for reports.
#[derive(Debug, Clone, Copy)]
pub struct FieldsRun<'a> {
    pub sc: &'a Scenario,
    pub seed: u64,
    pub requested: u64,
    pub physics: &'a PhysicsSettings,
    pub seconds: f64,
    pub threads: usize,
}

/// The JSON document of a many-fields run. Stable keys: `table` (`fast_collided_rapier_contact`,
/// `fast_collided_rapier_none`, `fast_clear_rapier_contact`, `fast_clear_rapier_none`),
/// `agreeing`, `episodes`, `disagreements`, `max_position_diff_before_contact_m`, `fields`.
pub fn fields_json(run: &FieldsRun<'_>, rows: &[FieldValidation]) -> Value {
    let a = Agreement::of(rows);
    json!({
        "scenario": run.sc.name,
        "controller": run.sc.controller_label(),
        "seed": run.seed,
        "requested": run.requested,
        "episodes": a.episodes(),
        "agreeing": a.agreeing(),
        "table": {
            "fast_collided_rapier_contact": a.table[1][1],
            "fast_collided_rapier_none": a.table[1][0],
            "fast_clear_rapier_contact": a.table[0][1],
            "fast_clear_rapier_none": a.table[0][0],
        },
        "disagreements": {"grazing": a.grazing, "marginal": a.marginal, "diverged": a.diverged, "unexplained": a.unexplained},
        "max_position_diff_before_contact_m": a.max_diff,
        "diverged_but_agreeing": a.diverged_agreeing,
        "seconds": run.seconds,
        "threads": run.threads,
        "physics": physics_json(run.physics, run.sc),
        "fields": rows.iter().map(field_json).collect::<Vec<_>>(),
    })
}

/// `fields.csv`: one row per field.
pub fn write_fields_csv<W: Write>(rows: &[FieldValidation], mut w: W) -> std::io::Result<()> {
    writeln!(
        w,
        "field,fast_outcome,fast_collided,rapier_collided,agree,contacts,first_contact_t,first_contact_kind,first_contact_a,first_contact_b,max_position_diff_before_contact_m,disagreement"
    )?;
    for r in rows {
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
            "{},{},{},{},{},{},{t},{k},{a},{b},{:.3e},{}",
            r.index,
            r.fast_outcome.name(),
            r.fast_collided,
            r.rapier_collided,
            r.fast_collided == r.rapier_collided,
            r.contacts,
            r.max_position_diff_before_contact,
            r.disagreement.as_ref().map(|d| d.kind()).unwrap_or("")
        )?;
    }
    Ok(())
}

/// The agreement table and the disagreements, readable.
pub fn fields_text(run: &FieldsRun<'_>, rows: &[FieldValidation]) -> String {
    let a = Agreement::of(rows);
    let mut o = String::new();
    o += &format!(
        "scenario {} ({} UAVs), controller {}, {} random fields (seed {})\n",
        run.sc.name,
        run.sc.n(),
        run.sc.controller_label(),
        a.episodes(),
        run.seed
    );
    o += &format!(
        "{:<24} {:>16} {:>14}\n",
        "", "rapier: contact", "rapier: none"
    );
    o += &format!(
        "{:<24} {:>16} {:>14}\n",
        "fast sim: collided", a.table[1][1], a.table[1][0]
    );
    o += &format!(
        "{:<24} {:>16} {:>14}\n",
        "fast sim: no collision", a.table[0][1], a.table[0][0]
    );
    let pct = if a.episodes() > 0 {
        100.0 * a.agreeing() as f64 / a.episodes() as f64
    } else {
        0.0
    };
    o += &format!(
        "agreement {} / {} ({pct:.1} %); disagreements: grazing {}, marginal {}, diverged {}, unexplained {}\n",
        a.agreeing(),
        a.episodes(),
        a.grazing,
        a.marginal,
        a.diverged,
        a.unexplained
    );
    o += &format!(
        "pre-contact position difference: max {:.2e} m; {} episode(s) parted by more than {DIVERGED_M} m before any contact with verdicts still agreeing\n",
        a.max_diff, a.diverged_agreeing
    );
    for r in rows {
        if let Some(d) = &r.disagreement {
            let rapier = r
                .first_contact
                .as_ref()
                .map(|c| c.line())
                .unwrap_or_else(|| "no contact".into());
            o += &format!(
                "  field {}: fast sim {}, rapier: {}\n    {}\n",
                r.index,
                r.fast_outcome.name(),
                rapier,
                d.explain()
            );
        }
    }
    if run.seconds > 0.0 {
        o += &format!(
            "throughput: {} episodes (fast sim + co-simulation each) in {:.2} s, {:.1} episodes/s on {} thread(s)\n",
            a.episodes(),
            run.seconds,
            a.episodes() as f64 / run.seconds,
            run.threads
        );
    }
    o
}
