//! `calibration-log.csv`: the evaluations of `reproduce --calibrate` in the order they were
//! flown (the search, then the sensitivity table), appended and fsynced after every generation,
//! so `--resume` continues a killed or stopped calibration without flying them again and ends
//! with the files an uninterrupted run writes.
//!
//! The first line is `# swarmfield calibration log: ` and the run's key
//! ([`crate::study::calibrate::log_key`]: format version, base scenario hash, target, space,
//! budget, seed, initial step, sensitivity points); a resume with another key is refused. Then a
//! header and one row per evaluation: `clamp` (`axis`|`norm`), `table4` (2|5), the knobs by their
//! `calibration.json` keys, the paper numbers by theirs (empty without a value), one outcome
//! label per preset (`outcome_apf`, ...), then `total`, one `term_` per number and one `miss_`
//! per preset. Floats are in Rust's shortest round-trip form, so a row reads back bit for bit.

use crate::error::{Error, Result};
use crate::model::VelocityClamp;
use crate::output::rundir::{Appender, Mode};
use crate::scenario::Preset;
use crate::study::calibrate::{
    clamp_name, Calibration, EvalStore, Evaluation, Knob, Quantity, Score, Table4,
};
use std::path::{Path, PathBuf};

pub const CALIBRATION_LOG: &str = "calibration-log.csv";

/// The first line's prefix.
const KEY_PREFIX: &str = "# swarmfield calibration log: ";

/// The column names.
pub fn header() -> String {
    let mut c: Vec<String> = vec!["clamp".into(), "table4".into()];
    c.extend(Knob::ALL.iter().map(|k| k.json_key().to_string()));
    c.extend(Quantity::ALL.iter().map(|q| q.json_key().to_string()));
    c.extend(Preset::ALL.iter().map(|p| format!("outcome_{}", p.name())));
    c.push("total".into());
    c.extend(
        Quantity::ALL
            .iter()
            .map(|q| format!("term_{}", q.json_key())),
    );
    c.extend(Preset::ALL.iter().map(|p| format!("miss_{}", p.name())));
    c.join(",")
}

/// One row (no newline).
pub fn row(e: &Evaluation) -> String {
    let c = &e.calibration;
    let mut v: Vec<String> = vec![clamp_name(c.clamp).into(), c.table4.count().to_string()];
    v.extend(c.values.iter().map(|x| format!("{x}")));
    v.extend(
        e.numbers
            .iter()
            .map(|x| x.map(|x| format!("{x}")).unwrap_or_default()),
    );
    v.extend(e.outcomes.iter().cloned());
    v.push(format!("{}", e.score.total));
    v.extend(e.score.terms.iter().map(|x| format!("{x}")));
    v.extend(e.score.misses.iter().map(|x| format!("{x}")));
    v.join(",")
}

/// Parses a row back (the inverse of [`row`]).
fn parse_row(line: &str) -> std::result::Result<Evaluation, String> {
    let cols: Vec<&str> = line.split(',').collect();
    let (nk, nq, np) = (Knob::ALL.len(), Quantity::ALL.len(), Preset::ALL.len());
    let want = 2 + nk + nq + np + 1 + nq + np;
    if cols.len() != want {
        return Err(format!("{} columns, expected {want}", cols.len()));
    }
    let float = |i: usize| -> std::result::Result<f64, String> {
        cols[i]
            .parse::<f64>()
            .map_err(|_| format!("column {} `{}` is not a number", i + 1, cols[i]))
    };
    let clamp = match cols[0] {
        "axis" => VelocityClamp::Axis,
        "norm" => VelocityClamp::Norm,
        o => return Err(format!("clamp `{o}` is not axis or norm")),
    };
    let table4 = match cols[1] {
        "2" => Table4::Two,
        "5" => Table4::Five,
        o => return Err(format!("table4 `{o}` is not 2 or 5")),
    };
    let mut values = [0.0; Knob::ALL.len()];
    for (k, v) in values.iter_mut().enumerate() {
        *v = float(2 + k)?;
    }
    let q0 = 2 + nk;
    let mut numbers = [None; Quantity::ALL.len()];
    for (k, v) in numbers.iter_mut().enumerate() {
        if !cols[q0 + k].is_empty() {
            *v = Some(float(q0 + k)?);
        }
    }
    let o0 = q0 + nq;
    let outcomes = cols[o0..o0 + np].iter().map(|s| s.to_string()).collect();
    let s0 = o0 + np;
    let mut terms = [0.0; Quantity::ALL.len()];
    for (k, v) in terms.iter_mut().enumerate() {
        *v = float(s0 + 1 + k)?;
    }
    let mut misses = [0.0; Preset::ALL.len()];
    for (k, v) in misses.iter_mut().enumerate() {
        *v = float(s0 + 1 + nq + k)?;
    }
    Ok(Evaluation {
        calibration: Calibration {
            values,
            clamp,
            table4,
        },
        numbers,
        outcomes,
        score: Score {
            total: float(s0)?,
            terms,
            misses,
        },
    })
}

/// The calibration's [`EvalStore`] in a run directory.
pub struct CalibrationLog {
    dir: PathBuf,
    mode: Mode,
    w: Option<Appender>,
}

impl CalibrationLog {
    pub fn new(dir: &Path, mode: Mode) -> Self {
        Self {
            dir: dir.to_path_buf(),
            mode,
            w: None,
        }
    }

    fn path(&self) -> PathBuf {
        self.dir.join(CALIBRATION_LOG)
    }

    /// A fresh log (the key and the header, durable before the first evaluation).
    fn create(&mut self, key: &str) -> Result<()> {
        let mut w = Appender::create(&self.path())?;
        w.line(&format!("{KEY_PREFIX}{key}"));
        w.line(&header());
        w.commit()?;
        self.w = Some(w);
        Ok(())
    }
}

/// The whole lines of `body` (a torn last line left out) and their length in bytes.
fn whole_lines(body: &str) -> (Vec<&str>, usize) {
    let mut lines = Vec::new();
    let mut len = 0;
    for piece in body.split_inclusive('\n') {
        let Some(line) = piece.strip_suffix('\n') else {
            break;
        };
        lines.push(line);
        len += piece.len();
    }
    (lines, len)
}

impl EvalStore for CalibrationLog {
    fn begin(&mut self, key: &str) -> Result<Vec<Evaluation>> {
        crate::output::ensure_dir(&self.dir)?;
        let path = self.path();
        let body = match std::fs::read_to_string(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            r => Some(r.map_err(|e| Error::io(&path, format!("cannot read: {e}")))?),
        };
        let (lines, _) = body.as_deref().map(whole_lines).unwrap_or_default();
        // A log without a whole row holds nothing finished: a fresh run may take its place.
        let rows = lines.len().saturating_sub(2);
        if !self.mode.resume {
            if rows > 0 && !self.mode.force {
                return Err(Error::Usage(format!(
                    "{} already holds a calibration ({CALIBRATION_LOG}); continue it with --resume, overwrite it with --force, or choose another --out",
                    self.dir.display()
                )));
            }
            self.create(key)?;
            return Ok(Vec::new());
        }
        let Some(body) = body else {
            return Err(Error::io(
                &path,
                "cannot read: no such file (--resume needs the directory of an earlier reproduce --calibrate)",
            ));
        };
        let (lines, len) = whole_lines(&body);
        if lines.len() < 2 {
            // Killed before the header was durable.
            self.create(key)?;
            return Ok(Vec::new());
        }
        let want = format!("{KEY_PREFIX}{key}");
        if lines[0] != want {
            return Err(Error::Usage(format!(
                "--resume {}: the calibration there has other settings (its log begins `{}`, this run's would begin `{want}`); use the same --budget and --seed, or a new --out",
                self.dir.display(),
                lines[0]
            )));
        }
        if lines[1] != header() {
            return Err(Error::io(
                &path,
                "line 2: the header is not this version's; start again with --force",
            ));
        }
        let evals = lines[2..]
            .iter()
            .enumerate()
            .map(|(i, l)| {
                parse_row(l)
                    .and_then(|e| {
                        if row(&e) == *l {
                            Ok(e)
                        } else {
                            Err("it is not a row as this tool writes it".into())
                        }
                    })
                    .map_err(|m| {
                        Error::io(
                            &path,
                            format!(
                                "line {}: {m}; remove that line and the ones after it to fly them again, or start again with --force",
                                i + 3
                            ),
                        )
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        self.w = Some(Appender::resume(&path, len as u64)?);
        Ok(evals)
    }

    fn record(&mut self, evals: &[Evaluation]) -> Result<()> {
        let w = self.w.as_mut().expect("begin opens the log");
        for e in evals {
            w.line(&row(e));
        }
        w.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::study::calibrate::{evaluate, Target};

    #[test]
    fn a_row_reads_back_bit_for_bit() {
        let base = Scenario::default_paper();
        let mut c = Calibration::of(&base);
        c.values[0] = 0.1 + 0.2;
        c.table4 = Table4::Five;
        let e = evaluate(&base, &Target::paper(), &c).unwrap();
        let back = parse_row(&row(&e)).unwrap();
        assert_eq!(row(&back), row(&e));
        assert_eq!(back.score.total.to_bits(), e.score.total.to_bits());
        assert!(back.calibration.same_bits(&e.calibration));
        assert_eq!(back, e);
        assert_eq!(header().split(',').count(), row(&e).split(',').count());
    }
}
