//! Section 4: what reproduces, what does not, and why.

use super::Section;
use crate::study::reproduce::{KnownEnvironment, UnknownEnvironment, Verdict};
use crate::study::verdict::{short, MIN_FIELDS, SIGNIFICANCE_SDS, SIZE_TOLERANCE};

/// The claims by verdict (the presets of `known`, then the experiments of `unknown`), then why
/// results differ from the paper.
pub(super) fn closing_section(known: &KnownEnvironment, unknown: &UnknownEnvironment) -> Section {
    let mut b = String::new();
    let experiments = [
        (
            "Experiment 1 (random field)",
            unknown.exp1.judgement.verdict,
        ),
        (
            "Experiment 2 (Table 4 field)",
            unknown.exp2.judgement.verdict,
        ),
    ];
    let list = |v: Verdict| {
        known
            .presets
            .iter()
            .filter(|r| r.judgement.verdict == v)
            .map(|r| format!("`{}`", r.preset.name()))
            .chain(
                experiments
                    .iter()
                    .filter(|(_, w)| *w == v)
                    .map(|(e, _)| e.to_string()),
            )
            .collect::<Vec<_>>()
    };
    b += &format!(
        "Tolerances (docs/model.md section 6): a number the paper states holds within {} % of its value; a one-field \
         margin counts above {} standard deviations of the same difference over the sweep's random fields; a success \
         rate needs {} fields or more.\n\n",
        short(100.0 * SIZE_TOLERANCE),
        short(SIGNIFICANCE_SDS),
        MIN_FIELDS
    );
    for (v, head) in [
        (Verdict::Holds, "Claims that hold (within tolerance)"),
        (
            Verdict::DirectionOnly,
            "Claims whose direction holds, not their size",
        ),
        (
            Verdict::NotSignificant,
            "Claims that hold, but not significantly",
        ),
        (Verdict::Partly, "Claims that partly hold"),
        (Verdict::DoesNotHold, "Claims that do not hold"),
    ] {
        let l = list(v);
        b += &format!(
            "- {head}: {}.\n",
            if l.is_empty() {
                "none".into()
            } else {
                l.join(", ")
            }
        );
    }
    b += "\nEvery flight above was also flown in the rapier2d co-simulation; its contact record is given beside each \
          flight (\"0 contacts\" or the list).\n";
    let sc = &known.scenario;
    b += &format!(
        "\nWhy results differ from the paper (choices of docs/model.md section 8): Table 4 is flown as {} \
         obstacles (8.9); a deterministic tie-break breaks the mirror-symmetric deadlock of the paper's own start \
         (8.2); the common mode is damped with alpha_v = {} s^-1 so the formation stops at the goal (8.3); the \
         inter-UAV field acts as an acceleration with k_c = {} (8.6); obstacles have radius r = {} m, which the \
         paper does not report (8.8). Arrival means every UAV within {} m of its target, so mission times are not \
         comparable to the digit.\n",
        sc.obstacles.len(),
        sc.phys.alpha_v,
        sc.phys.k_c,
        sc.phys.obstacle_radius,
        sc.sim.arrival_tolerance
    );
    b += "\nUnknown environment: the paper does not publish its random fields, its sweep size or its chosen \
          weights, so Experiment 1 flies a field of this run's own generator (docs/model.md section 5) and the chosen \
          weights are this sweep's winner; what can be compared is the kind of result (success without collision, \
          spacing of the order of a metre, a small time gain over HJB on the Table 4 field), not the numbers. The \
          sweep ranks by success rate before Reward (docs/model.md section 5) and scores in f32, while the flights \
          above run in f64, so a rare verdict of the sweep can differ from its flight (docs/model.md section 7). The \
          README's \"Departures\" section lists every departure of this implementation from the paper.\n";
    Section {
        title: "What reproduces and what does not".into(),
        body: b,
    }
}
