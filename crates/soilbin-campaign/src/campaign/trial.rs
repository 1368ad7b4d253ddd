//! One trial of a campaign directory, run so that nothing is lost and nothing is done twice:
//! - an exclusive lock on `trials/<id>/lock` (released by the system when the process dies), so two
//!   runners — two `campaign run`, or Slurm tasks on several nodes sharing the directory — never run
//!   the same trial;
//! - a trial with a valid `result.json` is done and never rerun;
//! - a trial killed part-way resumes from the last intact checkpoint of its log segments
//!   (`trial.mcap`, then `trial.1.mcap`, …), a continuation scene starting from it;
//! - when it ends, its responses are read from its segments and written atomically to `result.json`;
//!   a trial that failed (an instability) writes `failed.json` with the diagnosis instead;
//! - a trial stopped by its stop flag (a signal: Slurm's SIGTERM at the time limit, a Ctrl-C) ends
//!   its log with a checkpoint at that step and stays unfinished, to resume from exactly there.

use super::plan::{campaign_of, write_atomically, write_scene, Manifest};
use super::responses::{evaluate, TrialLogs};
use crate::error::PlanError;
use crate::scene_run::{open_scene, RunOptions, SceneRun};
use serde::{Deserialize, Serialize};
use soilbin_cosim::{RunError, StopFlag};
use std::collections::BTreeMap;
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// A response's value, or why it could not be read: data recorded in `result.json` (the reason
/// as text, so that a record read by another build keeps it), not a function's error.
pub type Reading = Result<f64, String>;

/// What a finished trial gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The trial's index.
    pub index: usize,
    /// Each response's value, or why it could not be read.
    pub responses: BTreeMap<String, Reading>,
    /// The log segments, in order.
    pub segments: Vec<String>,
    /// Wall-clock seconds of the last segment's run.
    pub wall_s: f64,
    /// The engine that ran it.
    pub version: String,
    /// Its commit, when known.
    pub git_commit: Option<String>,
    /// The build that read the responses again from the logs ([`super::rescore`]), when one did:
    /// its version and commit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rescored_by: Option<String>,
}

impl TrialResult {
    /// Whether `other` records the same run: the same trial, segments, wall time and build.
    pub fn same_run(&self, other: &TrialResult) -> bool {
        (
            self.index,
            &self.segments,
            self.wall_s,
            &self.version,
            &self.git_commit,
        ) == (
            other.index,
            &other.segments,
            other.wall_s,
            &other.version,
            &other.git_commit,
        )
    }
}

/// This build, as [`TrialResult::rescored_by`] names it.
pub(crate) fn this_build() -> String {
    match soilbin_scene::GIT_COMMIT {
        Some(c) => format!("{} ({c})", env!("CARGO_PKG_VERSION")),
        None => env!("CARGO_PKG_VERSION").into(),
    }
}

/// How a call to run a trial ended.
#[derive(Debug, Clone, PartialEq)]
pub enum TrialState {
    /// Done before: its result stands.
    Done(TrialResult),
    /// Another runner holds its lock.
    Busy,
    /// Run now (resumed from segment `resumed` when Some).
    Ran {
        /// The result.
        result: TrialResult,
        /// The segment it resumed from, if it did.
        resumed: Option<usize>,
    },
    /// The run failed (the engine's diagnosis); recorded in `failed.json`.
    Failed(String),
    /// Stopped by the stop flag at simulated time `time_s`: its log ends in a checkpoint there, and
    /// the next run of the trial resumes from it.
    Interrupted {
        /// Simulated time reached (s).
        time_s: f64,
    },
}

impl TrialState {
    /// Whether the trial ended without its result: it failed, or a signal stopped it.
    pub fn stopped_short(&self) -> bool {
        matches!(self, TrialState::Failed(_) | TrialState::Interrupted { .. })
    }
}

impl std::fmt::Display for TrialState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrialState::Done(_) => write!(f, "done before"),
            TrialState::Busy => write!(f, "another runner holds it"),
            TrialState::Ran {
                resumed: Some(k), ..
            } => write!(f, "done (resumed from log segment {k})"),
            TrialState::Ran { resumed: None, .. } => write!(f, "done"),
            TrialState::Failed(why) => write!(f, "failed: {why}"),
            TrialState::Interrupted { time_s } => write!(
                f,
                "stopped by a signal at t = {time_s:.6} s; its log ends in a checkpoint there and \
                 the next run of the trial resumes from it"
            ),
        }
    }
}

/// The log segment `k` of a trial: `trial.mcap`, then `trial.1.mcap`, …
pub fn segment_name(k: usize) -> String {
    if k == 0 {
        "trial.mcap".into()
    } else {
        format!("trial.{k}.mcap")
    }
}

/// The segments present in a trial folder, in order (stops at the first missing one).
pub fn segments(tdir: &Path) -> Vec<PathBuf> {
    (0..)
        .map(|k| tdir.join(segment_name(k)))
        .take_while(|p| p.exists())
        .collect()
}

/// The last segment holding an intact checkpoint, that checkpoint's time and its layout version.
fn last_checkpoint(segs: &[PathBuf]) -> Option<(usize, f64, u32)> {
    segs.iter().enumerate().rev().find_map(|(k, s)| {
        let read = soilbin_log::read_messages(s, &["/checkpoint"]).ok()?;
        let m = read.messages.last()?;
        let version = soilbin_log::checkpoint::version_of(&m.data).ok()?;
        Some((k, m.time_s, version))
    })
}

/// The result of a trial folder, when it holds a valid one.
pub fn read_result(tdir: &Path) -> Option<TrialResult> {
    let text = std::fs::read_to_string(tdir.join("result.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Runs trial `index` of the campaign in `dir` (with the calling thread's rayon pool).
pub fn run_trial(dir: &Path, index: usize) -> Result<TrialState, PlanError> {
    run_trial_until(dir, index, &StopFlag::default())
}

/// [`run_trial`], stopped cleanly when `stop` is raised ([`TrialState::Interrupted`]).
pub fn run_trial_until(dir: &Path, index: usize, stop: &StopFlag) -> Result<TrialState, PlanError> {
    let manifest = Manifest::read(dir)?;
    let tdir = manifest
        .trial_dir(dir, index)
        .ok_or(PlanError::NoTrial(index, manifest.trials.len()))?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PlanError::Io { path, source }
    };
    let lock_path = tdir.join("lock");
    let lock = File::create(&lock_path).map_err(io(&lock_path))?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => return Ok(TrialState::Busy),
        Err(TryLockError::Error(e)) => return Err(io(&lock_path)(e)),
    }
    if let Some(r) = read_result(&tdir) {
        return Ok(TrialState::Done(r));
    }
    if segments(&tdir).is_empty() {
        if let Some(log) = missing_start(&tdir) {
            return Err(PlanError::Log(format!(
                "trial {}: it starts from {}, which is not there yet or still being written: run \
                 the trial once that log's run has ended",
                manifest.trials[index].id,
                log.display()
            )));
        }
    }
    let _ = std::fs::remove_file(tdir.join("failed.json"));
    let (scene_path, resumed) = prepare(&tdir)?;
    let outcome = open_scene(&scene_path)
        .map_err(|e| PlanError::Trial(manifest.trials[index].id.clone(), Box::new(e)))
        .and_then(|setup| SceneRun::new(setup, &RunOptions::default()).map_err(PlanError::Setup))
        .and_then(|mut run| {
            run.share_stop_flag(stop);
            run.run(&mut |_| {})
                .map_err(|e| PlanError::Log(e.to_string()))
        })?;
    if let Some(RunError::Stopped { time, .. }) = outcome.stopped {
        return Ok(TrialState::Interrupted { time_s: time });
    }
    if let Some(why) = &outcome.stopped {
        let text = serde_json::json!({ "index": index, "reason": why.to_string() }).to_string();
        write_atomically(&tdir.join("failed.json"), text.as_bytes())?;
        return Ok(TrialState::Failed(why.to_string()));
    }
    let segs = segments(&tdir);
    let responses = read_responses(dir, &tdir, &segs)?;
    let result = TrialResult {
        index,
        responses,
        segments: segs
            .iter()
            .filter_map(|s| s.file_name().map(|f| f.to_string_lossy().to_string()))
            .collect(),
        wall_s: outcome.report.wall_clock,
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: soilbin_scene::GIT_COMMIT.map(str::to_string),
        rescored_by: None,
    };
    let json = serde_json::to_string_pretty(&result).map_err(|e| PlanError::Log(e.to_string()))?;
    write_atomically(&tdir.join("result.json"), json.as_bytes())?;
    drop(lock);
    Ok(TrialState::Ran { result, resumed })
}

/// The campaign's responses read from a trial's log segments `segs` (densities and gravity from its
/// scene).
pub(crate) fn read_responses(
    dir: &Path,
    tdir: &Path,
    segs: &[PathBuf],
) -> Result<BTreeMap<String, Reading>, PlanError> {
    let campaign = campaign_of(dir)?;
    let scene = soilbin_scene::load(&tdir.join("scene.ron"))
        .map_err(|e| PlanError::Trial(tdir.display().to_string(), Box::new(e)))?;
    let densities = scene.scene.materials.values().map(|m| m.density).collect();
    let logs = TrialLogs::read(segs, densities, scene.scene.gravity.2)
        .map_err(|e| PlanError::Log(e.to_string()))?;
    Ok(campaign
        .responses
        .iter()
        .map(|(name, def)| {
            (
                name.clone(),
                evaluate(def, &logs).map_err(|e| e.to_string()),
            )
        })
        .collect())
}

/// The log a trial restarts from, when it names one that is not there or that a run is still
/// writing ([`soilbin_log::being_written`]). A scene that does not load
/// is not judged here: its run reports why.
pub(crate) fn missing_start(tdir: &Path) -> Option<PathBuf> {
    let ls = soilbin_scene::load(&tdir.join("scene.ron")).ok()?;
    let log = ls.resolve(&ls.scene.start_from_log()?);
    // a bed still being settled is not there yet: its last checkpoint is not its end
    (!log.exists() || soilbin_log::being_written(&log)).then_some(log)
}

/// The scene to run now: the trial's own, or a continuation from the last intact checkpoint of its
/// segments (later segments, superseded, removed).
fn prepare(tdir: &Path) -> Result<(PathBuf, Option<usize>), PlanError> {
    let segs = segments(tdir);
    let scene_path = tdir.join("scene.ron");
    let io = |path: PathBuf| move |source| PlanError::Io { path, source };
    let Some((k, t_c, version)) = last_checkpoint(&segs) else {
        for s in &segs {
            std::fs::remove_file(s).map_err(io(s.clone()))?;
        }
        return Ok((scene_path, None));
    };
    let ls = soilbin_scene::load(&scene_path)
        .map_err(|e| PlanError::Trial(tdir.display().to_string(), Box::new(e)))?;
    let mut scene = ls.scene.clone();
    // the checkpoint carries the drive's state (the kinematic clock, the multibody): the
    // continuation turns the carrier on from where it was; one written before drive states were
    // kept (layout 3) cannot, so a trial with a mechanism starts over from it
    if scene.mechanism.is_some() && version < 4 {
        for s in &segs {
            std::fs::remove_file(s).map_err(io(s.clone()))?;
        }
        return Ok((scene_path, None));
    }
    for s in &segs[k + 1..] {
        std::fs::remove_file(s).map_err(io(s.clone()))?;
    }
    scene.start_from = Some(segment_name(k));
    scene.output.mcap = segment_name(k + 1);
    let path = tdir.join(format!("scene.{}.ron", k + 1));
    write_scene(
        &path,
        &scene,
        &format!(
            "continuation of scene.ron from the checkpoint at t = {t_c} s in {}",
            segment_name(k)
        ),
    )?;
    Ok((path, Some(k)))
}
