//! # soilbin-campaign — runs and campaigns to files
//!
//! The layer where the library objects meet files: a scene run into its MCAP log ([`scene_run`],
//! through the log as a run's sink, [`sink`]), the mechanism alone over a revolution
//! ([`mechanism_run`]), bench measurements against a log's theory ([`compare`]), the plots drawn
//! beside a log ([`plots`]), and the surface-energy calibration campaign ([`calibration`]: the file,
//! the funnel trial generator, the fit and bracket logic with any trial runner, the local executor
//! and the outputs).
//!
//! A calibration campaign with a closure as trial runner, so its logic runs without trials: the
//! bracket filled to four levels, the verification's seeds sized for a TOST of power 0.8, and the
//! test passed.
//!
//! ```
//! use soilbin_campaign::calibration::{calibrate, Equivalence, Plan, TrialOutcome};
//! let plan = Plan {
//!     lab_angles_deg: vec![35.0, 36.0, 35.5],
//!     levels: vec![0.0, 0.5],
//!     seeds_per_level: 2,
//!     max_added_levels: 4,
//!     levels_inside: 4,
//!     equivalence: Some(Equivalence { margin_deg: 1.0, alpha: 0.05, power: 0.8, max_seeds: 8 }),
//! };
//! // a "trial": 30° + 20° per J/m², ±0.3° by seed
//! let trial = |g: f64, seed: u64| 30.0 + 20.0 * g + if seed % 2 == 0 { 0.3 } else { -0.3 };
//! let c = calibrate(&plan, |batch| Ok::<_, std::convert::Infallible>(
//!     batch.iter().map(|r| TrialOutcome::Measured(trial(r.surface_energy, r.seed))).collect()))
//!     .unwrap();
//! assert!((c.surface_energy.0 - 0.275).abs() < 1e-9); // (35.5° − 30°) / 20° per J/m²
//! assert_eq!(c.levels().len(), 4);
//! assert!(c.tost.unwrap().equivalent);
//! ```

#![warn(missing_docs)]

pub mod calibration;
pub mod campaign;
pub mod check;
pub mod checkpoints;
pub mod compare;
pub mod error;
pub mod info;
pub mod mechanism_run;
pub mod one_trial;
pub mod plots;
pub mod scene_run;
pub mod sink;
pub mod validation;

pub use calibration::CampaignError;
pub use error::{CompareError, MechanismRunError, PlanError, SetupError, TrialRunError};
pub use scene_run::{open_scene, Outcome, RunOptions, SceneRun, SceneSetup};
pub use sink::McapSink;
/// The flag that stops a run, or a campaign's running trials, cleanly between two steps.
pub use soilbin_cosim::StopFlag;
