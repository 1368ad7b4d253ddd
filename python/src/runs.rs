//! Runs and trials from Python: the engine runs with the GIL released, its loop on a worker of a
//! pool of the threads asked for, while the calling thread (Python's main thread, where signals
//! arrive) waits and looks at Python's signals every tenth of a second; the worker calls the
//! progress callback as often. An interrupt or an exception raised by the callback stops the run
//! cleanly between two steps — the log is closed, valid up to there — and is then raised.

use crate::{scene_error, RunError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use soilbin_campaign::one_trial::{parse_response, Responses, Trial, TrialError};
use soilbin_campaign::scene_run::{open_scene_with, RunOptions, SceneRun};
use soilbin_campaign::SetupError;
use soilbin_cosim::{Progress, StopFlag};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Seconds of wall clock between two visits to Python during a run.
const VISIT: Duration = Duration::from_millis(100);

/// The progress callback, called from the worker that runs the loop.
pub(crate) struct Watch<'a> {
    stop: &'a OnceLock<StopFlag>,
    callback: Option<Py<PyAny>>,
    last: Option<Instant>,
    error: Option<PyErr>,
}

impl Watch<'_> {
    /// Hands over the run's stop flag, for signals and for the callback's exceptions.
    fn register(&mut self, flag: StopFlag) {
        let _ = self.stop.set(flag);
    }

    /// Called by the run every few steps: the callback, at most every [`VISIT`]; an exception it
    /// raises stops the run.
    fn tick(&mut self, p: &Progress) {
        let Some(cb) = &self.callback else { return };
        if self.error.is_some() || self.last.is_some_and(|t| t.elapsed() < VISIT) {
            return;
        }
        self.last = Some(Instant::now());
        let res = Python::attach(|py| -> PyResult<()> {
            let d = PyDict::new(py);
            d.set_item("steps", p.steps)?;
            d.set_item("total_steps", p.total_steps)?;
            d.set_item("time_s", p.time)?;
            d.set_item("end_s", p.end)?;
            d.set_item("rate", p.rate)?;
            cb.call1(py, (d,))?;
            Ok(())
        });
        if let Err(e) = res {
            self.error = Some(e);
            if let Some(f) = self.stop.get() {
                f.raise();
            }
        }
    }
}

/// Runs `work` on a worker of a pool of `threads` while the calling thread — Python's main thread,
/// the only one that sees signals — waits without the GIL and looks at Python's signals every
/// [`VISIT`]. A signal (Ctrl-C) raises the run's stop flag (registered by `work` in its [`Watch`])
/// and is returned as the error once `work` has finished its log, as is an exception of the
/// progress callback.
fn on_pool<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    callback: Option<Py<PyAny>>,
    work: impl FnOnce(&mut Watch) -> T + Send,
) -> PyResult<T> {
    let pool = pool(threads)?;
    let (tx, rx) = mpsc::channel::<()>();
    let (out, interrupt, failed) = py.detach(move || {
        let stop = OnceLock::new();
        std::thread::scope(|s| {
            let (stop, pool) = (&stop, &pool);
            let worker = s.spawn(move || {
                let mut watch = Watch {
                    stop,
                    callback,
                    last: None,
                    error: None,
                };
                let out = pool.install(|| work(&mut watch));
                let _ = tx.send(());
                (out, watch.error)
            });
            let mut interrupt: Option<PyErr> = None;
            while let Err(RecvTimeoutError::Timeout) = rx.recv_timeout(VISIT) {
                if interrupt.is_none() {
                    interrupt = Python::attach(|py| py.check_signals()).err();
                }
                if let (Some(_), Some(f)) = (&interrupt, stop.get()) {
                    f.raise();
                }
            }
            let (out, failed) = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (out, interrupt, failed)
        })
    });
    match interrupt.or(failed) {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// The pool the run executes on (`soilbin_campaign::scene_run::pool`).
fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    soilbin_campaign::scene_run::pool(threads).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Why a run could not be made or finished, carried out of the GIL-free section.
enum Failed {
    Scene(soilbin_scene::SceneError),
    Other(String),
}

impl Failed {
    fn into_py(self, py: Python<'_>) -> PyErr {
        match self {
            Failed::Scene(e) => scene_error(py, &e),
            Failed::Other(why) => RunError::new_err(why),
        }
    }
}

impl From<SetupError> for Failed {
    fn from(e: SetupError) -> Failed {
        match e {
            SetupError::Scene(s) => Failed::Scene(s),
            other => Failed::Other(other.to_string()),
        }
    }
}

impl From<TrialError> for Failed {
    fn from(e: TrialError) -> Failed {
        match e {
            TrialError::Scene(s) | TrialError::Setup(SetupError::Scene(s)) => Failed::Scene(s),
            other => Failed::Other(other.to_string()),
        }
    }
}

/// A finished run, as plain values.
struct Done {
    log: PathBuf,
    time_s: f64,
    steps: u64,
    particles: usize,
    kinetic_energy_j: f64,
    wall_s: f64,
    rate: f64,
    messages: u64,
    log_bytes: u64,
    warnings: Vec<String>,
    stopped: Option<String>,
}

/// Runs `scene` (with `overrides` set by parameter path) into its log; a dict of what it did.
#[pyfunction]
#[pyo3(signature = (path, out=None, end=None, threads=None, overrides=None, progress=None))]
pub fn run<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: Option<PathBuf>,
    end: Option<f64>,
    threads: Option<usize>,
    overrides: Option<BTreeMap<String, f64>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let set: Vec<(String, f64)> = overrides.unwrap_or_default().into_iter().collect();
    let result = on_pool(py, threads, progress, |watch| -> Result<Done, Failed> {
        let setup = open_scene_with(&path, &set).map_err(Failed::Scene)?;
        let warnings = setup.warnings.clone();
        let run = SceneRun::new(setup, &RunOptions { out, end })?;
        watch.register(run.stop_flag());
        let o = run
            .run(&mut |p| watch.tick(p))
            .map_err(|e| Failed::Other(format!("the log could not be written: {e}")))?;
        let r = &o.report;
        Ok(Done {
            time_s: r.time,
            steps: r.steps,
            particles: r.particles,
            kinetic_energy_j: r.kinetic_energy,
            wall_s: r.wall_clock,
            rate: r.rate(),
            messages: o.messages,
            log_bytes: o.log_bytes,
            warnings,
            stopped: o.stopped.map(|e| e.to_string()),
            log: o.log,
        })
    })?;
    let done = result.map_err(|f| f.into_py(py))?;
    if let Some(why) = &done.stopped {
        let err = RunError::new_err(format!(
            "{why} (the log {} is valid up to the stop)",
            done.log.display()
        ));
        let _ = err.value(py).setattr("log", done.log.display().to_string());
        return Err(err);
    }
    let d = PyDict::new(py);
    d.set_item("log", done.log.display().to_string())?;
    d.set_item("time_s", done.time_s)?;
    d.set_item("steps", done.steps)?;
    d.set_item("particles", done.particles)?;
    d.set_item("kinetic_energy_j", done.kinetic_energy_j)?;
    d.set_item("wall_s", done.wall_s)?;
    d.set_item("particle_steps_per_s", done.rate)?;
    d.set_item("messages", done.messages)?;
    d.set_item("log_bytes", done.log_bytes)?;
    d.set_item("warnings", done.warnings)?;
    Ok(d)
}

/// Response definitions (RON, as in a campaign file) by name, each checked; a bad one raises a
/// `SceneError` whose `field` is `responses[name]`.
pub(crate) fn response_defs(
    py: Python<'_>,
    defs: &BTreeMap<String, String>,
) -> PyResult<Responses> {
    let mut out = Responses::new();
    for (name, text) in defs {
        let def = parse_response(text).map_err(|e| {
            let err = scene_error(py, &e);
            let v = err.value(py);
            let _ = v.setattr("field", format!("responses[{name}]"));
            let _ = v.setattr("message", format!("response `{name}`: {}", e.message));
            err
        })?;
        out.insert(name.clone(), def);
    }
    Ok(out)
}

/// One trial: the template with `parameters` set by path and seed `seed`, run into `out`, its
/// responses measured. Returns (values: name → float or None, errors: name → why, log, wall_s).
#[pyfunction]
#[pyo3(signature = (scene, parameters, seed, responses, out, threads=None, progress=None))]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn trial(
    py: Python<'_>,
    scene: PathBuf,
    parameters: BTreeMap<String, f64>,
    seed: u64,
    responses: BTreeMap<String, String>,
    out: PathBuf,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(
    BTreeMap<String, Option<f64>>,
    BTreeMap<String, String>,
    String,
    f64,
)> {
    let defs = response_defs(py, &responses)?;
    let set: Vec<(String, f64)> = parameters.into_iter().collect();
    let result = on_pool(py, threads, progress, |watch| -> Result<_, Failed> {
        let t = Trial::new(&scene, &set, seed, defs, &out)?;
        watch.register(t.stop_flag());
        Ok(t.run(&mut |p| watch.tick(p))?)
    })?;
    let o = result.map_err(|f| f.into_py(py))?;
    if let Some(why) = &o.stopped {
        return Err(RunError::new_err(format!(
            "{why} (the log {} is valid up to the stop)",
            o.log.display()
        )));
    }
    let (values, errors) = split(o.responses);
    Ok((values, errors, o.log.display().to_string(), o.wall_s))
}

/// Response values as Python gets them: name → value (None where it could not be read), and
/// name → why.
#[allow(clippy::type_complexity)]
pub(crate) fn split(
    values: soilbin_campaign::one_trial::Values,
) -> (BTreeMap<String, Option<f64>>, BTreeMap<String, String>) {
    let mut ok = BTreeMap::new();
    let mut errors = BTreeMap::new();
    for (name, v) in values {
        if let Err(why) = &v {
            errors.insert(name.clone(), why.to_string());
        }
        ok.insert(name, v.ok());
    }
    (ok, errors)
}
