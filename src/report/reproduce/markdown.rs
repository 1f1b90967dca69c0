//! Markdown pieces of the report: numbers and table cells, weights and scores, a flight's rapier
//! record and its figure links.

use crate::model::Weights;
use crate::report::figures::{self, ContactMark};

/// Two decimals, "-inf" for minus infinity, and no "-0.00".
pub(super) fn num(x: f64) -> String {
    if x.is_finite() {
        let s = format!("{x:.2}");
        if s == "-0.00" {
            "0.00".into()
        } else {
            s
        }
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// A markdown table cell: pipes escaped so they cannot split the row.
pub(super) fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// A paper value as the paper gives it, `-` where it gives none.
pub(super) fn opt_num(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_else(|| "-".into())
}

/// `(wp, wv, wc)` with at most four decimals: "(4.4447, 2.6185, 0.5)", "(2, 4, 0.5)".
pub(super) fn weights_text(w: Weights) -> String {
    let short = |x: f64| {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    format!("({}, {}, {})", short(w.wp), short(w.wv), short(w.wc))
}

/// A score: four decimals, `-inf` for a failure, `-` for none.
pub(super) fn score_text(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-inf".into()
    }
}

/// One line on a flight's rapier record: "0 contacts" or the list.
pub(super) fn contact_text(c: &[ContactMark]) -> String {
    if c.is_empty() {
        return "rapier validation: 0 contacts".into();
    }
    format!(
        "rapier validation: {} contact(s): {}",
        c.len(),
        c.iter()
            .map(|c| format!("{} at {:.2} s", c.what, c.t))
            .collect::<Vec<_>>()
            .join("; ")
    )
}

/// One figure: the PNG inline (alt text `alt`), the SVG linked; `rel/stem` relative to report.md.
pub(super) fn figure_link(alt: &str, rel: &str, stem: &str) -> String {
    format!("![{alt}]({rel}/{stem}.png)\n[SVG]({rel}/{stem}.svg)\n\n")
}

/// A flight's figures in `rel`: path map, snapshots, velocity and spacing, and the GIF with `gif`.
pub(super) fn figure_block(rel: &str, label: &str, gif: bool) -> String {
    let mut s = String::new();
    for (stem, what) in [
        (figures::PATH_MAP, "Path map"),
        (figures::SNAPSHOTS, "Formation snapshots"),
        (figures::VELOCITY, "Velocity"),
        (figures::SPACING, "Pair spacing"),
    ] {
        s += &figure_link(&format!("{what}, {label}"), rel, stem);
    }
    if gif {
        s += &format!(
            "![Formation flight, {label}]({rel}/{})\n\n",
            figures::ANIMATION
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_printed_short() {
        assert_eq!(weights_text(Weights::OPTIMAL), "(2, 4, 0.5)");
        let w = Weights {
            wp: 4.994_512_3,
            wv: 2.338_7,
            wc: 0.5,
        };
        assert_eq!(weights_text(w), "(4.9945, 2.3387, 0.5)");
    }

    #[test]
    fn contact_text_says_zero_or_lists() {
        assert!(contact_text(&[]).contains("0 contacts"));
        let c = vec![ContactMark {
            t: 1.5,
            pos: [1.0, 2.0],
            what: "UAV2 - UAV3".into(),
        }];
        assert!(contact_text(&c).contains("UAV2 - UAV3 at 1.50 s"));
    }

    #[test]
    fn numbers_have_no_negative_zero_and_name_infinities() {
        assert_eq!(num(-0.001), "0.00");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
        assert_eq!(score_text(f64::NAN), "-");
        assert_eq!(cell("a | b"), "a \\| b");
    }
}
