//! `swarmfield merge`: shard directories of one sweep -> the output a single run would have
//! written. `candidates.csv` rows are checked to belong to the sweep and copied verbatim in id
//! order, `fields.json` is checked to be identical in every shard and copied, `best.toml` comes
//! from the ranking of all rows; `sweep.json` sums the shards' wall times and UAV-steps.

use crate::error::{Error, Result};
use crate::output::sweep::{SettingsDoc, SweepDoc};
use crate::output::tunedir::{
    self as files, write_choice, Choice, Chosen, CsvWriter, CANDIDATES_CSV, FIELDS_JSON, SWEEP_JSON,
};
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::settings::SweepSettings;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// What a merge produced.
#[derive(Debug, Clone)]
pub struct MergeReport {
    pub stats: Vec<CandidateStats>,
    pub shards: usize,
    pub seed: u64,
    pub fields: u64,
    pub backends: Vec<String>,
    pub wall_s: f64,
    pub uav_steps: u64,
    /// The sweep's settings (every shard's).
    pub settings: SweepSettings,
    /// The `--objectives`/`--pick` outcome.
    pub chosen: Chosen,
    /// The files written, in order.
    pub written: Vec<PathBuf>,
}

/// Merges `dirs` into `out`. Every directory must be a complete run of the same sweep and
/// together they must cover every candidate exactly once, with every row one that sweep could
/// have written ([`files::check_row`]). `out` must not be one of `dirs`, and a sweep already in
/// `out` is replaced only with `force`. `choice` picks `best.toml` and writes `pareto.csv` as
/// the sweep's `--objectives`/`--pick` do, so a merge of shards writes what a single run does.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    top: usize,
    force: bool,
    choice: &Choice,
) -> Result<MergeReport> {
    if dirs.is_empty() {
        return Err(Error::Usage(
            "merge: give at least one shard directory".into(),
        ));
    }
    check_out(dirs, out, force)?;
    let mut settings_json: Option<(Value, PathBuf)> = None;
    let mut fields_text: Option<(String, PathBuf)> = None;
    // (row, its text, its file, its line number)
    let mut rows: Vec<(CandidateStats, String, PathBuf, usize)> = Vec::new();
    let mut backends: Vec<String> = Vec::new();
    let mut wall_s = 0.0;
    let mut rejected = None;
    for d in dirs {
        let doc = files::read_sweep_json(d)?;
        let sj = d.join(SWEEP_JSON);
        if doc["complete"] != Value::Bool(true) {
            return Err(Error::Usage(format!(
                "merge: {} is not a finished sweep ({} has complete = false); finish it with `sweep ... --resume --out {}`",
                d.display(),
                sj.display(),
                d.display()
            )));
        }
        let s = files::normalise(&doc["settings"]);
        match &settings_json {
            None => settings_json = Some((s, d.clone())),
            Some((first, p)) if *first != s => {
                return Err(Error::Usage(format!(
                    "merge: {} and {} are different sweeps (settings in sweep.json differ: seed, counts, ranges, scenario or c1/c2)",
                    p.display(),
                    d.display()
                )))
            }
            _ => {}
        }
        let fp = d.join(FIELDS_JSON);
        let ft = std::fs::read_to_string(&fp)
            .map_err(|e| Error::io(&fp, format!("cannot read: {e}")))?;
        match &fields_text {
            None => fields_text = Some((ft, d.clone())),
            Some((first, p)) if *first != ft => {
                return Err(Error::Usage(format!(
                    "merge: fields.json of {} and {} differ",
                    p.display(),
                    d.display()
                )))
            }
            _ => {}
        }
        let b = doc["backend"].as_str().unwrap_or("?").to_string();
        if !backends.contains(&b) {
            backends.push(b);
        }
        wall_s += doc["wall_s"].as_f64().unwrap_or(0.0);
        rejected = rejected.or(doc["rejected"].as_u64());
        let csv = files::read_csv(&d.join(CANDIDATES_CSV))?;
        rows.extend(
            csv.rows
                .into_iter()
                .zip(csv.lines)
                .enumerate()
                .map(|(q, (s, l))| (s, l, d.join(CANDIDATES_CSV), q + 2)),
        );
    }
    let (settings_v, first_dir) = settings_json.expect("at least one dir");
    let settings_doc: SettingsDoc = serde_json::from_value(settings_v).map_err(|e| {
        Error::io(
            first_dir.join(SWEEP_JSON),
            format!("settings missing or malformed: {e}"),
        )
    })?;
    let settings = settings_doc.sweep_settings();
    let bad_settings = |e: crate::tune::sampler::SamplerError| {
        Error::io(
            first_dir.join(SWEEP_JSON),
            format!("settings do not give candidates: {e}"),
        )
    };
    let mut cand = settings
        .sampler
        .candidates(settings.seed, settings.candidates)
        .map_err(bad_settings)?;
    // Rows in id order, so the candidate stream only moves forward.
    rows.sort_by_key(|r| r.0.id);
    for (s, line, path, n) in &rows {
        let checked = if s.id >= settings.candidates {
            Err(format!(
                "candidate {} is outside the sweep's {} candidates",
                s.id, settings.candidates
            ))
        } else {
            if cand.next_id() > s.id {
                // A duplicate id: drawn again from a fresh stream; the duplicate check below names it.
                cand = settings
                    .sampler
                    .candidates(settings.seed, settings.candidates)
                    .map_err(bad_settings)?;
            }
            cand.skip_to(s.id).map_err(bad_settings)?;
            match cand.draw().map_err(bad_settings)? {
                Some(c) => files::check_row(line, s, &c, settings.fields),
                None => Err(format!("candidate {} could not be drawn", s.id)),
            }
        };
        checked.map_err(|e| {
            Error::Usage(format!(
                "merge: {} line {n} does not belong to this sweep: {e}",
                path.display()
            ))
        })?;
    }
    for (q, w) in rows.windows(2).enumerate() {
        if w[0].0.id == w[1].0.id {
            return Err(Error::Usage(format!(
                "merge: candidate {} appears twice (the same shard given twice?) [row {q}]",
                w[0].0.id
            )));
        }
    }
    let have: Vec<u64> = rows.iter().map(|r| r.0.id).collect();
    if have.len() as u64 != settings.candidates
        || have.iter().enumerate().any(|(i, &id)| id != i as u64)
    {
        let missing = (0..settings.candidates).find(|id| have.binary_search(id).is_err());
        return Err(Error::Usage(format!(
            "merge: the directories hold {} of {} candidates{}; give every shard",
            have.len(),
            settings.candidates,
            missing
                .map(|m| format!(" (candidate {m} is missing)"))
                .unwrap_or_default()
        )));
    }

    crate::output::ensure_dir(out)?;
    let header = files::csv_header(&settings.sampler.setting_keys());
    let mut w = CsvWriter::create_with(&out.join(CANDIDATES_CSV), &header)?;
    for (_, line, _, _) in &rows {
        w.line(line)?;
    }
    w.flush()?;
    files::write_file(
        &out.join(FIELDS_JSON),
        &fields_text.expect("at least one dir").0,
    )?;
    // The shards flew one scenario (their settings hash it); the first one's resolved file is
    // the merge's.
    let mut written = vec![out.join(CANDIDATES_CSV), out.join(FIELDS_JSON)];
    let resolved = dirs[0].join(crate::output::files::RESOLVED_SCENARIO);
    if let Ok(text) = crate::scenario::source::read_input(&resolved) {
        let to = out.join(crate::output::files::RESOLVED_SCENARIO);
        files::write_file(&to, &text)?;
        written.push(to);
    }
    let stats: Vec<CandidateStats> = rows.into_iter().map(|r| r.0).collect();
    let chosen = write_choice(
        out,
        &settings,
        &stats,
        choice,
        ranking(&stats).first().copied(),
        "best of all candidates",
        "all candidates",
    )?;
    written.extend(chosen.written.iter().cloned());
    written.push(out.join(SWEEP_JSON));
    let uav_steps: u64 = stats.iter().map(|s| s.uav_steps).sum();
    let report = MergeReport {
        stats,
        shards: dirs.len(),
        seed: settings.seed,
        fields: settings.fields,
        backends,
        wall_s,
        uav_steps,
        settings,
        chosen,
        written,
    };
    let doc = SweepDoc::of_merge(&report, settings_doc, rejected, dirs, top);
    files::write_file(
        &out.join(SWEEP_JSON),
        &(serde_json::to_string_pretty(&doc).expect("json") + "\n"),
    )?;
    Ok(report)
}

/// `--out` of a merge: never one of the inputs (they would be overwritten while being read),
/// and a directory that already holds a sweep only with `force` (as `sweep` asks).
fn check_out(dirs: &[PathBuf], out: &Path, force: bool) -> Result<()> {
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    };
    if let Some(d) = dirs.iter().find(|d| same(d, out)) {
        return Err(Error::Usage(format!(
            "merge: --out {} is one of the shard directories ({}); choose another --out",
            out.display(),
            d.display()
        )));
    }
    let holds = [CANDIDATES_CSV, SWEEP_JSON, FIELDS_JSON]
        .iter()
        .any(|f| out.join(f).exists());
    if holds && !force {
        return Err(Error::Usage(format!(
            "merge: {} already holds a sweep; overwrite it with --force, or choose another --out",
            out.display()
        )));
    }
    Ok(())
}
