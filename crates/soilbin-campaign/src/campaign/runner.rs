//! Running a campaign directory on this machine (`jobs` trials at a time, each on its own share of
//! the cores), and its status: what is done, running, failed, partial (a killed trial that will
//! resume), waiting (the log it restarts from is not there yet) or pending.

use super::plan::Manifest;
use super::trial::{missing_start, read_result, run_trial_until, segments, TrialState};
use crate::error::PlanError;
use soilbin_cosim::StopFlag;
use std::fmt::Write as _;
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Where one trial stands.
#[derive(Debug, Clone, PartialEq)]
pub enum Standing {
    /// Its result is written.
    Done,
    /// A runner holds its lock now.
    Running,
    /// Its run failed; the reason.
    Failed(String),
    /// Killed part-way: it has log segments and will resume from the last intact checkpoint.
    Partial(usize),
    /// Its result file is there but unreadable: it will run again.
    Corrupt,
    /// Not started, and it cannot start yet: the log it restarts from (`start_from`, a bed settled
    /// by another run) is not there. A run passes it by until the log exists.
    Waiting(PathBuf),
    /// Not started.
    Pending,
}

/// The standing of every trial.
#[derive(Debug, Clone)]
pub struct Status {
    /// (trial id, standing), in index order.
    pub trials: Vec<(String, Standing)>,
}

impl Status {
    /// How many trials stand so.
    pub fn count(&self, f: impl Fn(&Standing) -> bool) -> usize {
        self.trials.iter().filter(|t| f(&t.1)).count()
    }

    /// One line per kind of standing, then the trials that need a look (failed, corrupt, partial).
    pub fn report(&self) -> String {
        let n = |f: &dyn Fn(&Standing) -> bool| self.count(f);
        let mut out = format!(
            "{} trials: {} done, {} running, {} failed, {} partial (will resume), {} corrupt (will rerun), {} waiting for a start_from log, {} pending\n",
            self.trials.len(),
            n(&|s| *s == Standing::Done),
            n(&|s| *s == Standing::Running),
            n(&|s| matches!(s, Standing::Failed(_))),
            n(&|s| matches!(s, Standing::Partial(_))),
            n(&|s| *s == Standing::Corrupt),
            n(&|s| matches!(s, Standing::Waiting(_))),
            n(&|s| *s == Standing::Pending),
        );
        for (id, s) in &self.trials {
            match s {
                Standing::Failed(why) => out.push_str(&format!("  trial {id}: failed: {why}\n")),
                Standing::Corrupt => {
                    out.push_str(&format!("  trial {id}: result.json unreadable\n"))
                }
                Standing::Partial(k) => out.push_str(&format!(
                    "  trial {id}: {k} log segment(s), no result yet\n"
                )),
                _ => {}
            }
        }
        out.push_str(&waiting_lines(self.trials.iter().filter_map(
            |(id, s)| match s {
                Standing::Waiting(log) => Some((id.as_str(), log.as_path())),
                _ => None,
            },
        )));
        out
    }
}

/// "  waiting for LOG: trials a, b, …", one line per missing log, in the trials' order.
fn waiting_lines<'a>(waiting: impl Iterator<Item = (&'a str, &'a Path)>) -> String {
    let mut by_log: Vec<(&Path, Vec<&str>)> = Vec::new();
    for (id, log) in waiting {
        match by_log.iter_mut().find(|(l, _)| *l == log) {
            Some((_, ids)) => ids.push(id),
            None => by_log.push((log, vec![id])),
        }
    }
    by_log
        .iter()
        .map(|(log, ids)| {
            format!(
                "  waiting for {} (run it first, or let its run end): trials {}\n",
                log.display(),
                ids.join(", ")
            )
        })
        .collect()
}

/// Whether another process holds a trial's lock.
fn locked(tdir: &Path) -> bool {
    match File::open(tdir.join("lock")) {
        Ok(f) => matches!(f.try_lock(), Err(TryLockError::WouldBlock)),
        Err(_) => false,
    }
}

/// The standing of every trial of the campaign in `dir`.
pub fn status(dir: &Path) -> Result<Status, PlanError> {
    let m = Manifest::read(dir)?;
    let trials = m
        .trials
        .iter()
        .map(|t| {
            let tdir = dir.join("trials").join(&t.id);
            let standing = if locked(&tdir) {
                Standing::Running
            } else if read_result(&tdir).is_some() {
                Standing::Done
            } else if tdir.join("result.json").exists() {
                Standing::Corrupt
            } else if let Ok(text) = std::fs::read_to_string(tdir.join("failed.json")) {
                let why = serde_json::from_str::<serde_json::Value>(&text)
                    .ok()
                    .and_then(|v| v["reason"].as_str().map(str::to_string))
                    .unwrap_or(text);
                Standing::Failed(why)
            } else {
                match segments(&tdir).len() {
                    0 => missing_start(&tdir).map_or(Standing::Pending, Standing::Waiting),
                    k => Standing::Partial(k),
                }
            };
            (t.id.clone(), standing)
        })
        .collect();
    Ok(Status { trials })
}

/// What `run_all` did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Trials run now (resumed ones included).
    pub ran: usize,
    /// Of those, resumed from a checkpoint.
    pub resumed: usize,
    /// Already done.
    pub done_before: usize,
    /// Held by another runner.
    pub busy: usize,
    /// Failed now: (trial id, why).
    pub failed: Vec<(String, String)>,
    /// Passed by: (trial id, the start_from log that is not there yet).
    pub waiting: Vec<(String, PathBuf)>,
    /// Stopped by the stop flag: (trial id, the simulated time its checkpoint holds); they resume
    /// from there. Trials not started when the flag rose are left pending.
    pub interrupted: Vec<(String, f64)>,
}

impl RunSummary {
    /// One line: run now, resumed, done before, busy, failed, waiting; then one line per log the
    /// waiting trials need, and one per trial a signal stopped.
    pub fn report(&self) -> String {
        let mut out = format!(
            "{} trials run now ({} resumed from a checkpoint), {} done before, {} held by another runner, {} failed, {} waiting for a start_from log",
            self.ran,
            self.resumed,
            self.done_before,
            self.busy,
            self.failed.len(),
            self.waiting.len()
        );
        for (id, t) in &self.interrupted {
            let _ = write!(
                out,
                "\ntrial {id}: stopped by a signal at t = {t:.6} s, its log ends in a checkpoint there: `campaign run` resumes it"
            );
        }
        if !self.waiting.is_empty() {
            out.push('\n');
            out.push_str(
                waiting_lines(
                    self.waiting
                        .iter()
                        .map(|(id, l)| (id.as_str(), l.as_path())),
                )
                .trim_end(),
            );
        }
        out
    }
}

impl RunSummary {
    /// Why the run is not complete, when it is not: trials failed (a line each, with the
    /// diagnosis), or a signal stopped some.
    pub fn shortfall(&self) -> Option<String> {
        if !self.failed.is_empty() {
            let mut out = format!("{} trials failed", self.failed.len());
            for (id, why) in &self.failed {
                let _ = write!(out, "\ntrial {id} failed: {why}");
            }
            Some(out)
        } else if !self.interrupted.is_empty() {
            Some(format!(
                "stopped by a signal: {} trials left to resume from their checkpoints",
                self.interrupted.len()
            ))
        } else {
            None
        }
    }
}

/// The cores this machine offers (one when it cannot tell): trials at once where none is asked.
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Runs every trial of the campaign in `dir` that is not done, `jobs` at once; failed trials are run
/// again only with `retry_failed`. `progress` hears (trials finished, trials in all). Raising `stop`
/// (from a signal handler) stops the running trials at their next step, each log ending in a
/// checkpoint, and starts no more ([`RunSummary::interrupted`]).
pub fn run_all(
    dir: &Path,
    jobs: usize,
    retry_failed: bool,
    stop: &StopFlag,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<RunSummary, PlanError> {
    let m = Manifest::read(dir)?;
    let all: Vec<usize> = (0..m.trials.len()).collect();
    run_some(dir, &all, jobs, retry_failed, stop, progress)
}

/// Runs the trials `indices` of the campaign in `dir` that are not done, `jobs` at once (failed ones
/// again only with `retry_failed`): a search that plans its next trials from the last ones' results.
/// `progress` hears (trials of `indices` finished, trials in `indices`); `stop` as in [`run_all`].
pub fn run_some(
    dir: &Path,
    indices: &[usize],
    jobs: usize,
    retry_failed: bool,
    stop: &StopFlag,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<RunSummary, PlanError> {
    let m = Manifest::read(dir)?;
    let st = status(dir)?;
    if let Some(&bad) = indices.iter().find(|&&k| k >= m.trials.len()) {
        return Err(PlanError::NoTrial(bad, m.trials.len()));
    }
    let done_before = indices
        .iter()
        .filter(|&&k| st.trials[k].1 == Standing::Done)
        .count();
    let waiting: Vec<(String, PathBuf)> = indices
        .iter()
        .filter_map(|&k| match &st.trials[k].1 {
            Standing::Waiting(log) => Some((st.trials[k].0.clone(), log.clone())),
            _ => None,
        })
        .collect();
    let todo: Vec<usize> = indices
        .iter()
        .copied()
        .filter(|&k| {
            let s = &st.trials[k].1;
            !matches!(s, Standing::Done | Standing::Waiting(_))
                && (retry_failed || !matches!(s, Standing::Failed(_)))
        })
        .collect();
    let cores = cores();
    let at_once = jobs.max(1).min(todo.len().max(1));
    let threads = (cores / at_once).max(1);
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let summary = Mutex::new(RunSummary {
        done_before,
        waiting,
        ..Default::default()
    });
    let first_error: Mutex<Option<PlanError>> = Mutex::new(None);
    let total = indices.len();
    std::thread::scope(|scope| {
        for _ in 0..at_once {
            scope.spawn(|| {
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                    Ok(p) => p,
                    Err(e) => {
                        if let Ok(mut f) = first_error.lock() {
                            f.get_or_insert(PlanError::Log(format!("a thread pool: {e}")));
                        }
                        return;
                    }
                };
                loop {
                    if stop.is_raised() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&index) = todo.get(k) else { break };
                    let r = pool.install(|| run_trial_until(dir, index, stop));
                    if let Ok(mut s) = summary.lock() {
                        match r {
                            Ok(TrialState::Ran { resumed, .. }) => {
                                s.ran += 1;
                                s.resumed += usize::from(resumed.is_some());
                            }
                            Ok(TrialState::Done(_)) => s.done_before += 1,
                            Ok(TrialState::Busy) => s.busy += 1,
                            Ok(TrialState::Failed(why)) => {
                                s.failed.push((m.trials[index].id.clone(), why))
                            }
                            Ok(TrialState::Interrupted { time_s }) => {
                                s.interrupted.push((m.trials[index].id.clone(), time_s))
                            }
                            Err(e) => {
                                if let Ok(mut f) = first_error.lock() {
                                    f.get_or_insert(e);
                                }
                            }
                        }
                    }
                    progress(
                        finished.fetch_add(1, Ordering::SeqCst) + 1 + total - todo.len(),
                        total,
                    );
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    summary
        .into_inner()
        .map_err(|_| PlanError::Log("a trial thread panicked".into()))
}

/// The trial folders of a campaign, in index order.
pub fn trial_dirs(dir: &Path) -> Result<Vec<PathBuf>, PlanError> {
    let m = Manifest::read(dir)?;
    Ok(m.trials
        .iter()
        .map(|t| dir.join("trials").join(&t.id))
        .collect())
}
