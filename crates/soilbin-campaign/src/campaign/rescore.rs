//! The finished trials' responses read again from their logs, with this build's definitions: when
//! a response's reading was wrong (the bed height's sliver columns before 2026-12-24, see
//! [`super::surface`]), the runs need not be repeated, only read. A trial whose logs are gone (a
//! record, [`super::archive`]) keeps what it recorded; one whose log segments are not all there, or
//! that a runner holds, is left alone. A result that changed says which build re-read it
//! ([`TrialResult::rescored_by`]); archiving it again replaces the record's result of the same run.

use super::plan::{write_atomically, Manifest};
use super::trial::{read_responses, read_result, segments, this_build, Reading, TrialResult};
use crate::error::PlanError;
use std::collections::BTreeMap;
use std::fs::{File, TryLockError};
use std::path::Path;

/// Each response's reading (as [`TrialResult::responses`]).
type Responses = BTreeMap<String, Reading>;

/// One response that read differently.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The trial's folder name.
    pub trial: String,
    /// The response.
    pub response: String,
    /// What the result held.
    pub was: Reading,
    /// What the logs give now.
    pub now: Reading,
}

/// What [`rescore`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rescored {
    /// Trials whose logs were read again.
    pub read: usize,
    /// Of those, trials whose result was rewritten.
    pub rewritten: usize,
    /// Every response that changed.
    pub changes: Vec<Change>,
    /// Finished trials without their logs (a record): kept as recorded.
    pub without_logs: usize,
    /// Finished trials whose log segments are not those their result was read from, or that
    /// another runner holds: left alone.
    pub left: Vec<String>,
}

impl Rescored {
    /// Lines for people: the changes, then the counts.
    pub fn report(&self) -> String {
        let show = |r: &Reading| match r {
            Ok(v) => format!("{v:.6e}"),
            Err(e) => format!("({e})"),
        };
        let mut out = String::new();
        for c in &self.changes {
            out += &format!(
                "trial {} {}: {} -> {}\n",
                c.trial,
                c.response,
                show(&c.was),
                show(&c.now)
            );
        }
        out += &format!(
            "{} trials read again from their logs, {} rewritten ({} responses changed); {} \
             without logs kept as recorded",
            self.read,
            self.rewritten,
            self.changes.len(),
            self.without_logs
        );
        if !self.left.is_empty() {
            out += &format!(
                "; left alone (logs not those of the result, or running): {}",
                self.left.join(", ")
            );
        }
        out + "\n"
    }
}

/// Reads every finished trial of the campaign in `dir` again from its logs.
pub fn rescore(dir: &Path) -> Result<Rescored, PlanError> {
    let m = Manifest::read(dir)?;
    let mut done = Rescored::default();
    for t in &m.trials {
        let tdir = dir.join("trials").join(&t.id);
        let Some(old) = read_result(&tdir) else {
            continue;
        };
        let segs = segments(&tdir);
        if segs.is_empty() {
            done.without_logs += 1;
            continue;
        }
        let names: Vec<String> = segs
            .iter()
            .filter_map(|s| s.file_name().map(|f| f.to_string_lossy().to_string()))
            .collect();
        let lock_path = tdir.join("lock");
        let io = |source| PlanError::Io {
            path: lock_path.clone(),
            source,
        };
        let lock = File::create(&lock_path).map_err(io)?;
        let free = match lock.try_lock() {
            Ok(()) => true,
            Err(TryLockError::WouldBlock) => false,
            Err(TryLockError::Error(e)) => return Err(io(e)),
        };
        if names != old.segments || !free {
            done.left.push(t.id.clone());
            continue;
        }
        let fresh = read_responses(dir, &tdir, &segs)?;
        let now = as_recorded(fresh.clone())?;
        done.read += 1;
        let changed: Vec<Change> = now
            .iter()
            .filter(|(name, v)| old.responses.get(*name) != Some(v))
            .map(|(name, v)| Change {
                trial: t.id.clone(),
                response: name.clone(),
                was: old
                    .responses
                    .get(name)
                    .cloned()
                    .unwrap_or_else(|| Err("not recorded".into())),
                now: v.clone(),
            })
            .collect();
        if changed.is_empty() {
            continue;
        }
        // the changed readings only: the others keep their recorded digits
        let mut responses = old.responses.clone();
        for (name, v) in fresh {
            if changed.iter().any(|c| c.response == name) {
                responses.insert(name, v);
            }
        }
        let new = TrialResult {
            responses,
            rescored_by: Some(this_build()),
            ..old
        };
        let json = serde_json::to_string_pretty(&new).map_err(|e| PlanError::Log(e.to_string()))?;
        write_atomically(&tdir.join("result.json"), json.as_bytes())?;
        done.rewritten += 1;
        done.changes.extend(changed);
    }
    Ok(done)
}

/// The responses as a result file holds them: through JSON and back, whose parse may differ from
/// the number written in its last bit, so that a reading that did not change compares equal.
fn as_recorded(r: Responses) -> Result<Responses, PlanError> {
    let json = |e: serde_json::Error| PlanError::Log(e.to_string());
    serde_json::from_str(&serde_json::to_string(&r).map_err(json)?).map_err(json)
}
