//! Logs from Python: a `Log` reads an MCAP log once (the whole file, any length of it a killed run
//! left), hands JSON topics over as columns of little-endian float64 bytes and particle frames as
//! their packed point bytes with the field layout — `numpy.frombuffer` and strided views turn both
//! into arrays without a copy a particle (`python/soilbin/_log.py`).

use crate::LogError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use soilbin_campaign::one_trial::log_responses;
use soilbin_log::{Column, Message};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn log_error(e: impl std::fmt::Display) -> PyErr {
    LogError::new_err(e.to_string())
}

/// A log, read.
#[pyclass(module = "soilbin._native", frozen)]
pub struct Log {
    path: PathBuf,
    messages: Vec<Message>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    damage: Option<String>,
}

impl Log {
    fn on(&self, topic: &str) -> Vec<Message> {
        self.messages
            .iter()
            .filter(|m| m.topic == topic)
            .cloned()
            .collect()
    }
    fn frames(&self) -> impl Iterator<Item = &Message> {
        self.messages.iter().filter(|m| m.topic == "/particles")
    }
}

#[pymethods]
impl Log {
    /// Reads the log at `path` (a log cut short reads up to its last intact message; `damage`
    /// says where it stops).
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Log> {
        let p = path.clone();
        let (read, summary) = py.detach(move || {
            let read = soilbin_log::read_messages(&p, &[]);
            (read, soilbin_log::read_summary(&p).ok())
        });
        let read = read.map_err(log_error)?;
        Ok(Log {
            path,
            messages: read.messages,
            metadata: summary.map(|s| s.metadata).unwrap_or_default(),
            damage: read.damage,
        })
    }

    /// The log's path.
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    /// Metadata records by name (`soilbin`: version, seed, threads …; `scene`: name, ron, path);
    /// empty for a log cut off before its summary.
    #[getter]
    fn metadata(&self) -> BTreeMap<String, BTreeMap<String, String>> {
        self.metadata.clone()
    }

    /// Why the log ends early, if it does.
    #[getter]
    fn damage(&self) -> Option<String> {
        self.damage.clone()
    }

    /// (topic, schema, messages), in order of first appearance.
    fn topics(&self) -> Vec<(String, String, u64)> {
        let mut out: Vec<(String, String, u64)> = Vec::new();
        for m in &self.messages {
            match out.iter_mut().find(|t| t.0 == m.topic) {
                Some(t) => t.2 += 1,
                None => out.push((m.topic.clone(), m.schema.clone(), 1)),
            }
        }
        out
    }

    /// A JSON topic as (name, column) pairs, flattened as `replay --csv` does: numbers as bytes
    /// of little-endian float64, text as a list of str.
    fn columns<'py>(&self, py: Python<'py>, topic: &str) -> PyResult<Bound<'py, PyList>> {
        let msgs = self.on(topic);
        if msgs.is_empty() {
            return Err(LogError::new_err(format!(
                "{}: no messages on {topic}; topics: {}",
                self.path.display(),
                self.topics()
                    .iter()
                    .map(|t| t.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let cols = soilbin_log::json_columns(&msgs).map_err(log_error)?;
        let out = PyList::empty(py);
        for (name, c) in cols {
            match c {
                Column::Numbers(xs) => {
                    let bytes: Vec<u8> = xs.iter().flat_map(|x| x.to_le_bytes()).collect();
                    out.append((name, PyBytes::new(py, &bytes)))?;
                }
                Column::Text(ts) => out.append((name, ts))?,
            }
        }
        Ok(out)
    }

    /// Particle frames in the log.
    fn frame_count(&self) -> usize {
        self.frames().count()
    }

    /// Frame `k`: (time_s, stride, [(field, offset, foxglove type)], point bytes).
    #[allow(clippy::type_complexity)]
    fn frame<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<(f64, usize, Vec<(String, usize, i32)>, Bound<'py, PyBytes>)> {
        let m = self.frames().nth(k).ok_or_else(|| {
            pyo3::exceptions::PyIndexError::new_err(format!(
                "frame {k} of {} frames",
                self.frame_count()
            ))
        })?;
        let c = soilbin_log::decode_cloud(&m.data).map_err(log_error)?;
        Ok((m.time_s, c.stride, c.fields, PyBytes::new(py, &c.data)))
    }

    /// The checkpoints: a dict each with `time_s`, `bytes` and the layout `version`.
    fn checkpoints<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let mut out = Vec::new();
        for m in self.messages.iter().filter(|m| m.topic == "/checkpoint") {
            let d = PyDict::new(py);
            d.set_item("time_s", m.time_s)?;
            d.set_item("bytes", m.data.len())?;
            d.set_item("version", soilbin_log::checkpoint::version_of(&m.data).ok())?;
            out.push(d);
        }
        Ok(out)
    }
}

/// The responses (RON definitions by name) of the finished log at `path`: (values, errors).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn responses(
    py: Python<'_>,
    path: PathBuf,
    definitions: BTreeMap<String, String>,
) -> PyResult<(BTreeMap<String, Option<f64>>, BTreeMap<String, String>)> {
    let defs = crate::runs::response_defs(py, &definitions)?;
    let values = py
        .detach(move || log_responses(&path, &defs))
        .map_err(|e| match e {
            soilbin_campaign::one_trial::TrialError::Scene(s) => crate::scene_error(py, &s),
            other => log_error(other),
        })?;
    Ok(crate::runs::split(values))
}
