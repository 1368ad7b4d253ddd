//! A campaign's record without its logs: the manifest, the campaign file, the analysis folder and
//! each trial's scene and outcome (`result.json`, `failed.json`) — everything `status`, `analyse` and
//! `validate` read, kilobytes a trial where a trial's log segments and checkpoints are tens of
//! megabytes to gigabytes. The record is copied into another folder, to keep beside the study, in
//! version control or to send, and it is a campaign directory itself: `status`, `analyse` and
//! `validate` read it as they read the original, and `campaign run` on it runs the trials it holds no
//! result for (their scenes are self-contained; a scene's `start_from` is an absolute path, so the
//! files it names must be where they were).
//!
//! Archiving again into the same folder adds what has finished since, so a campaign that takes
//! longer than one machine's session grows its record session by session, and a campaign planned
//! again from the same file (on another machine, from another checkout) adds its results to the
//! same record. A folder holding another campaign (other trials, parameters or responses) is
//! refused, and so is a trial whose recorded responses differ from the new ones: the record is
//! never overwritten — except by the same run's responses read again from its logs by a later
//! build (`campaign rescore`: the same segments, wall time and build, [`super::rescore`]).

use super::plan::{write_atomically, Manifest};
use super::trial::read_result;
use crate::error::PlanError;
use std::path::{Path, PathBuf};

/// The files of a trial folder that belong to its record (the rest are logs, checkpoints, locks).
const TRIAL_RECORD: [&str; 3] = ["scene.ron", "result.json", "failed.json"];

/// What [`archive`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Archived {
    /// The record's folder.
    pub to: PathBuf,
    /// Trials whose result is in the record now.
    pub results: usize,
    /// Of those, added by this call.
    pub added: usize,
    /// Of those, the record's result replaced by the same run's responses read again.
    pub replaced: usize,
    /// Trials recorded as failed (`failed.json`).
    pub failed: usize,
    /// Trials with neither: their scenes are in the record, to be run.
    pub pending: usize,
    /// Bytes of logs and checkpoints left out.
    pub left_out_bytes: u64,
}

impl Archived {
    /// A line for people.
    pub fn report(&self) -> String {
        format!(
            "{}: {} trials with a result ({} added now{}), {} failed, {} to run; {:.1} MB of logs \
             and checkpoints left out",
            self.to.display(),
            self.results,
            self.added,
            match self.replaced {
                0 => String::new(),
                k => format!(", {k} read again and replaced"),
            },
            self.failed,
            self.pending,
            self.left_out_bytes as f64 / 1e6
        )
    }
}

/// Copies the record of the campaign in `dir` into `to` (created if missing), adding to the record
/// already there when it is the same campaign's.
pub fn archive(dir: &Path, to: &Path) -> Result<Archived, PlanError> {
    let m = Manifest::read(dir)?;
    if to.join("manifest.json").exists() {
        let old = Manifest::read(to)?;
        if (&old.name, &old.parameters, &old.responses, &old.trials)
            != (&m.name, &m.parameters, &m.responses, &m.trials)
        {
            return Err(PlanError::Archive(format!(
                "{} holds the record of another campaign ({:?}, {} trials; this one is {:?}, {} \
                 trials, or its trials' points differ): archive into a new folder",
                to.display(),
                old.name,
                old.trials.len(),
                m.name,
                m.trials.len()
            )));
        }
    } else {
        create(to)?;
        m.write(to)?;
    }
    copy_if_present(&dir.join("campaign.ron"), &to.join("campaign.ron"))?;
    copy_folder(&dir.join("analysis"), &to.join("analysis"))?;
    let mut done = Archived {
        to: to.to_path_buf(),
        ..Archived::default()
    };
    for t in &m.trials {
        let (from, into) = (
            dir.join("trials").join(&t.id),
            to.join("trials").join(&t.id),
        );
        create(&into)?;
        let (new, old) = (read_result(&from), read_result(&into));
        let mut replace = false;
        if let (Some(n), Some(o)) = (&new, &old) {
            // the same run read again by a later build (`campaign rescore`) replaces its reading
            replace = n.responses != o.responses && n.rescored_by.is_some() && n.same_run(o);
            if n.responses != o.responses && !replace {
                return Err(PlanError::Archive(format!(
                    "trial {}: its responses differ from those recorded in {} (another build, or \
                     another bed?) and are not the same run read again (`campaign rescore`): \
                     archive into a new folder, or remove the trial's record first",
                    t.id,
                    into.display()
                )));
            }
        }
        if new.is_some() && old.is_none() {
            // a retried trial's result replaces its recorded failure, as in the campaign itself
            let stale = into.join("failed.json");
            if stale.exists() {
                std::fs::remove_file(&stale).map_err(|source| PlanError::Io {
                    path: stale,
                    source,
                })?;
            }
        }
        for name in TRIAL_RECORD {
            let target = into.join(name);
            // a recorded outcome stands, unless re-read; the scene is copied once
            if !target.exists() || (replace && name == "result.json") {
                copy_if_present(&from.join(name), &target)?;
            }
        }
        done.added += usize::from(new.is_some() && old.is_none());
        done.replaced += usize::from(replace);
        if read_result(&into).is_some() {
            done.results += 1;
        } else if into.join("failed.json").exists() {
            done.failed += 1;
        } else {
            done.pending += 1;
        }
        done.left_out_bytes += left_out(&from)?;
    }
    Ok(done)
}

fn create(path: &Path) -> Result<(), PlanError> {
    std::fs::create_dir_all(path).map_err(|source| PlanError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Copies `from` to `to` (atomically) when `from` exists.
fn copy_if_present(from: &Path, to: &Path) -> Result<(), PlanError> {
    match std::fs::read(from) {
        Ok(bytes) => write_atomically(to, &bytes),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(PlanError::Io {
            path: from.to_path_buf(),
            source,
        }),
    }
}

/// Copies the plain files of folder `from` (the analysis' tables and plots) into `to`.
fn copy_folder(from: &Path, to: &Path) -> Result<(), PlanError> {
    let Ok(entries) = std::fs::read_dir(from) else {
        return Ok(());
    };
    create(to)?;
    for e in entries.flatten() {
        if e.file_type().is_ok_and(|t| t.is_file()) {
            copy_if_present(&e.path(), &to.join(e.file_name()))?;
        }
    }
    Ok(())
}

/// The bytes of a trial folder's files that are not part of its record.
fn left_out(tdir: &Path) -> Result<u64, PlanError> {
    let Ok(entries) = std::fs::read_dir(tdir) else {
        return Ok(0);
    };
    Ok(entries
        .flatten()
        .filter(|e| !TRIAL_RECORD.iter().any(|n| e.file_name() == *n))
        .filter_map(|e| e.metadata().ok())
        .filter(|md| md.is_file())
        .map(|md| md.len())
        .sum())
}
