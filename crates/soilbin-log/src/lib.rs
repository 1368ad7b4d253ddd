//! # soilbin-log — MCAP logs that open in Foxglove
//!
//! The topics of `spec/mcap-topics.md`: particle frames as `foxglove.PointCloud`, geometry as one
//! `foxglove.SceneUpdate` plus `foxglove.FrameTransforms`, numeric series as JSON with a jsonschema (so
//! Foxglove's Plot panel and `replay --csv` read them), metadata records with the scene text. lz4
//! chunks, summary and message index. Log time = publish time = simulated time in nanoseconds.
//!
//! This crate receives plain records; it knows nothing of the engine's internals. Its rooms:
//! [`records`] (what is logged), [`writer`] (the MCAP writer), [`reader`] (summary and messages,
//! damaged logs read up to the damage), [`checkpoint`] (the `/checkpoint` codec), [`csv`] (JSON
//! topics to CSV, CSV tables in), [`vtk`] (particle frames for ParaView), [`dump`] (the same as a LAMMPS dump) and [`plot`] (PNG/SVG).
//!
//! ```
//! use soilbin_log::*;
//! let path = std::env::temp_dir().join(format!("soilbin-log-doc-{}.mcap", std::process::id()));
//! let mut log = LogWriter::create(&path, &RunInfo { scene_name: "doc".into(), ..RunInfo::default() })?;
//! for k in 0..3 {
//!     let t = 0.01 * k as f64;
//!     log.record("/diagnostics", t, &DiagnosticsRecord { time_s: t, step: k, ..Default::default() })?;
//! }
//! log.finish()?;
//! let read = read_messages(&path, &["/diagnostics"])?;
//! assert_eq!(read.messages.len(), 3);
//! assert!(read.damage.is_none());
//! let csv = json_to_csv(&read.messages).unwrap();
//! assert!(csv.starts_with("time_s,"));
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), LogError>(())
//! ```

#![warn(missing_docs)]

pub mod checkpoint;
pub mod csv;
pub mod dump;
pub mod error;
pub mod plot;
pub mod reader;
pub mod records;
pub mod stream;
pub mod vtk;
pub mod vtk_parts;
pub mod writer;

pub use csv::{json_columns, json_to_csv, Column, Table};
pub use dump::write_lammps_dump;
pub use error::{CheckpointError, CsvError, ExportError, FrameError, LogError, PlotError};
pub use reader::{
    decode_cloud, decode_particles, read_messages, read_summary, Cloud, LogSummary, Message,
    Messages,
};
pub use records::{
    json_schema, DiagnosticsRecord, GeometryMesh, MechanismStateRecord, ParticleFrame, Placement,
    ProbeRecord, Record, SoilResistanceRecord, WrenchRecord,
};
pub use vtk::write_vtk;
pub use vtk_parts::write_vtk_parts;
pub use writer::{being_written, LogWriter, RunInfo, CHUNK_BYTES, POINT_STRIDE};
