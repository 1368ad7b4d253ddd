//! `soilbin._native`: the Python face of the soilbin library crates (the pure-Python package
//! `soilbin` wraps it: `python/soilbin/__init__.py`). Nothing here simulates or reads files itself:
//! scenes are checked by `soilbin_campaign::check`, run by `soilbin_campaign::scene_run`, trials
//! measured by `soilbin_campaign::one_trial`, logs read by `soilbin_log`, the tine models computed by
//! `soilbin_soil`.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

mod log;
mod runs;
mod soil;

create_exception!(
    soilbin,
    SceneError,
    PyValueError,
    "A scene (or a parameter path, or a response) that cannot be used: `file`, `line`, `column`, \
     `field` and `message` say where and why."
);
create_exception!(
    soilbin,
    RunError,
    PyRuntimeError,
    "A run that stopped before its end (an instability) or whose log could not be written; `log` \
     names the log, valid up to the stop."
);
create_exception!(
    soilbin,
    LogError,
    PyRuntimeError,
    "A log that cannot be read, or a response that cannot be measured in it."
);

/// A scene error as a Python `SceneError` carrying its place.
pub(crate) fn scene_error(py: Python<'_>, e: &soilbin_scene::SceneError) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    let v = err.value(py);
    let _ = v.setattr("file", e.file.display().to_string());
    let _ = v.setattr("line", e.line);
    let _ = v.setattr("column", e.column);
    let _ = v.setattr("field", e.path.clone());
    let _ = v.setattr("message", e.message.clone());
    err
}

/// Checks a scene without running it: what `soilbin check` derives, as a dict.
#[pyfunction]
fn check<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let c = soilbin_campaign::check::check_scene(&path).map_err(|e| scene_error(py, &e))?;
    let f = &c.facts;
    let d = PyDict::new(py);
    d.set_item("name", &f.name)?;
    d.set_item("time_step_s", f.time_step_s)?;
    d.set_item("rayleigh_time_s", f.rayleigh_time_s)?;
    d.set_item("contact_time_s", f.contact_time_s)?;
    d.set_item("particles", f.particles)?;
    d.set_item("from_factories", f.from_factories)?;
    d.set_item("engine_bytes", f.engine_bytes)?;
    d.set_item("start_s", f.start_s)?;
    d.set_item("end_s", f.end_s)?;
    d.set_item("steps", f.steps)?;
    d.set_item("materials", f.materials.clone())?;
    d.set_item("geometries", f.geometries.clone())?;
    d.set_item("log", f.log.display().to_string())?;
    d.set_item("warnings", c.warnings.clone())?;
    d.set_item("report", &c.report)?;
    Ok(d)
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::trial, m)?)?;
    m.add_function(wrap_pyfunction!(log::responses, m)?)?;
    m.add_function(wrap_pyfunction!(soil::tine_forces, m)?)?;
    m.add_class::<log::Log>()?;
    Ok(())
}
