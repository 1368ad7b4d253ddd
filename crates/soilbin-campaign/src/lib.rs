//! # soilbin-campaign — runs and campaigns to files
//!
//! The layer where the library objects meet files: a scene run into its MCAP log ([`scene_run`],
//! through the log as a run's sink, [`sink`]), the mechanism alone over a revolution
//! ([`mechanism_run`]), bench measurements against a log's theory ([`compare`]), the plots drawn
//! beside a log ([`plots`]), and the surface-energy calibration campaign ([`calibration`]: the file,
//! the funnel trial generator, the fit and bracket logic with any trial runner, the local executor
//! and the outputs).
//!
//! A calibration campaign with a closure as trial runner, so its logic runs without trials:
//!
//! ```
//! use soilbin_campaign::calibration::{calibrate, Plan, TrialOutcome};
//! let plan = Plan { lab_angles_deg: vec![35.0, 36.0], levels: vec![0.0, 0.5], seeds_per_level: 1,
//!     max_added_levels: 2 };
//! let c = calibrate(&plan, |batch| Ok::<_, std::convert::Infallible>(
//!     batch.iter().map(|r| TrialOutcome::Measured(30.0 + 20.0 * r.surface_energy)).collect()))
//!     .unwrap();
//! assert!((c.surface_energy.0 - 0.275).abs() < 1e-9); // (35.5° − 30°) / 20° per J/m²
//! ```

#![warn(missing_docs)]

pub mod calibration;
pub mod campaign;
pub mod compare;
pub mod error;
pub mod info;
pub mod mechanism_run;
pub mod plots;
pub mod scene_run;
pub mod sink;

pub use calibration::CampaignError;
pub use error::{CompareError, MechanismRunError, PlanError, SetupError, TrialRunError};
pub use scene_run::{open_scene, Outcome, RunOptions, SceneRun, SceneSetup};
pub use sink::McapSink;
