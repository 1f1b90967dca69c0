//! How `reproduce` words a verdict on a claim of the paper, each with its tolerance stated: a
//! number against the paper's ([`Size`], within [`SIZE_TOLERANCE`]), a margin on one field
//! against the spread of the same difference over random fields ([`Spread`],
//! [`SIGNIFICANCE_SDS`]), and a success rate against the number of fields behind it
//! ([`MIN_FIELDS`]). The claims themselves are judged in [`crate::study::reproduce`].

/// A number of the paper holds when ours lies within this fraction of the paper's value (the
/// 32 % time gain holds for 24 % to 40 %). The paper's numbers come from settings it does not
/// state (docs/model.md section 8), and plausible values of those move our mission times by about
/// a fifth (the calibration of 8.29 takes optimal IAPF from 23.03 s to 18.44 s): a tighter
/// tolerance would judge those settings rather than the claim, a looser one would pass a number
/// a third off.
pub const SIZE_TOLERANCE: f64 = 0.25;

/// A margin measured on one field counts only when it exceeds this many standard deviations of
/// the same difference over the sweep's random fields: two standard deviations is the usual 95 %
/// bar, and the simulator is deterministic, so the field-to-field spread is the only noise the
/// run can measure.
pub const SIGNIFICANCE_SDS: f64 = 2.0;

/// A success rate over fewer random fields than this does not back a claim of success in
/// unknown environments: with no failure in n fields the 95 % upper bound on the failure rate is
/// about 3/n (the rule of three), 10 % at 30 fields but 50 % for the quick sweep's 6.
pub const MIN_FIELDS: u64 = 30;

/// How a claim of the paper fares in this run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The claim holds; each number compared lies within [`SIZE_TOLERANCE`] of the paper's.
    Holds,
    /// Every direction of the claim holds (faster, looser, ...) but a number lies outside its
    /// tolerance.
    DirectionOnly,
    /// Holds on this run's numbers, but by a margin within the spread or on too few fields.
    NotSignificant,
    Partly,
    DoesNotHold,
}

impl Verdict {
    pub const ALL: [Verdict; 5] = [
        Verdict::Holds,
        Verdict::DirectionOnly,
        Verdict::NotSignificant,
        Verdict::Partly,
        Verdict::DoesNotHold,
    ];

    pub fn word(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DirectionOnly => "direction holds, size does not",
            Verdict::NotSignificant => "holds, not significant",
            Verdict::Partly => "partly holds",
            Verdict::DoesNotHold => "does not hold",
        }
    }
}

/// A verdict with what was compared and the tolerance applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub verdict: Verdict,
    /// The verdict with its tolerance, as a table prints it: "holds within 25 %", "direction
    /// holds, size does not (time gain 8.6 % vs paper 32 %; tolerance 25 %)".
    pub label: String,
    /// What was compared and under which tolerance.
    pub basis: String,
    /// One sentence saying why, beginning with the label.
    pub reason: String,
}

impl Judgement {
    /// A claim of outcomes only: the label is the verdict's word.
    pub fn qualitative(verdict: Verdict, basis: &str, why: &str) -> Self {
        Self::new(verdict, verdict.word().to_string(), basis, why)
    }

    /// `why` follows the label in the reason.
    pub fn new(verdict: Verdict, label: String, basis: &str, why: &str) -> Self {
        Self {
            verdict,
            reason: format!("{label}: {why}"),
            label,
            basis: basis.to_string(),
        }
    }
}

/// Up to two decimals, without trailing zeros ("8.6", "32", "0.25").
pub fn short(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// One of our numbers beside the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Size {
    pub what: &'static str,
    /// Printed after the number, with its space (" %", " m", " s").
    pub unit: &'static str,
    pub measured: f64,
    pub paper: f64,
}

impl Size {
    /// Within [`SIZE_TOLERANCE`] of the paper's value (never for a non-finite number).
    pub fn within(&self) -> bool {
        (self.measured - self.paper).abs() <= SIZE_TOLERANCE * self.paper.abs()
    }

    pub fn text(&self) -> String {
        format!(
            "{} {}{} vs paper {}{}",
            self.what,
            short(self.measured),
            self.unit,
            short(self.paper),
            self.unit
        )
    }
}

/// The tolerance as the labels print it.
fn tolerance_text() -> String {
    format!("tolerance {} %", short(100.0 * SIZE_TOLERANCE))
}

/// The verdict on a claim whose every direction holds, by the sizes of `sizes`: `Holds`
/// ("holds within 25 %") when each is within [`SIZE_TOLERANCE`], else `DirectionOnly`, with the
/// numbers outside it.
pub fn by_size(sizes: &[Size]) -> (Verdict, String) {
    let out: Vec<String> = sizes
        .iter()
        .filter(|s| !s.within())
        .map(Size::text)
        .collect();
    if out.is_empty() {
        (
            Verdict::Holds,
            format!(
                "holds within {} % ({})",
                short(100.0 * SIZE_TOLERANCE),
                sizes.iter().map(Size::text).collect::<Vec<_>>().join(", ")
            ),
        )
    } else {
        (
            Verdict::DirectionOnly,
            format!(
                "{} ({}; {})",
                Verdict::DirectionOnly.word(),
                out.join(", "),
                tolerance_text()
            ),
        )
    }
}

/// The basis of a claim judged by [`by_size`]: `directions`, then the sizes and the tolerance.
pub fn size_basis(directions: &str, sizes: &[Size]) -> String {
    format!(
        "{directions}; size: {} within {} % of the paper's value",
        sizes.iter().map(|s| s.what).collect::<Vec<_>>().join(", "),
        short(100.0 * SIZE_TOLERANCE)
    )
}

/// The spread of a paired difference (e.g. HJB's t_f minus the chosen weights') over random
/// fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Fields on which both flights gave the difference.
    pub fields: usize,
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
}

impl Spread {
    /// The spread of `diffs`; `None` for fewer than two finite values.
    pub fn of(diffs: &[f64]) -> Option<Self> {
        let xs: Vec<f64> = diffs.iter().copied().filter(|x| x.is_finite()).collect();
        if xs.len() < 2 {
            return None;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        Some(Self {
            fields: xs.len(),
            mean,
            sd: var.sqrt(),
        })
    }

    /// `margin` is within [`SIGNIFICANCE_SDS`] standard deviations of zero.
    pub fn covers(&self, margin: f64) -> bool {
        margin.abs() < SIGNIFICANCE_SDS * self.sd
    }

    pub fn text(&self, unit: &str) -> String {
        format!(
            "SD {}{unit} over {} random fields (mean {}{unit})",
            short(self.sd),
            self.fields,
            short(self.mean)
        )
    }
}

/// A margin on one field in the claim's direction, against `spread`: `None` when it is
/// significant, else the `NotSignificant` label ("holds on 1 field by 0.25 s; not significant
/// at 2 SD of the field-to-field spread (...)").
pub fn one_field_margin(margin: f64, unit: &str, spread: Option<&Spread>) -> Option<String> {
    let head = format!("holds on 1 field by {}{unit}", short(margin));
    match spread {
        None => Some(format!(
            "{head}; not significant: no field-to-field spread to compare with"
        )),
        Some(s) if s.covers(margin) => Some(format!(
            "{head}; not significant at {} SD of the field-to-field spread ({})",
            short(SIGNIFICANCE_SDS),
            s.text(unit)
        )),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain(measured: f64) -> Size {
        Size {
            what: "time gain",
            unit: " %",
            measured,
            paper: 32.0,
        }
    }

    #[test]
    fn a_right_sign_far_from_the_paper_is_direction_only_and_a_near_one_holds_within() {
        let (v, label) = by_size(&[gain(8.6)]);
        assert_eq!(v, Verdict::DirectionOnly);
        assert!(
            label.contains("direction holds, size does not")
                && label.contains("time gain 8.6 % vs paper 32 %")
                && label.contains("tolerance 25 %"),
            "{label}"
        );
        let (v, label) = by_size(&[gain(26.0)]);
        assert_eq!(v, Verdict::Holds);
        assert!(label.starts_with("holds within 25 %"), "{label}");
        // Too large is as far off as too small.
        assert_eq!(by_size(&[gain(41.0)]).0, Verdict::DirectionOnly);
        assert_eq!(by_size(&[gain(f64::NAN)]).0, Verdict::DirectionOnly);
        // One size outside is enough.
        let spacing = Size {
            what: "max change",
            unit: " m",
            measured: 10.0,
            paper: 10.6,
        };
        assert_eq!(by_size(&[spacing, gain(8.6)]).0, Verdict::DirectionOnly);
        assert_eq!(by_size(&[spacing, gain(30.0)]).0, Verdict::Holds);
    }

    #[test]
    fn a_one_field_margin_below_the_spread_is_flagged() {
        let s = Spread::of(&[0.9, -0.3, 0.1, 0.6, -0.5, 0.4]).expect("spread");
        assert_eq!(s.fields, 6);
        assert!(s.sd > 0.5 && s.sd < 0.6, "{s:?}");
        let flag = one_field_margin(0.25, " s", Some(&s)).expect("flagged");
        assert!(
            flag.contains("holds on 1 field by 0.25 s") && flag.contains("not significant at 2 SD"),
            "{flag}"
        );
        assert_eq!(one_field_margin(1.5, " s", Some(&s)), None);
        assert!(one_field_margin(1.5, " s", None).is_some());
        assert_eq!(Spread::of(&[1.0]), None);
        assert_eq!(Spread::of(&[1.0, f64::NAN]), None);
    }

    #[test]
    fn short_numbers_drop_trailing_zeros() {
        assert_eq!(short(8.6), "8.6");
        assert_eq!(short(32.0), "32");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(-0.001), "0");
        assert_eq!(short(f64::NAN), "NaN");
    }
}
