//! STL import (ASCII or binary, through `stl_io`) into a [`TriangleMesh`] in the wall's body frame.
//!
//! Vertices are read as the file stores them (f32), then scaled (CAD files are often in mm: scale
//! 0.001), rotated and offset into the body frame in f64: x_body = R (s x_file) + offset. Exact
//! duplicate vertices are merged, degenerate triangles dropped and counted.

use glam::{DQuat, DVec3};
use soilbin_dem::{MeshReport, TriangleMesh};
use std::fmt;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

/// How file coordinates map to the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StlPlacement {
    /// Scale factor from file units to metres (0.001 for a file in mm).
    pub scale: f64,
    /// Rotation applied after scaling.
    pub rotation: DQuat,
    /// Offset added last (m).
    pub offset: DVec3,
}

impl Default for StlPlacement {
    fn default() -> Self {
        StlPlacement {
            scale: 1.0,
            rotation: DQuat::IDENTITY,
            offset: DVec3::ZERO,
        }
    }
}

/// A mesh file that could not be used.
#[derive(Debug)]
pub struct GeometryFileError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong, in words.
    pub reason: String,
}

impl fmt::Display for GeometryFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "mesh file {}: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for GeometryFileError {}

/// Reads an STL file into a mesh. The report counts the degenerate triangles dropped; a caller shows
/// [`degenerate_warning`] when that is not zero.
pub fn load_stl(
    path: &Path,
    placement: StlPlacement,
) -> Result<(TriangleMesh, MeshReport), GeometryFileError> {
    let err = |reason: String| GeometryFileError {
        path: path.to_path_buf(),
        reason,
    };
    if !(placement.scale > 0.0 && placement.scale.is_finite()) {
        return Err(err(format!(
            "scale {} must be positive and finite",
            placement.scale
        )));
    }
    // a binary STL is 84 + 50 bytes a triangle: 4 GiB is 86 million triangles
    crate::files::check_regular(path, 4 << 30).map_err(|e| err(format!("cannot open it: {e}")))?;
    let file = File::open(path).map_err(|e| err(format!("cannot open it: {e}")))?;
    let mut reader = BufReader::new(file);
    let stl = stl_io::read_stl(&mut reader)
        .map_err(|e| err(format!("not a readable ASCII or binary STL: {e}")))?;
    if stl.faces.is_empty() {
        return Err(err("it holds no triangle".into()));
    }
    let vertices: Vec<DVec3> = stl
        .vertices
        .iter()
        .map(|v| {
            let x = DVec3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64);
            placement.rotation * (placement.scale * x) + placement.offset
        })
        .collect();
    if let Some(k) = vertices.iter().position(|v| !v.is_finite()) {
        return Err(err(format!("vertex {k} has a non-finite coordinate")));
    }
    let indices: Vec<[u32; 3]> = stl
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    TriangleMesh::new(vertices, indices).map_err(|e| err(e.to_string()))
}

/// The warning to show when degenerate triangles were dropped, or `None`.
pub fn degenerate_warning(path: &Path, report: &MeshReport) -> Option<String> {
    (report.degenerate_dropped > 0).then(|| {
        format!(
            "mesh file {}: dropped {} degenerate (zero-area) triangle{} of {}",
            path.display(),
            report.degenerate_dropped,
            if report.degenerate_dropped == 1 {
                ""
            } else {
                "s"
            },
            report.input_triangles
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn temp(name: &str, bytes: &[u8]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("soilbin-stl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::File::create(&p).unwrap().write_all(bytes).unwrap();
        p
    }

    const ASCII: &str = "solid plate
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 10 0 0
  vertex 10 10 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 10 10 0
  vertex 0 10 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 5 5 0
  vertex 10 10 0
 endloop
endfacet
endsolid plate
";

    #[test]
    fn ascii_in_mm_scaled_and_degenerate_counted() {
        let p = temp("plate.stl", ASCII.as_bytes());
        let placement = StlPlacement {
            scale: 1e-3,
            offset: DVec3::new(0.0, 0.0, 0.05),
            ..Default::default()
        };
        let (mesh, rep) = load_stl(&p, placement).unwrap();
        assert_eq!(rep.input_triangles, 3);
        assert_eq!(rep.degenerate_dropped, 1, "the colinear facet");
        assert_eq!(mesh.len(), 2);
        assert!(mesh
            .vertices()
            .iter()
            .any(|v| (*v - DVec3::new(0.01, 0.01, 0.05)).length() < 1e-12));
        let w = degenerate_warning(&p, &rep).unwrap();
        assert!(
            w.contains("dropped 1 degenerate") && w.contains("plate.stl"),
            "{w}"
        );
    }

    #[test]
    fn binary_round_trip() {
        let tri = stl_io::Triangle {
            normal: stl_io::Normal::new([0.0, 0.0, 1.0]),
            vertices: [
                stl_io::Vertex::new([0.0, 0.0, 0.0]),
                stl_io::Vertex::new([1.0, 0.0, 0.0]),
                stl_io::Vertex::new([0.0, 1.0, 0.0]),
            ],
        };
        let mut bytes = Vec::new();
        stl_io::write_stl(&mut bytes, [tri].iter()).unwrap();
        let p = temp("tri.stl", &bytes);
        let (mesh, rep) = load_stl(&p, StlPlacement::default()).unwrap();
        assert_eq!((mesh.len(), rep.degenerate_dropped), (1, 0));
    }

    #[test]
    fn missing_and_malformed_files_name_the_file() {
        let e = load_stl(Path::new("/nonexistent/arm.stl"), StlPlacement::default()).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("/nonexistent/arm.stl") && msg.contains("cannot open"),
            "{msg}"
        );
        let p = temp(
            "bad.stl",
            b"solid x\nfacet normal 0 0 1\n outer loop\n  vertex 0 0\n",
        );
        let msg = load_stl(&p, StlPlacement::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("bad.stl") && msg.contains("STL"), "{msg}");
    }
}
