//! # soilbin-scene — the file edge of soilbin
//!
//! Reads what users write or export: RON scene files (`spec/scene-format.md`) and STL meshes from CAD.
//! The engine (`soilbin-dem`) never touches files; this crate turns files into engine objects and
//! reports problems with the file name, line, column and field path, rustc-style. Its rooms:
//! [`parse`] (RON into the schema, with spans), [`load`] (a scene and its material includes),
//! [`values`] (materials and interactions checked by the engine's rules), [`build`] (checking and
//! building the engine and the mechanism), [`mechanism`] (the mechanism block), [`schema`], [`stl`],
//! [`draw`] (geometry as triangles for the log).
//!
//! A scene run from Rust, here with the records kept in memory:
//!
//! ```
//! use soilbin_cosim::{MemorySink, OutputPlan, Run};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/two-spheres-impact.ron");
//! let scene = soilbin_scene::load(std::path::Path::new(path))?;
//! let built = soilbin_scene::build(&scene)?;
//! let plan = OutputPlan { end: 0.01, frame_every: 1e-3, ..Default::default() };
//! let drive: Box<dyn soilbin_cosim::ArmDrive> = Box::new(soilbin_cosim::NoArm);
//! let mut run = Run::new(built.sim, drive, MemorySink::default(), plan);
//! run.run_to_end(&mut |_| {}).expect("two spheres collide stably");
//! let (done, _) = run.finish();
//! assert!((done.report.time - 0.01).abs() < 1e-5);
//! assert_eq!(done.sink.frames.len(), 11);
//! # Ok::<(), soilbin_scene::SceneError>(())
//! ```

#![warn(missing_docs)]

/// The git commit this soilbin was built from (12 hex digits), when it was built from a checkout
/// (`build.rs`): recorded in trial logs, manifests and calibrated materials.
pub const GIT_COMMIT: Option<&str> = option_env!("SOILBIN_GIT_COMMIT");

pub mod brackets;
pub mod build;
pub mod draw;
pub mod error;
pub mod files;
pub mod lammps;
pub mod load;
pub mod machine;
pub mod mechanism;
pub mod parse;
pub mod paths;
pub mod schema;
pub mod stl;
pub mod values;

pub use build::{build, check_probes, prepare, Built, Prepared, SceneMechanism, TwoWaySetup, RPM};
pub use error::{locate, SceneError, Seg};
pub use load::{include_warnings, load, parse_expanded, LoadedScene};
pub use mechanism::{load_mechanism, mechanism_model, LoadedMechanism, MechanismModel};
pub use parse::{parse, parse_as};
pub use schema::Scene;
pub use stl::{degenerate_warning, load_stl, GeometryFileError, StlPlacement};
