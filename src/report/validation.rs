//! The readable summaries of `validate`: one validated episode ([`summary_text`]) and the
//! agreement table of a many-fields run ([`fields_text`]). Pure functions of results.

use crate::output::validation::{FieldsRun, OutcomeRates};
use crate::physics::contacts::Body;
use crate::physics::crosscheck::{Agreement, FieldValidation, Validation, DIVERGED_M};
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};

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
    o += &super::text::scenario_lines(sc);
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

/// The agreement table and the disagreements, readable.
pub fn fields_text(run: &FieldsRun<'_>, rows: &[FieldValidation]) -> String {
    let a = Agreement::of(rows);
    let mut o = String::new();
    o += &format!(
        "scenario {} ({}), controller {}, {} random fields (seed {})\n",
        run.sc.name,
        crate::report::text::count(run.sc.n(), "UAV"),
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
    let pct = |k: u64| {
        if a.episodes() > 0 {
            100.0 * k as f64 / a.episodes() as f64
        } else {
            0.0
        }
    };
    o += &format!(
        "outcomes agree on {} / {} fields ({:.1} %, the same ending: arrived, collided, timeout or trapped); collision verdicts agree on {} / {} ({:.1} %)\n",
        a.outcomes_agreeing,
        a.episodes(),
        pct(a.outcomes_agreeing),
        a.agreeing(),
        a.episodes(),
        pct(a.agreeing()),
    );
    o += &format!(
        "collision-verdict disagreements: grazing {}, marginal {}, diverged {}, unexplained {}\n",
        a.grazing, a.marginal, a.diverged, a.unexplained
    );
    let rates = |r: &OutcomeRates| {
        format!(
            "arrived {:.1} %, collided {:.1} %, timeout {:.1} %, trapped {:.1} %{}",
            100.0 * r.arrived,
            100.0 * r.collided,
            100.0 * r.timeout,
            100.0 * r.trapped,
            if r.numeric_fault > 0.0 {
                format!(", numeric fault {:.1} %", 100.0 * r.numeric_fault)
            } else {
                String::new()
            }
        )
    };
    o += &format!(
        "outcomes    fast sim: {}\n            rapier:   {}\n",
        rates(&OutcomeRates::of(rows.iter().map(|r| r.fast_outcome))),
        rates(&OutcomeRates::of(rows.iter().map(|r| r.rapier_outcome)))
    );
    o += &format!(
        "largest position difference between the simulators before any contact: {:.2e} m; over the whole flights: {:.2e} m\n",
        a.max_diff, a.max_diff_whole
    );
    let parted: u64 = a.parted.iter().sum();
    if parted > 0 {
        o += &format!(
            "the flights parted by more than {} mm on {parted} field(s); what differed first: a mode switch at another step {}, a contact {}, rounding alone {} (docs/physics.md)\n",
            DIVERGED_M * 1e3,
            a.parted[0],
            a.parted[1],
            a.parted[2]
        );
    }
    for r in rows.iter().filter(|r| !r.outcomes_agree()) {
        o += &format!(
            "  field {}: fast sim {}, rapier {}; parted by up to {:.2} m{}\n",
            r.index,
            r.fast_outcome.name(),
            r.rapier_outcome.name(),
            r.max_position_diff,
            r.divergence
                .map(|d| format!(", first at t = {:.2} s, {}", d.t, d.cause.explain()))
                .unwrap_or_default()
        );
    }
    if a.diverged_agreeing > 0 {
        // Two f64/f32 flights of a chaotic closed loop part when a mode switch is decided one
        // step apart; the verdict can still agree, and the count says how often that happened.
        o += &format!(
            "{} episode(s) reached the same verdict although the two flights parted by more than {} mm before any contact (a mode switch decided one step apart by rounding)\n",
            a.diverged_agreeing,
            DIVERGED_M * 1e3
        );
    }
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
