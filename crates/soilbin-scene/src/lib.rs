//! # soilbin-scene — the file edge of soilbin
//!
//! Reads what users write or export: STL meshes from CAD now; RON scene files next. The engine
//! (`soilbin-dem`) never touches files; this crate turns files into engine objects and reports
//! problems with the file name and the place in it.

#![warn(missing_docs)]

pub mod stl;

pub use stl::{degenerate_warning, load_stl, GeometryFileError, StlPlacement};
