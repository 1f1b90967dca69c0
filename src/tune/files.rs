//! The files of a sweep directory:
//! - `candidates.csv`: one row per finished candidate, in id order, appended as candidates finish.
//!   Floats are written in Rust's shortest round-trip form, so a row read back (by `--resume` or
//!   `merge`) gives the same numbers bit for bit; undefined means (no success) are empty cells,
//!   the paper-strict Reward of a failing candidate is `-inf`. Both readers check every row
//!   against the sweep ([`check_row`]) and refuse one that does not belong, naming its line.
//! - `fields.json`: the generator settings, seed and every field's obstacles.
//! - `sweep.json` ([`crate::output::sweep::SweepDoc`]): settings, backend, progress, wall time
//!   and throughput (stable keys `backend`, `candidates`, `fields`, `episodes`, `wall_s`,
//!   `uav_steps_per_s`, `best`).
//! - `best.toml`: the winner as a `[controller]` block (`run --weights`, `validate --weights`).

use crate::error::{Error, Result};
use crate::model::Weights;
use crate::scenario::fields::Field;
use crate::scenario::{FieldSpec, Scenario, SettingKey, Settings};
use crate::tune::evaluate::Candidate;
use crate::tune::sampler::SamplerSpec;
use crate::tune::score::CandidateStats;
use serde_json::Value;
use std::path::Path;

pub const CANDIDATES_CSV: &str = "candidates.csv";
pub const FIELDS_JSON: &str = "fields.json";
pub const SWEEP_JSON: &str = "sweep.json";
pub const BEST_TOML: &str = "best.toml";

/// Format version of `fields.json`.
pub const FIELDS_VERSION: u32 = 1;

/// Header of `candidates.csv` of the paper's (wp, wv) search.
pub const CSV_HEADER: &str = "id,wp,wv,wc,episodes,arrived,collided,timeout,trapped,numeric_fault,success_rate,collision_rate,timeout_rate,mean_reward,mean_reward_success,mean_tf,worst_tf,mean_formation_error,mean_max_spacing_change,uav_steps,mean_control_effort";

/// Columns before the `--param` settings (id, wp, wv, wc).
const LEAD_COLUMNS: usize = 4;

/// Header of `candidates.csv` with one column per varied setting (named by its scenario key)
/// after `wc`; [`CSV_HEADER`] without any.
pub fn csv_header(keys: &[SettingKey]) -> String {
    if keys.is_empty() {
        return CSV_HEADER.to_string();
    }
    let mut cols: Vec<String> = CSV_HEADER.split(',').map(str::to_string).collect();
    let extra = keys.iter().map(|k| k.name());
    cols.splice(LEAD_COLUMNS..LEAD_COLUMNS, extra);
    cols.join(",")
}

/// The setting keys of a `candidates.csv` header, `None` when it is not one [`csv_header`]
/// writes.
pub fn header_keys(line: &str) -> Option<Vec<SettingKey>> {
    let cols: Vec<&str> = line.split(',').collect();
    let base = CSV_HEADER.split(',').count();
    if cols.len() < base || cols.len() - base > crate::scenario::setting::MAX_SETTINGS {
        return None;
    }
    let n = cols.len() - base;
    let keys: Option<Vec<SettingKey>> = cols[LEAD_COLUMNS..LEAD_COLUMNS + n]
        .iter()
        .map(|c| SettingKey::parse(c).ok())
        .collect();
    let keys = keys?;
    (csv_header(&keys) == line).then_some(keys)
}

/// What makes two sweep runs the same sweep (checked by `--resume` and `merge`).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSettings {
    pub seed: u64,
    /// Candidates of the whole sweep (all shards).
    pub candidates: u64,
    pub fields: u64,
    pub field_spec: FieldSpec,
    pub sampler: SamplerSpec,
    pub c1: f64,
    pub c2: f64,
}

/// A 64-bit FNV-1a hash of everything in the scenario that changes an episode.
pub fn scenario_hash(sc: &Scenario) -> String {
    let mut text = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}",
        sc.sim,
        sc.phys,
        sc.controller,
        sc.graph.rows(),
        sc.uavs
    );
    // Only a disturbed scenario hashes its disturbances: undisturbed hashes stay as they were.
    if !sc.disturbance.is_off() {
        text.push_str(&format!("|{:?}", sc.disturbance));
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl SweepSettings {
    /// docs/model.md section 5 defaults: the standard field generator, uniform (wp, wv) in
    /// [0.5, 5) x [0.5, 10) with wc = 0.5, c1 = 0.5, c2 = 0.1.
    pub fn paper(seed: u64, candidates: u64, fields: u64) -> Self {
        Self {
            seed,
            candidates,
            fields,
            field_spec: FieldSpec::standard(),
            sampler: SamplerSpec::default(),
            c1: 0.5,
            c2: 0.1,
        }
    }

    /// The settings as JSON ([`crate::output::sweep::SettingsDoc`]), normalised through one
    /// print/parse so that a value read back from a file compares equal to a freshly built one.
    pub fn to_json(&self, sc: &Scenario) -> Value {
        let doc = crate::output::sweep::SettingsDoc::new(self, sc);
        normalise(&serde_json::to_value(doc).expect("json"))
    }
}

/// The top-level keys of `want` whose value `have` lacks or differs in, with `want`'s value
/// (what a `--resume` refusal names).
pub fn differing_keys<'a>(
    want: &'a Value,
    have: &'a Value,
) -> impl Iterator<Item = (&'a String, &'a Value)> + 'a {
    want.as_object()
        .into_iter()
        .flatten()
        .filter(move |(k, v)| have.get(k.as_str()) != Some(*v))
}

/// Print and parse once (see [`SweepSettings::to_json`]).
pub fn normalise(v: &Value) -> Value {
    serde_json::from_str(&v.to_string()).expect("json round trip")
}

fn fmt_f(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

/// One `candidates.csv` row (no newline).
pub fn csv_row(s: &CandidateStats) -> String {
    let w = s.weights;
    let mut cols = vec![s.id.to_string(), fmt_f(w.wp), fmt_f(w.wv), fmt_f(w.wc)];
    cols.extend(s.settings.iter().map(|(_, x)| fmt_f(x)));
    cols.extend([
        s.episodes.to_string(),
        s.arrived.to_string(),
        s.collided.to_string(),
        s.timeout.to_string(),
        s.trapped.to_string(),
        s.numeric_fault.to_string(),
        fmt_f(s.success_rate()),
        fmt_f(s.collision_rate()),
        fmt_f(s.timeout_rate()),
        fmt_f(s.mean_reward),
        fmt_f(s.mean_reward_success),
        fmt_f(s.mean_tf),
        fmt_f(s.worst_tf),
        fmt_f(s.mean_formation_error),
        fmt_f(s.mean_max_spacing_change),
        s.uav_steps.to_string(),
        fmt_f(s.mean_control_effort),
    ]);
    cols.join(",")
}

/// Parses a row written by [`csv_row`] for a sweep that varies `keys` besides the weights.
pub fn parse_csv_row(
    line: &str,
    keys: &[SettingKey],
) -> std::result::Result<CandidateStats, String> {
    let all: Vec<&str> = line.split(',').collect();
    let want = CSV_HEADER.split(',').count() + keys.len();
    if all.len() != want {
        return Err(format!("expected {want} columns, found {}", all.len()));
    }
    let mut settings = Settings::default();
    for (q, &k) in keys.iter().enumerate() {
        let t = all[LEAD_COLUMNS + q];
        let x = t.parse::<f64>().map_err(|_| {
            format!(
                "column {} ({k}) is not a number: `{t}`",
                LEAD_COLUMNS + q + 1
            )
        })?;
        settings.push(k, x);
    }
    // The statistics columns at their places in [`CSV_HEADER`].
    let mut c: Vec<&str> = all[..LEAD_COLUMNS].to_vec();
    c.extend(&all[LEAD_COLUMNS + keys.len()..]);
    let f = |i: usize| -> std::result::Result<f64, String> {
        if c[i].is_empty() {
            Ok(f64::NAN)
        } else {
            c[i].parse::<f64>()
                .map_err(|_| format!("column {} is not a number: `{}`", i + 1, c[i]))
        }
    };
    let u = |i: usize| -> std::result::Result<u64, String> {
        c[i].parse::<u64>()
            .map_err(|_| format!("column {} is not a count: `{}`", i + 1, c[i]))
    };
    Ok(CandidateStats {
        id: u(0)?,
        weights: Weights {
            wp: f(1)?,
            wv: f(2)?,
            wc: f(3)?,
        },
        settings,
        episodes: u(4)? as u32,
        arrived: u(5)? as u32,
        collided: u(6)? as u32,
        timeout: u(7)? as u32,
        trapped: u(8)? as u32,
        numeric_fault: u(9)? as u32,
        mean_reward: f(13)?,
        mean_reward_success: f(14)?,
        mean_tf: f(15)?,
        worst_tf: f(16)?,
        mean_formation_error: f(17)?,
        mean_max_spacing_change: f(18)?,
        uav_steps: u(19)?,
        mean_control_effort: f(20)?,
    })
}

/// Checks that a row read back from `candidates.csv` is one this sweep could have written for
/// candidate `expected`: the same id and weights (bit for bit, both follow from (seed, id)),
/// `fields` episodes split into outcome counts that add up, the success means present exactly
/// when something arrived, the paper-strict Reward consistent with them, and the text in the
/// canonical form [`csv_row`] writes (so the rate columns match the counts). `line` is the raw
/// text of the row, `row` what [`parse_csv_row`] made of it.
pub fn check_row(
    line: &str,
    row: &CandidateStats,
    expected: &Candidate,
    fields: u64,
) -> std::result::Result<(), String> {
    if row.id != expected.id {
        return Err(format!(
            "it is candidate {}, expected candidate {}",
            row.id, expected.id
        ));
    }
    let (w, e) = (row.weights, expected.weights);
    if [w.wp, w.wv, w.wc].map(f64::to_bits) != [e.wp, e.wv, e.wc].map(f64::to_bits) {
        return Err(format!(
            "candidate {} has weights ({}, {}, {}), but this sweep's seed gives ({}, {}, {})",
            row.id,
            fmt_f(w.wp),
            fmt_f(w.wv),
            fmt_f(w.wc),
            e.wp,
            e.wv,
            e.wc
        ));
    }
    let bits = |s: &Settings| -> Vec<(SettingKey, u64)> {
        s.iter().map(|(k, x)| (k, x.to_bits())).collect()
    };
    if bits(&row.settings) != bits(&expected.settings) {
        let show = |s: &Settings| -> String {
            s.iter()
                .map(|(k, x)| format!("{k} = {x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        return Err(format!(
            "candidate {} has settings ({}), but this sweep's seed gives ({})",
            row.id,
            show(&row.settings),
            show(&expected.settings)
        ));
    }
    if row.episodes as u64 != fields {
        return Err(format!(
            "candidate {} has {} episodes, the sweep has {fields} fields",
            row.id, row.episodes
        ));
    }
    let outcomes = [
        row.arrived,
        row.collided,
        row.timeout,
        row.trapped,
        row.numeric_fault,
    ]
    .iter()
    .map(|&k| k as u64)
    .sum::<u64>();
    if outcomes != fields {
        return Err(format!(
            "candidate {}: the outcome counts add up to {outcomes}, not to its {fields} episodes",
            row.id
        ));
    }
    let means = [
        ("mean_reward_success", row.mean_reward_success),
        ("mean_tf", row.mean_tf),
        ("worst_tf", row.worst_tf),
        ("mean_formation_error", row.mean_formation_error),
        ("mean_max_spacing_change", row.mean_max_spacing_change),
        ("mean_control_effort", row.mean_control_effort),
    ];
    for (name, x) in means {
        // An arrival at t = 0 gives a Reward of -inf, so the Reward mean may be -inf; an f32
        // effort sum may overflow to +inf; every other mean of arrived episodes is a finite
        // number >= 0.
        let ok = if row.arrived == 0 {
            x.is_nan()
        } else if name == "mean_reward_success" {
            !x.is_nan() && x != f64::INFINITY
        } else if name == "mean_control_effort" {
            x >= 0.0
        } else {
            x.is_finite() && x >= 0.0
        };
        if !ok {
            return Err(format!(
                "candidate {}: {name} = `{}` is not possible with {} arrivals",
                row.id,
                fmt_f(x),
                row.arrived
            ));
        }
    }
    let strict = if row.arrived as u64 == fields {
        row.mean_reward_success
    } else {
        f64::NEG_INFINITY
    };
    if row.mean_reward.to_bits() != strict.to_bits() {
        return Err(format!(
            "candidate {}: mean_reward = `{}` does not follow from its arrivals and mean_reward_success",
            row.id,
            fmt_f(row.mean_reward)
        ));
    }
    if csv_row(row) != line {
        return Err(format!(
            "candidate {}: the row is not as a sweep writes it (the rates do not match the counts, or a number was reformatted)",
            row.id
        ));
    }
    Ok(())
}

/// The complete rows of a `candidates.csv` and the byte length they occupy (a torn last line
/// from a killed run is not counted, so the caller can truncate it away).
#[derive(Default)]
pub struct CsvContents {
    /// The varied settings its header names.
    pub keys: Vec<SettingKey>,
    pub rows: Vec<CandidateStats>,
    /// The raw text of each row, without newline.
    pub lines: Vec<String>,
    pub complete_len: u64,
}

pub fn read_csv(path: &Path) -> Result<CsvContents> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    let mut pos = 0usize;
    let mut first = true;
    let mut keys = Vec::new();
    for piece in text.split_inclusive('\n') {
        if !piece.ends_with('\n') {
            break; // torn line
        }
        let line = &piece[..piece.len() - 1];
        if first {
            keys = header_keys(line).ok_or_else(|| {
                if header_keys(&format!("{line},mean_control_effort")).is_some() {
                    Error::io(path, "written by an older swarmfield (no mean_control_effort column): rerun that sweep to resume or merge it")
                } else {
                    Error::io(path, "not a swarmfield candidates.csv (header differs)")
                }
            })?;
            first = false;
        } else {
            let row = parse_csv_row(line, &keys)
                .map_err(|e| Error::io(path, format!("line {}: {e}", lines.len() + 2)))?;
            rows.push(row);
            lines.push(line.to_string());
        }
        pos += piece.len();
    }
    if first {
        pos = 0;
    }
    Ok(CsvContents {
        keys,
        rows,
        lines,
        complete_len: pos as u64,
    })
}

/// An append-only `candidates.csv`: rows queue until [`CsvWriter::flush`], which makes them
/// durable (called after every chunk of whole candidates).
pub struct CsvWriter {
    log: crate::output::rundir::Appender,
}

impl CsvWriter {
    /// A fresh file with the header of the paper's search ([`CSV_HEADER`]).
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_with(path, CSV_HEADER)
    }

    /// A fresh file with `header`.
    pub fn create_with(path: &Path, header: &str) -> Result<Self> {
        Self::append(path, 0, header)
    }

    /// Opens the file (created when missing), cuts it to `len` bytes (dropping a torn line) and
    /// appends; `header` starts a file that had none.
    pub fn append(path: &Path, len: u64, header: &str) -> Result<Self> {
        let mut w = Self {
            log: crate::output::rundir::Appender::resume(path, len)?,
        };
        if len == 0 {
            w.line(header)?;
            w.flush()?;
        }
        Ok(w)
    }

    pub fn line(&mut self, s: &str) -> Result<()> {
        self.log.line(s);
        Ok(())
    }

    /// Writes and fsyncs the queued rows.
    pub fn flush(&mut self) -> Result<()> {
        self.log.commit()
    }
}

/// The `fields.json` document.
/// One field per line, so that thousands of fields stay readable.
pub fn fields_json(spec: &FieldSpec, seed: u64, fields: &[Field]) -> String {
    let mut o = format!(
        "{{\n  \"version\": {FIELDS_VERSION},\n  \"seed\": {seed},\n  \"spec\": {},\n  \"fields\": [\n",
        serde_json::to_string(spec).expect("json")
    );
    for (q, f) in fields.iter().enumerate() {
        let sep = if q + 1 < fields.len() { "," } else { "" };
        o += &format!("    {}{sep}\n", serde_json::to_string(f).expect("json"));
    }
    o + "  ]\n}\n"
}

/// Writes `best.toml` for the winner `s`.
pub fn write_best(
    dir: &Path,
    s: &CandidateStats,
    settings: &SweepSettings,
    scope: &str,
) -> Result<()> {
    let score = |x: f64| {
        if x.is_finite() {
            format!("{x:.4}")
        } else {
            "-inf".into()
        }
    };
    let note = format!(
        "swarmfield sweep seed {} ({scope}): candidate {} of {}, success {}/{} fields, mean Reward {} over the successful episodes, paper-strict {} (c1 = {}, c2 = {})",
        settings.seed,
        s.id,
        settings.candidates,
        s.arrived,
        s.episodes,
        score(s.mean_reward_success),
        score(s.mean_reward),
        settings.c1,
        settings.c2
    );
    let set: Vec<(String, f64)> = s.settings.iter().map(|(k, x)| (k.name(), x)).collect();
    crate::output::weights::save(&dir.join(BEST_TOML), &s.weights, &set, Some(&note))
}

pub const PARETO_CSV: &str = "pareto.csv";

/// Writes `pareto.csv`: the `candidates.csv` rows (same header) of the non-dominated
/// candidates `front` (indices into `stats`, ascending).
pub fn write_pareto(
    dir: &Path,
    keys: &[SettingKey],
    stats: &[CandidateStats],
    front: &[usize],
) -> Result<()> {
    let mut text = csv_header(keys) + "\n";
    for &i in front {
        text += &csv_row(&stats[i]);
        text.push('\n');
    }
    write_file(&dir.join(PARETO_CSV), &text)
}

/// Writes a whole file atomically ([`crate::output::rundir::write_atomic`]), naming it in the
/// error.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    crate::output::rundir::write_bytes(path, text.as_bytes())
}

/// Reads and parses `sweep.json`.
pub fn read_sweep_json(dir: &Path) -> Result<Value> {
    let p = dir.join(SWEEP_JSON);
    let text =
        std::fs::read_to_string(&p).map_err(|e| Error::io(&p, format!("cannot read: {e}")))?;
    serde_json::from_str(&text).map_err(|e| Error::io(&p, format!("not a sweep.json: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_bit_for_bit() {
        let s = CandidateStats {
            id: 17,
            weights: Weights {
                wp: 1.0 / 3.0,
                wv: 9.87654321,
                wc: 0.5,
            },
            settings: Settings::default(),
            episodes: 8,
            arrived: 7,
            collided: 1,
            timeout: 0,
            trapped: 0,
            numeric_fault: 0,
            mean_reward: f64::NEG_INFINITY,
            mean_reward_success: -2.123456789012345,
            mean_tf: 21.7,
            worst_tf: 25.0,
            mean_formation_error: 0.1 + 0.2,
            mean_max_spacing_change: f64::NAN,
            uav_steps: 123456,
            mean_control_effort: 98.765,
        };
        let line = csv_row(&s);
        let back = parse_csv_row(&line, &[]).unwrap();
        assert_eq!(csv_row(&back), line);
        assert_eq!(back.weights.wp.to_bits(), s.weights.wp.to_bits());
        assert_eq!(back.mean_reward, f64::NEG_INFINITY);
        assert!(back.mean_max_spacing_change.is_nan());
        assert_eq!(back.mean_control_effort, 98.765);
        assert_eq!(line.split(',').count(), CSV_HEADER.split(',').count());
    }

    #[test]
    fn a_file_without_the_effort_column_is_named_as_older() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join(CANDIDATES_CSV);
        let old = CSV_HEADER.strip_suffix(",mean_control_effort").unwrap();
        write_file(&p, &format!("{old}\n")).unwrap();
        let e = read_csv(&p).err().unwrap().to_string();
        assert!(e.contains("older swarmfield") && !e.contains('\n'), "{e}");
        write_file(&p, "id,nope\n").unwrap();
        let e = read_csv(&p).err().unwrap().to_string();
        assert!(e.contains("header differs"), "{e}");
    }
}
