//! Sections 1 and 2: the known environment (five presets, paper Tables 2-4, Figs. 7-9) and the
//! Fig. 9a flight without the inter-UAV field.

use super::markdown::{cell, contact_text, figure_block, figure_link, num, opt_num};
use super::{draw_flight, Options, Section};
use crate::error::Result;
use crate::progress::Progress;
use crate::report::figures;
use crate::scenario::Preset;
use crate::study::reproduce::{paper_row, Flown, KnownEnvironment};

/// Folder of a preset's figures, relative to report.md.
fn preset_dir(p: Preset) -> String {
    format!("known/{}", p.name())
}

/// Section 1: the scenario, the table of all five presets beside the paper's values, then per
/// preset the claim, the verdict, the rapier record and the figures (drawn here, the GIF for
/// `iapf-optimal`).
pub(super) fn known_section(
    opts: &Options,
    known: &KnownEnvironment,
    pb: &dyn Progress,
) -> Result<Section> {
    let mut marks = Vec::new();
    for r in &known.presets {
        pb.message(&format!(
            "known environment: figures of {}",
            r.preset.name()
        ));
        let animate = r.preset == Preset::IapfOptimal;
        marks.push(draw_flight(
            opts,
            &preset_dir(r.preset),
            &r.flight,
            animate,
        )?);
    }
    let sc = &known.scenario;
    let mut b = String::new();
    b += &format!(
        "Scenario `{}` ({}): {} UAVs, obstacles {}. Every preset flies with the defaults of docs/model.md \
         (alpha_v = {:.3} s^-1, k_c = {} N, tie-break on, r + rho = {} m). Paper values from docs/model.md \
         section 6 are in parentheses; `-` where the paper gives no number.\n\n",
        sc.name,
        sc.description,
        sc.n(),
        sc.obstacles.iter().map(|o| format!("({}, {})", o.center[0], o.center[1])).collect::<Vec<_>>().join(", "),
        sc.phys.alpha_v,
        sc.phys.k_c,
        sc.phys.obstacle_radius + sc.phys.body_radius,
    );
    b += "| preset | paper fig. | outcome (paper) | t [s] (paper) | max spacing [m] (paper) | max change [m] (paper) | min clearance [m] | Reward | claim | verdict |\n";
    b += "|---|---|---|---|---|---|---|---|---|---|\n";
    for r in &known.presets {
        let (p, s) = (r.preset, &r.flight.summary);
        let pr = paper_row(p);
        b += &format!(
            "| {} | {} | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} | {} | {} | {} |\n",
            p.name(),
            pr.figures,
            cell(&s.outcome_label()),
            cell(pr.outcome),
            num(s.t_end),
            opt_num(pr.t_f),
            num(s.max_spacing),
            opt_num(pr.max_spacing),
            num(s.max_spacing_change),
            opt_num(pr.max_change),
            num(s.min_clearance),
            num(s.reward(opts.c1, opts.c2)),
            cell(pr.claim),
            cell(&r.judgement.label)
        );
    }
    b += "\n(t = mission time when arrived, else the time the run ended; min clearance = closest gap between a UAV body and an obstacle surface, 0 or less at a contact.)\n\n";
    for (r, m) in known.presets.iter().zip(&marks) {
        let (p, pr) = (r.preset, paper_row(r.preset));
        b += &format!("### {} (paper Fig. {})\n\n", p.name(), pr.figures);
        b += &format!(
            "Paper: {}. Here: {}.\n\nCompared: {}.\n\n",
            pr.claim,
            r.judgement.reason,
            r.judgement.basis.trim_start_matches("compared: ")
        );
        b += &format!("{}.\n\n", contact_text(m));
        b += &figure_block(&preset_dir(p), p.name(), p == Preset::IapfOptimal);
    }
    Ok(Section {
        title: "Known environment (paper Tables 2-4, Figs. 7-9)".into(),
        body: b,
    })
}

/// Section 2, the Fig. 9a equivalent: optimal IAPF without the inter-UAV field, with the rapier
/// contact record (listed and drawn on the path map).
pub(super) fn fig9a_section(opts: &Options, f: &Flown) -> Result<Section> {
    let rel = "fig9a";
    let marks = draw_flight(opts, rel, f, false)?;
    let s = &f.summary;
    let mut b = String::new();
    b += &format!(
        "Optimal IAPF with the inter-UAV field switched off. The paper reports the spacings of UAV2, UAV3 and UAV4 \
         reaching zero. Fast simulator: {}, closest pair {:.2} m (collision at 2ρ = {:.2} m).\n\n",
        s.outcome_label(),
        s.min_spacing,
        2.0 * f.scenario.phys.body_radius
    );
    b += &format!("{}.\n\n", contact_text(&marks));
    b += &figure_link("Pair spacing, no inter-UAV field", rel, figures::SPACING);
    b += &figure_link("Path map, no inter-UAV field", rel, figures::PATH_MAP);
    Ok(Section {
        title: "Figure 9a: no inter-UAV field, contact record".into(),
        body: b,
    })
}
