//! # soilbin-scene — the file edge of soilbin
//!
//! Reads what users write or export: RON scene files (`spec/scene-format.md`) and STL meshes from CAD.
//! The engine (`soilbin-dem`) never touches files; this crate turns files into engine objects and
//! reports problems with the file name, line, column and field path, rustc-style.

#![warn(missing_docs)]

pub mod build;
pub mod campaign;
pub mod draw;
pub mod error;
pub mod mechanism;
pub mod schema;
pub mod stl;

pub use build::{build, load, parse, Built, LoadedScene, SceneMechanism, RPM};
pub use error::{locate, SceneError, Seg};
pub use mechanism::{load_mechanism, mechanism_model, LoadedMechanism, MechanismModel};
pub use schema::Scene;
pub use stl::{degenerate_warning, load_stl, GeometryFileError, StlPlacement};
