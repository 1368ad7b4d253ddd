//! One trial outside a campaign directory: a template scene, parameter values by path (the
//! campaign's grammar, `docs/scenes.md`), a seed and named responses, run into a log and measured —
//! for an optimiser that chooses each next point itself (a Python filter such as GrainLearning,
//! Optuna, SciPy). Also the responses of any finished log, read with the scene it records.
//!
//! ```no_run
//! use soilbin_campaign::one_trial::{parse_response, Trial, TrialError};
//! use std::collections::BTreeMap;
//! use std::path::Path;
//! # fn main() -> Result<(), TrialError> {
//! let mut responses = BTreeMap::new();
//! responses.insert("height".to_string(), parse_response("BedHeight()")?);
//! let trial = Trial::new(
//!     Path::new("scenes/pour-bin.ron"),
//!     &[("interactions[soil,soil].static_friction".into(), 0.6)],
//!     3,
//!     responses,
//!     Path::new("out/pour-mu0.6-seed3.mcap"),
//! )?;
//! let done = trial.run(&mut |_| {})?;
//! println!("{:?}", done.responses["height"]);
//! # Ok(())
//! # }
//! ```

use crate::campaign::responses::{evaluate, ResponseDef, ResponseError, TrialLogs};
use crate::error::SetupError;
use crate::scene_run::{open_scene_with, RunOptions, SceneRun};
use soilbin_cosim::{Progress, StopFlag};
use soilbin_scene::{Scene, SceneError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Named responses, as a campaign file's `responses`.
pub type Responses = BTreeMap<String, ResponseDef>;

/// Each response's value, or why it could not be read.
pub type Values = BTreeMap<String, Result<f64, ResponseError>>;

/// Why a trial could not run or a log cannot be measured.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// The scene, a parameter path or a response definition is wrong (file, line, column, field).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The run cannot start.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The log could not be written.
    #[error("the log could not be written: {0}")]
    Sink(#[from] soilbin_cosim::SinkError),
    /// The log cannot be read.
    #[error(transparent)]
    Read(#[from] ResponseError),
    /// The log does not record the scene it ran (written by something else, or cut off before its
    /// summary).
    #[error("{}: {why}", .log.display())]
    NoScene {
        /// The log.
        log: PathBuf,
        /// What is missing.
        why: String,
    },
}

/// A trial ready to run.
pub struct Trial {
    run: SceneRun,
    responses: Responses,
    densities: Vec<f64>,
    gravity_z: f64,
}

/// What a trial gave.
#[derive(Debug)]
pub struct TrialOutcome {
    /// Each response's value, or why it could not be read; empty when the run stopped early.
    pub responses: Values,
    /// The log.
    pub log: PathBuf,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// Why the run stopped before its end (a stop flag, an instability); the log is valid up to
    /// there.
    pub stopped: Option<String>,
}

impl Trial {
    /// The template with `parameters` set by path and its seed set to `seed`, logging to `log`.
    pub fn new(
        template: &Path,
        parameters: &[(String, f64)],
        seed: u64,
        responses: Responses,
        log: &Path,
    ) -> Result<Trial, TrialError> {
        let mut set = parameters.to_vec();
        set.push(("seed".into(), seed as f64));
        let setup = open_scene_with(template, &set)?;
        let (densities, gravity_z) = weights(&setup.loaded.scene);
        let options = RunOptions {
            out: Some(log.to_path_buf()),
            end: None,
        };
        Ok(Trial {
            run: SceneRun::new(setup, &options)?,
            responses,
            densities,
            gravity_z,
        })
    }

    /// The flag that stops the run cleanly.
    pub fn stop_flag(&self) -> StopFlag {
        self.run.stop_flag()
    }

    /// Runs to the end and reads the responses from the log.
    pub fn run(self, progress: &mut dyn FnMut(&Progress)) -> Result<TrialOutcome, TrialError> {
        let Trial {
            run,
            responses,
            densities,
            gravity_z,
        } = self;
        let o = run.run(progress)?;
        let mut out = TrialOutcome {
            responses: Values::new(),
            log: o.log,
            wall_s: o.report.wall_clock,
            stopped: o.stopped.map(|e| e.to_string()),
        };
        if out.stopped.is_none() {
            let logs = TrialLogs::read(std::slice::from_ref(&out.log), densities, gravity_z)
                .map_err(ResponseError::from)?;
            out.responses = measure(&responses, &logs);
        }
        Ok(out)
    }
}

/// Densities by material id and gravity along z, for bulk densities and weights.
fn weights(scene: &Scene) -> (Vec<f64>, f64) {
    (
        scene.materials.values().map(|m| m.density).collect(),
        scene.gravity.2,
    )
}

/// Every response of `logs`.
fn measure(responses: &Responses, logs: &TrialLogs) -> Values {
    responses
        .iter()
        .map(|(name, def)| (name.clone(), evaluate(def, logs)))
        .collect()
}

/// A response written as in a campaign file (`AngleOfRepose()`, `Series(topic: "/soil_resistance",
/// field: "fx_n", stat: Max, window: Angle(216.0, 339.0))`), checked with its line and column.
pub fn parse_response(text: &str) -> Result<ResponseDef, SceneError> {
    let def: ResponseDef = soilbin_scene::parse_as(Path::new("<response>"), text)?;
    def.check()
        .map_err(|why| SceneError::at(Path::new("<response>"), text, &[], why))?;
    Ok(def)
}

/// The scene a finished log records (its `scene` metadata).
pub fn logged_scene(log: &Path) -> Result<Scene, TrialError> {
    let no = |why: String| TrialError::NoScene {
        log: log.to_path_buf(),
        why,
    };
    let summary = soilbin_log::read_summary(log).map_err(|e| no(e.to_string()))?;
    let text = summary
        .metadata
        .get("scene")
        .and_then(|m| m.get("ron"))
        .ok_or_else(|| no("no `scene` metadata with its text".into()))?;
    Ok(soilbin_scene::parse_expanded(log, text)?)
}

/// The responses of a finished log, its densities and gravity taken from the scene it records.
pub fn log_responses(log: &Path, responses: &Responses) -> Result<Values, TrialError> {
    let (densities, gravity_z) = weights(&logged_scene(log)?);
    let logs =
        TrialLogs::read(&[log.to_path_buf()], densities, gravity_z).map_err(ResponseError::from)?;
    Ok(measure(responses, &logs))
}
