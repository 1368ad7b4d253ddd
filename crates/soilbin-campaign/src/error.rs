//! The errors of runs and campaigns to files: each names the file or the trial and says what to do.

use soilbin_cosim::CosimError;
use soilbin_log::{CsvError, LogError, PlotError};
use soilbin_scene::SceneError;
use std::path::PathBuf;

/// A scene run that cannot start.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The scene is wrong (file, line, column, field).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The end time asked for is not after the start.
    #[error("--end must be after the start (t = {start} s), found {end}")]
    End {
        /// The start (s).
        start: f64,
        /// The end asked for (s).
        end: f64,
    },
    /// The mechanism's multibody cannot be built.
    #[error("the mechanism's multibody model: {0}")]
    Multibody(CosimError),
    /// The `start_from` checkpoint's drive state does not fit the scene's mechanism.
    #[error("start_from: {0}")]
    Restore(soilbin_cosim::DriveError),
    /// The log cannot be created.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The thread pool asked for cannot be made.
    #[error("threads: {0}")]
    Threads(String),
}

/// The mechanism alone cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum MechanismRunError {
    /// A time step outside (0, 0.01] s.
    #[error("--dt must be a time step in (0, 0.01] s, found {0}")]
    TimeStep(f64),
    /// A zero or non-finite speed.
    #[error("--rpm must be a non-zero number, found {0}")]
    Speed(f64),
    /// The multibody refused.
    #[error(transparent)]
    Mechanism(#[from] soilbin_mech::MechError),
    /// The log could not be written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Bench measurements cannot be compared with a log.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The measured CSV is wrong.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// The log cannot be read.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The log has no series on a topic.
    #[error("the log has no {0} series")]
    NoTheory(String),
    /// A record that is not JSON.
    #[error("a {0} record is not JSON: {1}")]
    BadRecord(String, String),
    /// A topic's records lack the field asked for.
    #[error("the log's {topic} records have no field {field} (a number, NAME_x|_y|_z of a vector, or NAME_xy)")]
    NoField {
        /// The topic.
        topic: String,
        /// The field.
        field: String,
    },
    /// A pair that is not COLUMN=TOPIC:FIELD.
    #[error("expected COLUMN=TOPIC:FIELD (e.g. torque_com_nm=/soil_resistance:torque_com_nm), found {0:?}")]
    BadPair(String),
    /// No measured row inside the theory's range.
    #[error("the measured abscissae lie outside the log's range")]
    OutsideRange,
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One funnel trial could not be run.
#[derive(Debug, thiserror::Error)]
pub enum TrialRunError {
    /// The generated scene could not be written as RON.
    #[error("{0}: the trial scene cannot be written: {1}")]
    Scene(String, String),
    /// The generated scene is refused (a campaign value the checks let through).
    #[error(transparent)]
    Load(#[from] SceneError),
    /// A file or folder cannot be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The trials' campaign directory cannot be planned, read or run.
    #[error(transparent)]
    Campaign(#[from] PlanError),
    /// The output folder holds the trials of another calibration.
    #[error(
        "{}: the folder holds the trials of another campaign file or trial (its template.ron or campaign.ron differs); give this campaign its own `output`, or remove the folder to start over",
        .0.display()
    )]
    OtherCampaign(PathBuf),
    /// A trial failed (an instability): its id, then the engine's diagnosis.
    #[error("trial {0} failed: {1}")]
    Failed(String, String),
    /// The soil left the funnel but the heap cannot be measured.
    #[error("trial {0}: the heap cannot be measured: {1}")]
    Unmeasurable(String, String),
    /// A trial has no result after its run (a Slurm task cancelled or out of time): its id, where
    /// it stands.
    #[error("trial {0} did not finish ({1}; its log in slurm/ says why): run again to resume it")]
    NotFinished(String, String),
    /// The heap reached the funnel's outlet: the soil on the plate is joined to the soil in the
    /// funnel and its slope is the funnel's, not the soil's.
    #[error("trial {trial}: the heap stands {:.1} mm high, up to the outlet at {:.1} mm: its angle is the funnel's; raise trial.funnel.outlet_height", height * 1e3, outlet * 1e3)]
    Choked {
        /// The trial's id.
        trial: String,
        /// The measured heap's height (m).
        height: f64,
        /// The outlet's height (m).
        outlet: f64,
    },
    /// Another runner holds a trial the search waits for.
    #[error("trial {0} is being run by another runner on this folder; run again once it is done")]
    Busy(String),
}

/// A campaign's outputs cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file cannot be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A material cannot be written as RON.
    #[error("the calibrated material file cannot be written: {0}")]
    Ron(String),
    /// The plot cannot be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// A campaign directory that cannot be planned, run or read.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A file or folder cannot be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The manifest is unreadable.
    #[error("{}: not a campaign manifest: {reason}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// The parser's words.
        reason: String,
    },
    /// The folder holds a campaign already.
    #[error("{} holds a campaign already (its manifest.json): plan into a new folder, or `campaign run` this one", .0.display())]
    Exists(PathBuf),
    /// The template scene (or the copied campaign file) is wrong.
    #[error("{0}")]
    Template(Box<SceneError>),
    /// A parameter's path does not lead to a number of the template.
    #[error("{0}")]
    Path(Box<SceneError>),
    /// A trial scene cannot be written.
    #[error("{}: the trial scene cannot be written: {reason}", path.display())]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// The writer's words.
        reason: String,
    },
    /// A trial's scene is refused (a parameter value outside what the engine accepts).
    #[error("trial {0}: {1}")]
    Trial(String, Box<SceneError>),
    /// No such trial.
    #[error("no trial {0}: the campaign has {1} (0 … {1} − 1)")]
    NoTrial(usize, usize),
    /// A trial's run cannot start.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// A trial's log cannot be written or read.
    #[error("{0}")]
    Log(String),
    /// A campaign's record cannot be archived where asked (another campaign's record is there).
    #[error("cannot archive: {0}")]
    Archive(String),
    /// Verification trials cannot be added now (what is missing, and what to do).
    #[error("cannot verify: {0}")]
    Verify(String),
}
