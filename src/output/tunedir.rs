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
//! - `pareto.csv` (with `--objectives`): the non-dominated rows.
//! - a search's `search.json`, `episodes.bin` (its resume log), `rounds.csv` or
//!   `generations.csv`.
//!
//! [`SweepDir`] and [`SearchDir`] are the run directory of the random search and of the other
//! strategies: the stores ([`SweepStore`], [`SearchStore`]) the tuner hands its rows to. They
//! check a resume once (settings, shard, format version, every row, the backend family) and
//! write every file atomically or as fsynced appends.

use crate::error::{Error, Result};
use crate::model::Weights;
use crate::output::rundir::{resumed_backend, Appender, Mode};
use crate::output::search::{SearchBestDoc, SearchDoc};
use crate::output::sweep::{SettingsDoc, ShardDoc, SweepDoc};
use crate::scenario::fields::Field;
use crate::scenario::{FieldSpec, Scenario, SettingKey, Settings};
use crate::tune::evaluate::{Candidate, EpisodeResult};
use crate::tune::exec::Journal;
use crate::tune::pareto::{choose, Objective};
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::search::{LogRecord, SearchReport, SearchStore, Strategy, RECORD};
pub use crate::tune::settings::{scenario_hash, SweepSettings};
use crate::tune::sweep::{Resumed, Shard, SweepReport, SweepStore};
use serde_json::{json, Value};
use std::ops::Range;
use std::path::{Path, PathBuf};

pub const CANDIDATES_CSV: &str = "candidates.csv";
pub const FIELDS_JSON: &str = "fields.json";
pub const SWEEP_JSON: &str = "sweep.json";
pub const BEST_TOML: &str = "best.toml";
pub const EPISODES_LOG: &str = "episodes.bin";
pub const SEARCH_JSON: &str = "search.json";
pub const ROUNDS_CSV: &str = "rounds.csv";
pub const GENERATIONS_CSV: &str = "generations.csv";

/// Format version of `search.json`, and so of the `episodes.bin` beside it.
///
/// 2: the records carry the control effort (version 1's hold 0 in that word).
pub const SEARCH_VERSION: u32 = 2;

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

/// The settings as JSON ([`crate::output::sweep::SettingsDoc`]), normalised through one
/// print/parse so that a value read back from a file compares equal to a freshly built one.
pub fn settings_json(set: &SweepSettings, sc: &Scenario) -> Value {
    let doc = crate::output::sweep::SettingsDoc::new(set, sc);
    normalise(&serde_json::to_value(doc).expect("json"))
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

/// Print and parse once (see [`settings_json`]).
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
    log: Appender,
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
            log: Appender::resume(path, len)?,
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

/// Writes a whole file atomically ([`super::rundir::write_atomic`]), naming it in the
/// error.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    super::rundir::write_bytes(path, text.as_bytes())
}

/// Reads and parses `sweep.json`.
pub fn read_sweep_json(dir: &Path) -> Result<Value> {
    let p = dir.join(SWEEP_JSON);
    let text =
        std::fs::read_to_string(&p).map_err(|e| Error::io(&p, format!("cannot read: {e}")))?;
    serde_json::from_str(&text).map_err(|e| Error::io(&p, format!("not a sweep.json: {e}")))
}

/// `--objectives` and `--pick`: which candidates `pareto.csv` holds and which `best.toml` does.
#[derive(Debug, Clone, Default)]
pub struct Choice {
    /// Write `pareto.csv` of the candidates non-dominated by these.
    pub objectives: Option<Vec<Objective>>,
    /// With `objectives`: `best.toml` holds the Pareto candidate best by this, not the
    /// ranking's winner.
    pub pick: Option<Objective>,
}

/// What [`write_choice`] wrote.
#[derive(Debug, Clone, Default)]
pub struct Chosen {
    /// The Pareto set (indices into the stats), with `--objectives`.
    pub front: Option<Vec<usize>>,
    /// The candidate `best.toml` holds.
    pub best: Option<usize>,
    /// `--pick`'s objective when `best` is its choice.
    pub picked: Option<String>,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Writes a finished run's `pareto.csv` (with objectives) and `best.toml`: `--pick`'s Pareto
/// candidate where one is picked, else the run's own winner `winner` (`scope` says which that
/// is). `pareto_scope` names the set the Pareto front is of (in the `--pick` note).
pub fn write_choice(
    dir: &Path,
    set: &SweepSettings,
    stats: &[CandidateStats],
    choice: &Choice,
    winner: Option<usize>,
    scope: &str,
    pareto_scope: &str,
) -> Result<Chosen> {
    let mut out = Chosen::default();
    let (front, best) = choose(
        stats,
        choice.objectives.as_deref(),
        choice.pick.as_ref(),
        winner,
    );
    if let Some((b, picked)) = best {
        if picked {
            let label = choice.pick.as_ref().expect("picked").label();
            write_best(
                dir,
                &stats[b],
                set,
                &format!("--pick {label}: of the Pareto set of {pareto_scope}"),
            )?;
            out.picked = Some(label);
        } else {
            write_best(dir, &stats[b], set, scope)?;
        }
        out.best = Some(b);
    }
    if out.best.is_some() {
        out.written.push(dir.join(BEST_TOML));
    }
    if let Some(f) = &front {
        write_pareto(dir, &set.sampler.setting_keys(), stats, f)?;
        out.written.push(dir.join(PARETO_CSV));
    }
    out.front = front;
    Ok(out)
}

/// The run directory of a random search (`sweep --strategy random`).
pub struct SweepDir {
    dir: PathBuf,
    mode: Mode,
    /// Candidates `sweep.json` lists.
    top: usize,
    choice: Choice,
    csv: Option<CsvWriter>,
    csv_len: u64,
    /// What the finished sweep wrote, in order (the CLI lists them).
    pub written: Vec<PathBuf>,
    /// The `--objectives`/`--pick` outcome of a complete sweep.
    pub chosen: Chosen,
}

impl SweepDir {
    pub fn new(dir: &Path, mode: Mode, top: usize, choice: Choice) -> Self {
        Self {
            dir: dir.to_path_buf(),
            mode,
            top,
            choice,
            csv: None,
            csv_len: 0,
            written: Vec::new(),
            chosen: Chosen::default(),
        }
    }

    fn write_doc(&self, sc: &Scenario, report: &SweepReport) -> Result<()> {
        let doc = SweepDoc::of_sweep(sc, report, self.top);
        write_file(
            &self.dir.join(SWEEP_JSON),
            &(serde_json::to_string_pretty(&doc).expect("json") + "\n"),
        )
    }

    /// A resume: the sweep there checked against this one, row by row.
    fn resume(
        &self,
        sc: &Scenario,
        set: &SweepSettings,
        shard: Option<Shard>,
        backend_now: &str,
    ) -> Result<(Resumed, u64)> {
        let dir = &self.dir;
        let csv = dir.join(CANDIDATES_CSV);
        let doc = read_sweep_json(dir).map_err(|e| match e {
            Error::Io { path, msg } => Error::Io {
                path,
                msg: format!("{msg} (--resume needs the directory of an earlier sweep)"),
            },
            e => e,
        })?;
        let want = settings_json(set, sc);
        let have = normalise(&doc["settings"]);
        if have != want {
            let diff: Vec<String> = differing_keys(&want, &have)
                .map(|(k, v)| {
                    format!(
                        "{k} = {} there, {v} now",
                        have.get(k.as_str()).cloned().unwrap_or(Value::Null)
                    )
                })
                .collect();
            return Err(Error::Usage(format!(
                "--resume {}: the sweep there has other settings ({}); use the same flags or a new --out",
                dir.display(),
                diff.join("; ")
            )));
        }
        let shard_now = shard
            .map(|s| serde_json::to_value(ShardDoc::new(&s, set.candidates)).expect("json"))
            .unwrap_or(Value::Null);
        if normalise(&doc["shard"]) != shard_now {
            let was = match (
                doc["shard"]["index"].as_u64(),
                doc["shard"]["count"].as_u64(),
            ) {
                (Some(i), Some(n)) => format!("--shard {i}/{n}"),
                _ => "a run without --shard".into(),
            };
            let now = shard.map_or("without --shard".into(), |s| format!("with --shard {s}"));
            return Err(Error::Usage(format!(
                "--resume {}: the sweep there is {was}, this run is {now}; resume it with the same --shard",
                dir.display()
            )));
        }
        // The CSV is created after the first sweep.json, so a kill between the two leaves none.
        let contents = if csv.exists() {
            read_csv(&csv)?
        } else {
            CsvContents::default()
        };
        // Rows are checked against what this sweep would write; a row that does not belong
        // (another seed, an edited number) refuses the resume rather than being mixed in or
        // silently dropped: the user decides what to keep.
        let slice = shard.map_or(0..set.candidates, |s| s.range(set.candidates));
        let width = slice.end - slice.start;
        if contents.rows.len() as u64 > width {
            return Err(Error::io(
                &csv,
                format!(
                    "holds {} rows, but the sweep (slice) has {width} candidates",
                    contents.rows.len()
                ),
            ));
        }
        // The rows on disk are checked against the candidates drawn afresh from (seed, id).
        let mut cand = set
            .sampler
            .candidates(set.seed, set.candidates)
            .map_err(|e| Error::Usage(e.to_string()))?;
        cand.skip_to(slice.start)
            .map_err(|e| Error::Usage(e.to_string()))?;
        for (q, (row, line)) in contents.rows.iter().zip(&contents.lines).enumerate() {
            let expected = cand
                .draw()
                .map_err(|e| Error::Usage(e.to_string()))?
                .ok_or_else(|| Error::io(&csv, "holds more rows than the sweep has candidates"))?;
            check_row(line, row, &expected, set.fields).map_err(|e| {
                Error::io(
                    &csv,
                    format!(
                        "line {} (row {}) does not belong to this sweep: {e}; remove that line and the ones after it to re-evaluate them, or start again with --force",
                        q + 2,
                        q + 1
                    ),
                )
            })?;
        }
        let backend = resumed_backend(
            dir,
            doc["backend"].as_str().unwrap_or(""),
            backend_now,
            !contents.rows.is_empty(),
            self.mode.force_backend,
        )?;
        let wall_s = doc["wall_s"].as_f64().unwrap_or(0.0);
        Ok((
            Resumed {
                stats: contents.rows,
                wall_s,
                backend,
            },
            contents.complete_len,
        ))
    }
}

impl SweepStore for SweepDir {
    fn begin(
        &mut self,
        sc: &Scenario,
        set: &SweepSettings,
        shard: Option<Shard>,
        fields: &[Field],
        backend: &str,
    ) -> Result<Option<Resumed>> {
        let dir = &self.dir;
        crate::output::ensure_dir(dir)?;
        if self.mode.resume {
            let (r, len) = self.resume(sc, set, shard, backend)?;
            self.csv_len = len;
            return Ok(Some(r));
        }
        if dir.join(CANDIDATES_CSV).exists() && !self.mode.force {
            return Err(Error::Usage(format!(
                "{} already holds a sweep; continue it with --resume, overwrite it with --force, or choose another --out",
                dir.display()
            )));
        }
        // The old rows go first: a kill before the new sweep.json is written leaves no sweep
        // there rather than the old rows under the new settings.
        for f in [CANDIDATES_CSV, SWEEP_JSON, BEST_TOML, PARETO_CSV] {
            let _ = std::fs::remove_file(dir.join(f));
        }
        write_file(
            &dir.join(FIELDS_JSON),
            &fields_json(&set.field_spec, set.seed, fields),
        )?;
        Ok(None)
    }

    fn started(&mut self, sc: &Scenario, report: &SweepReport) -> Result<()> {
        self.write_doc(sc, report)?;
        let header = csv_header(&report.settings.sampler.setting_keys());
        self.csv = Some(CsvWriter::append(
            &self.dir.join(CANDIDATES_CSV),
            self.csv_len,
            &header,
        )?);
        Ok(())
    }

    fn rows(&mut self, rows: &[CandidateStats]) -> Result<()> {
        let w = self.csv.as_mut().expect("started opens the file");
        for s in rows {
            w.line(&csv_row(s))?;
        }
        w.flush()
    }

    fn end(&mut self, sc: &Scenario, report: &SweepReport) -> Result<()> {
        if report.complete {
            let (scope, pareto_scope) = match report.shard {
                Some(s) => (format!("best of shard {s}"), format!("shard {s}")),
                None => ("best of all candidates".into(), "all candidates".into()),
            };
            self.chosen = write_choice(
                &self.dir,
                &report.settings,
                &report.stats,
                &self.choice,
                ranking(&report.stats).first().copied(),
                &scope,
                &pareto_scope,
            )?;
        }
        self.write_doc(sc, report)?;
        let d = &self.dir;
        self.written = vec![d.join(CANDIDATES_CSV), d.join(FIELDS_JSON)];
        self.written.extend(self.chosen.written.iter().cloned());
        self.written.push(d.join(SWEEP_JSON));
        Ok(())
    }
}

/// Reads the whole records of `episodes.bin` and cuts off a torn last one.
pub fn read_log(path: &Path) -> Result<Vec<LogRecord>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    let whole = bytes.len() / RECORD * RECORD;
    Ok(bytes[..whole]
        .chunks_exact(RECORD)
        .map(bytemuck::pod_read_unaligned)
        .collect())
}

/// What a resume compares: the settings and the strategy.
fn search_key(sc: &Scenario, set: &SweepSettings, strategy: &Strategy) -> Value {
    normalise(&json!({
        "settings": settings_json(set, sc),
        "strategy": crate::output::search::StrategyDoc::from(strategy),
    }))
}

/// `search.json` before the search is complete.
fn started_doc(
    sc: &Scenario,
    set: &SweepSettings,
    strategy: &Strategy,
    backend: &str,
) -> SearchDoc {
    SearchDoc {
        backend: backend.to_string(),
        best: None,
        budget_episodes: None,
        candidates_evaluated: None,
        complete: false,
        settings: SettingsDoc::new(set, sc),
        strategy: strategy.into(),
        version: SEARCH_VERSION,
    }
}

/// The run directory of `sweep --strategy halving|cmaes`, and its episode log.
pub struct SearchDir {
    dir: PathBuf,
    mode: Mode,
    choice: Choice,
    /// Episodes of an earlier part, and how many a replay has taken.
    replay: Vec<LogRecord>,
    cursor: usize,
    log: Option<Appender>,
    /// What the finished search wrote, in order (the CLI lists them).
    pub written: Vec<PathBuf>,
    /// The `--objectives`/`--pick` outcome.
    pub chosen: Chosen,
}

impl SearchDir {
    pub fn new(dir: &Path, mode: Mode, choice: Choice) -> Self {
        Self {
            dir: dir.to_path_buf(),
            mode,
            choice,
            replay: Vec::new(),
            cursor: 0,
            log: None,
            written: Vec::new(),
            chosen: Chosen::default(),
        }
    }

    fn write_doc(&self, doc: &SearchDoc) -> Result<()> {
        write_file(
            &self.dir.join(SEARCH_JSON),
            &(serde_json::to_string_pretty(doc).expect("json") + "\n"),
        )
    }
}

impl Journal for SearchDir {
    fn replay(&mut self, cands: &[Candidate], fields: Range<usize>) -> Result<Vec<EpisodeResult>> {
        let k = fields.len();
        let mut out = Vec::new();
        let mut taken = 0;
        // Whole candidates whose records the log holds.
        for c in cands {
            if self.cursor + k > self.replay.len() {
                break;
            }
            for (q, rec) in self.replay[self.cursor..self.cursor + k].iter().enumerate() {
                let f = fields.start + q;
                if rec.id as u64 != c.id || rec.field as usize != f {
                    return Err(Error::Usage(format!(
                        "--resume: {EPISODES_LOG} holds candidate {} on field {} where this search flies candidate {} on field {f}; it belongs to another search: start again with --force",
                        rec.id, rec.field, c.id
                    )));
                }
                out.push(rec.result);
            }
            self.cursor += k;
            taken += 1;
        }
        if taken < cands.len() && self.cursor < self.replay.len() {
            // The log's tail is part of a candidate the strategy now flies afresh (a kill in the
            // middle of its chunk): cut the log back to the whole candidates replayed so far, so
            // the new records follow them in the order a replay reads.
            if let Some(log) = self.log.as_mut() {
                log.truncate((self.cursor * RECORD) as u64)?;
            }
            self.replay.truncate(self.cursor);
        }
        Ok(out)
    }

    fn record(
        &mut self,
        cands: &[Candidate],
        fields: Range<usize>,
        results: &[EpisodeResult],
    ) -> Result<()> {
        let k = fields.len();
        let log = self.log.as_mut().expect("begin opens the log");
        for (q, r) in results.iter().enumerate() {
            let rec = LogRecord {
                id: cands[q / k].id as u32,
                field: (fields.start + q % k) as u32,
                result: *r,
            };
            log.push(bytemuck::bytes_of(&rec));
        }
        // Durable at whole candidates: what a resume replays.
        log.commit()
    }
}

impl SearchStore for SearchDir {
    fn begin(
        &mut self,
        sc: &Scenario,
        set: &SweepSettings,
        strategy: &Strategy,
        fields: &[Field],
        backend_now: &str,
    ) -> Result<String> {
        let dir = self.dir.clone();
        crate::output::ensure_dir(&dir)?;
        let doc_path = dir.join(SEARCH_JSON);
        let log_path = dir.join(EPISODES_LOG);
        let want = search_key(sc, set, strategy);
        let backend = if self.mode.resume {
            let text = std::fs::read_to_string(&doc_path).map_err(|e| {
                Error::io(
                    &doc_path,
                    format!("cannot read: {e} (--resume needs the directory of an earlier search)"),
                )
            })?;
            let have: Value = serde_json::from_str(&text)
                .map_err(|e| Error::io(&doc_path, format!("not a search.json: {e}")))?;
            if have["version"] != json!(SEARCH_VERSION) {
                return Err(Error::Usage(format!(
                    "--resume {}: the search there was written by an older swarmfield (its {EPISODES_LOG} records hold no control effort); start again with --force or a new --out",
                    dir.display()
                )));
            }
            let have_backend = have["backend"].as_str().map(str::to_string);
            let have = json!({"settings": have["settings"], "strategy": have["strategy"]});
            if normalise(&have) != want {
                return Err(Error::Usage(format!(
                    "--resume {}: the search there has other settings or another strategy; use the same flags or a new --out",
                    dir.display()
                )));
            }
            self.replay = if log_path.exists() {
                read_log(&log_path)?
            } else {
                Vec::new()
            };
            resumed_backend(
                &dir,
                have_backend.as_deref().unwrap_or(""),
                backend_now,
                !self.replay.is_empty(),
                self.mode.force_backend,
            )?
        } else {
            let held = [CANDIDATES_CSV, SEARCH_JSON, EPISODES_LOG]
                .iter()
                .any(|f| dir.join(f).exists());
            if held && !self.mode.force {
                return Err(Error::Usage(format!(
                    "{} already holds a sweep; continue it with --resume, overwrite it with --force, or choose another --out",
                    dir.display()
                )));
            }
            // The old log and document go first, so a kill before the new ones are written
            // leaves no search there rather than the old episodes under the new settings.
            for f in [
                EPISODES_LOG,
                SEARCH_JSON,
                CANDIDATES_CSV,
                BEST_TOML,
                ROUNDS_CSV,
                GENERATIONS_CSV,
                PARETO_CSV,
            ] {
                let _ = std::fs::remove_file(dir.join(f));
            }
            write_file(
                &dir.join(FIELDS_JSON),
                &fields_json(&set.field_spec, set.seed, fields),
            )?;
            self.write_doc(&started_doc(sc, set, strategy, backend_now))?;
            Appender::create(&log_path)?;
            backend_now.to_string()
        };
        // Drop a torn record, then append (the log is created when a kill came before it).
        self.log = Some(Appender::resume(
            &log_path,
            (self.replay.len() * RECORD) as u64,
        )?);
        Ok(backend)
    }

    fn journal(&mut self) -> &mut dyn Journal {
        self
    }

    /// The files of a finished search: `candidates.csv`, `best.toml`, `rounds.csv` or
    /// `generations.csv`, `pareto.csv` with objectives, `search.json`.
    fn end(&mut self, sc: &Scenario, set: &SweepSettings, r: &SearchReport) -> Result<()> {
        let dir = self.dir.clone();
        let header = csv_header(&set.sampler.setting_keys());
        let mut w = CsvWriter::create_with(&dir.join(CANDIDATES_CSV), &header)?;
        for s in &r.stats {
            w.line(&csv_row(s))?;
        }
        w.flush()?;
        let scope = match r.strategy {
            Strategy::Halving { .. } => "halving: first of the last round",
            Strategy::Cmaes { .. } => "cmaes: best of all generations",
        };
        self.chosen = write_choice(
            &dir,
            set,
            &r.stats,
            &self.choice,
            r.best,
            scope,
            &format!("the {} search", r.strategy.name()),
        )?;
        let ids = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join(" ");
        let extra = match r.strategy {
            Strategy::Halving { .. } => {
                let mut t = String::from(
                    "round,first_field,end_field,candidates,survivors,ranked_ids,survivor_ids\n",
                );
                for (q, x) in r.rounds.iter().enumerate() {
                    t += &format!(
                        "{},{},{},{},{},{},{}\n",
                        q + 1,
                        x.block.start,
                        x.block.end,
                        x.ranked.len(),
                        x.survivors.len(),
                        ids(&x.ranked),
                        ids(&x.survivors)
                    );
                }
                write_file(&dir.join(ROUNDS_CSV), &t)?;
                ROUNDS_CSV
            }
            Strategy::Cmaes { .. } => {
                let dims = set.sampler.dims();
                let mut t = String::from("generation,sigma");
                for p in &dims {
                    t += &format!(",mean_{}", p.key);
                }
                t += ",best_id,best_so_far_id\n";
                for (g, x) in r.generations.iter().enumerate() {
                    t += &format!("{g},{}", x.sigma);
                    for m in &x.mean {
                        t += &format!(",{m}");
                    }
                    t += &format!(",{},{}\n", x.best, x.best_so_far);
                }
                write_file(&dir.join(GENERATIONS_CSV), &t)?;
                GENERATIONS_CSV
            }
        };
        let doc = SearchDoc {
            best: Some(r.best.map(|b| SearchBestDoc::new(&r.stats[b]))),
            budget_episodes: Some(r.budget_episodes),
            candidates_evaluated: Some(r.stats.len() as u64),
            complete: true,
            ..started_doc(sc, set, &r.strategy, &r.backend)
        };
        self.write_doc(&doc)?;
        self.written = vec![dir.join(CANDIDATES_CSV), dir.join(FIELDS_JSON)];
        self.written.extend(self.chosen.written.iter().cloned());
        self.written.push(dir.join(extra));
        self.written.push(dir.join(SEARCH_JSON));
        Ok(())
    }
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
