//! One recorded episode of a tuning run directory read back (`run --from DIR --candidate ID
//! --field K`): the scenario the run flew (`scenario.resolved.toml`, checked against the hash in
//! its settings), the candidate's weights and settings from its `candidates.csv` row (written
//! in shortest round-trip form, so exact), the field regenerated from the run's seed and
//! generator, and what the run recorded of it: a search's `episodes.bin` holds the episode's
//! own 48-byte record, a random search only the candidate's row over all its fields.

use crate::error::{Error, Result};
use crate::output::files::RESOLVED_SCENARIO;
use crate::output::sweep::SettingsDoc;
use crate::output::tunedir::{
    csv_row, normalise, read_csv, read_log, settings_json, CANDIDATES_CSV, EPISODES_LOG,
    SEARCH_JSON, SWEEP_JSON,
};
use crate::scenario::fields::Field;
use crate::scenario::Scenario;
use crate::tune::evaluate::{Candidate, EpisodeResult};
use crate::tune::settings::{scenario_hash, SweepSettings};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// What a run directory recorded of one episode.
#[derive(Debug, Clone)]
pub struct RecordedEpisode {
    pub dir: PathBuf,
    /// `sweep` (random search), `halving search`, `cmaes search`.
    pub study: String,
    /// The scenario the run flew.
    pub scenario: Scenario,
    pub settings: SweepSettings,
    pub candidate: Candidate,
    /// The field of the episode.
    pub field: Field,
    /// Every field the candidate was flown on, in the order its row sums them.
    pub fields: Vec<Field>,
    /// The candidate's `candidates.csv` row (no newline).
    pub row: String,
    /// The episode's own record (`episodes.bin` of a search); `None` for a random search.
    pub record: Option<EpisodeResult>,
}

/// How a re-flown episode compares with what the run recorded.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// The episode's 48-byte record equals the re-flown one.
    Record { equal: bool },
    /// The candidate re-flown on all its `fields` gives its recorded row, text for text.
    Row {
        equal: bool,
        fields: usize,
        reflown: String,
    },
}

impl Check {
    pub fn equal(&self) -> bool {
        match self {
            Check::Record { equal } | Check::Row { equal, .. } => *equal,
        }
    }
}

/// `ids` as inclusive ranges, `0..15` or `0..3, 8..9` (the first few).
fn ranges(ids: &[u64]) -> String {
    let mut v = ids.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            v[i].to_string()
        } else {
            format!("{}..{}", v[i], v[j])
        });
        i = j + 1;
    }
    if out.is_empty() {
        return "none".into();
    }
    if out.len() > 6 {
        let n = out.len();
        out.truncate(5);
        out.push(format!("... ({n} ranges)"));
    }
    out.join(", ")
}

fn read_json(path: &Path) -> Result<Value> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::io(path, format!("not a swarmfield document: {e}")))
}

/// Reads episode (`candidate`, `field`, `repeat`) of the run in `dir`. Every bad argument is a
/// usage error naming the flag and what the directory allows.
pub fn recorded_episode(
    dir: &Path,
    candidate: u64,
    field: u64,
    repeat: u32,
) -> Result<RecordedEpisode> {
    let d = dir.display();
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "--from {d}: not a directory (give the --out directory of a sweep)"
        )));
    }
    let (doc_path, search) = if dir.join(SEARCH_JSON).exists() {
        (dir.join(SEARCH_JSON), true)
    } else if dir.join(SWEEP_JSON).exists() {
        (dir.join(SWEEP_JSON), false)
    } else if dir
        .join(crate::output::robustness::ROBUSTNESS_JSON)
        .exists()
    {
        return Err(Error::Usage(format!(
            "--from {d}: a robustness study records one row per cell, not per episode, so its episodes cannot be checked one by one; give the --out directory of a sweep"
        )));
    } else {
        return Err(Error::Usage(format!(
            "--from {d}: holds no {SWEEP_JSON} or {SEARCH_JSON} (give the --out directory of a sweep)"
        )));
    };
    let doc = read_json(&doc_path)?;
    let settings_doc: SettingsDoc = serde_json::from_value(doc["settings"].clone())
        .map_err(|e| Error::io(&doc_path, format!("its settings cannot be read: {e}")))?;
    let sc_path = dir.join(RESOLVED_SCENARIO);
    if !sc_path.exists() {
        return Err(Error::Usage(format!(
            "--from {d}: no {RESOLVED_SCENARIO} there (the scenario `swarmfield sweep --out` records)"
        )));
    }
    let sc = Scenario::load(&sc_path)?;
    if scenario_hash(&sc) != settings_doc.scenario_hash {
        return Err(Error::io(
            &sc_path,
            format!(
                "is not the scenario {} records (its hash differs)",
                doc_path.display()
            ),
        ));
    }
    let mut settings = settings_doc.sweep_settings();
    // The generator as the scenario file has it (TOML numbers are read exactly); the document's
    // copy must say the same.
    if let Some(spec) = &sc.random_field {
        settings.field_spec = spec.clone();
    }
    if settings_json(&settings, &sc) != normalise(&doc["settings"]) {
        return Err(Error::io(
            &sc_path,
            format!(
                "its random-field generator is not the one {} records",
                doc_path.display()
            ),
        ));
    }
    let study = if search {
        format!(
            "{} search",
            doc["strategy"]["name"].as_str().unwrap_or("unknown")
        )
    } else {
        "sweep".to_string()
    };
    if repeat != 0 {
        return Err(Error::Usage(format!(
            "--repeat {repeat}: a {study} flies each candidate once per field; the run directory has repeat 0 only"
        )));
    }
    let csv = read_csv(&dir.join(CANDIDATES_CSV))?;
    let ids: Vec<u64> = csv.rows.iter().map(|r| r.id).collect();
    let Some(q) = csv.rows.iter().position(|r| r.id == candidate) else {
        return Err(Error::Usage(format!(
            "--candidate {candidate}: the run directory has candidates {}",
            ranges(&ids)
        )));
    };
    let row = &csv.rows[q];
    let cand = Candidate {
        id: row.id,
        weights: row.weights,
        settings: row.settings,
    };
    let all = crate::tune::sweep::sweep_fields(&sc, &settings)?;
    let (flown, record): (Vec<u64>, Option<EpisodeResult>) = if search {
        let log = read_log(&dir.join(EPISODES_LOG))?;
        let mine: Vec<_> = log.iter().filter(|r| r.id as u64 == candidate).collect();
        (
            mine.iter().map(|r| r.field as u64).collect(),
            mine.iter()
                .find(|r| r.field as u64 == field)
                .map(|r| r.result),
        )
    } else {
        ((0..settings.fields).collect(), None)
    };
    if field >= settings.fields {
        return Err(Error::Usage(format!(
            "--field {field}: the run directory has fields {}",
            ranges(&(0..settings.fields).collect::<Vec<_>>())
        )));
    }
    if search && record.is_none() {
        return Err(Error::Usage(format!(
            "--field {field}: candidate {candidate} was flown on fields {} only",
            ranges(&flown)
        )));
    }
    Ok(RecordedEpisode {
        dir: dir.to_path_buf(),
        study,
        field: all[field as usize].clone(),
        fields: flown.iter().map(|&k| all[k as usize].clone()).collect(),
        scenario: sc,
        settings,
        candidate: cand,
        row: csv.lines[q].clone(),
        record,
    })
}

impl RecordedEpisode {
    /// Compares the re-flown episode's record with what the run recorded: the episode's record
    /// itself, or (a random search) the candidate's row, re-flown on all its fields.
    pub fn check(&self, reflown: &EpisodeResult) -> Check {
        match &self.record {
            Some(r) => Check::Record {
                equal: bytemuck::bytes_of(r) == bytemuck::bytes_of(reflown),
            },
            None => {
                let (results, s) = crate::study::refly::candidate_stats(
                    &self.scenario,
                    &self.candidate,
                    &self.fields,
                    self.settings.c1,
                    self.settings.c2,
                );
                let line = csv_row(&s);
                // The traced flight must also be the one the row sums (same path, observer
                // aside).
                let same = results
                    .iter()
                    .zip(&self.fields)
                    .find(|(_, f)| f.index == self.field.index)
                    .is_some_and(|(r, _)| bytemuck::bytes_of(r) == bytemuck::bytes_of(reflown));
                Check::Row {
                    equal: line == self.row && same,
                    fields: self.fields.len(),
                    reflown: line,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn ranges_are_inclusive_runs() {
        assert_eq!(super::ranges(&[3, 0, 1, 2, 7, 9, 8]), "0..3, 7..9");
        assert_eq!(super::ranges(&[5]), "5");
        assert_eq!(super::ranges(&[]), "none");
    }
}
