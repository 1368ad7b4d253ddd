//! # soilbin-cosim — the mechanism in the soil, and runs
//!
//! A run as a library object ([`run`]): the engine, what drives the arm ([`drive`]: nothing, the
//! analytic kinematics, or the rapier multibody loaded by the particles through [`coupling`]), the
//! records that fall due and the [`sink`] they go to, checkpoints and a stop flag. The mechanism's
//! plane in the world ([`frame`]), the arm moved through the particles and the soil's resistance on it
//! in the mechanism's axes ([`arm`]). The angle-of-repose measurement ([`repose`]) and the funnel
//! trial with the spec's stopping rule ([`trial`]). No file formats: a sink decides what a record
//! becomes.
//!
//! ```
//! use glam::DVec3;
//! use soilbin_cosim::{MemorySink, NoArm, OutputPlan, Run};
//! use soilbin_dem::*;
//! let mut mats = MaterialSet::new();
//! let soil = mats.add("soil", Material::from_shear(2650.0, 1.0e7, 0.3)?)?;
//! mats.set_interaction(soil, soil, Interaction { restitution: 0.5, static_friction: 0.5,
//!     rolling_friction: 0.1, surface_energy: 0.0 })?;
//! let sim = SimulationBuilder::new(mats)
//!     .gravity(DVec3::new(0.0, 0.0, -9.81))
//!     .wall(Wall::fixed("floor", Plane::new(DVec3::ZERO, DVec3::Z), soil))
//!     .particle(ParticleSpec::at_rest(soil, 2.5e-3, DVec3::new(0.0, 0.0, 3e-3)))
//!     .build()?;
//! let plan = OutputPlan { end: 0.01, series_every: Some(1e-3), frame_every: 5e-3, ..Default::default() };
//! let mut run = Run::new(sim, Box::new(NoArm), MemorySink::default(), plan);
//! run.run_to_end(&mut |_| {}).unwrap();
//! let (done, last_records) = run.finish();
//! assert!(last_records.is_ok());
//! let times: Vec<f64> = done.sink.diagnostics.iter().map(|d| d.time).collect();
//! assert_eq!(times[0], 0.0);                          // the state it starts from
//! assert!(times.windows(2).all(|w| w[1] - w[0] < 1.1e-3)); // every millisecond, to the step
//! assert_eq!(times.last(), Some(&done.report.time));   // and the state it ends in
//! assert_eq!(done.sink.checkpoints, vec![done.report.time]); // one checkpoint: the final one
//! # Ok::<(), DemError>(())
//! ```

#![warn(missing_docs)]

pub mod arm;
pub mod checkpoint;
pub mod claws;
pub mod coupling;
pub mod drive;
pub mod error;
pub mod frame;
pub mod repose;
pub mod rest;
pub mod run;
pub mod sink;
pub mod trial;

pub use arm::{ArmState, KinematicArm};
pub use checkpoint::{DriveState, RunState, RunStateRef};
pub use claws::{arm_wrench, ArmClaws};
pub use drive::{ArmDrive, KinematicDrive, NoArm, TwoWayDrive};
pub use error::{CosimError, DriveError, RunError, SinkError};
pub use frame::{ArmPoints, MechanismFrame, SoilResistance};
pub use rest::{RestRule, RestState};
pub use run::{
    EngineTime, Extremes, Finished, OutputPlan, Progress, ResistancePeaks, Run, RunReport, StopFlag,
};
pub use sink::{DiagnosticsSample, MemorySink, ProbeSample, Sink};
