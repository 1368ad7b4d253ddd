//! Particle frames for ParaView: VTK PolyData files, one a frame, and a `.pvd` time series.

use crate::error::ExportError;
use crate::reader::{decode_cloud, decode_particles, Message};
use std::path::{Path, PathBuf};

/// Writes particle frames as VTK PolyData (`frame_NNNNN.vtp`, ASCII) plus `particles.pvd` (a
/// ParaView time series) into `dir`. Returns the number of frames.
pub fn write_vtk(dir: &Path, frames: &[Message]) -> Result<usize, ExportError> {
    let io = |path: PathBuf| move |source| ExportError::Io { path, source };
    std::fs::create_dir_all(dir).map_err(io(dir.to_path_buf()))?;
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (k, m) in frames.iter().enumerate() {
        let pts = decode_particles(&m.data)?;
        let cloud = decode_cloud(&m.data)?;
        let name = format!("frame_{k:05}.vtp");
        let mut s = String::with_capacity(pts.len() * 64);
        s.push_str(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\">\n<PolyData>\n",
        );
        s.push_str(&format!(
            "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
            pts.len()
        ));
        s.push_str("<PointData Scalars=\"radius\">\n");
        for (label, idx) in [("radius", 3), ("speed", 4), ("material", 5)] {
            s.push_str(&format!(
                "<DataArray type=\"Float32\" Name=\"{label}\" format=\"ascii\">\n"
            ));
            for p in &pts {
                s.push_str(&format!("{} ", p[idx]));
            }
            s.push_str("\n</DataArray>\n");
        }
        vectors_and_ids(&mut s, &cloud);
        s.push_str("</PointData>\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n");
        for p in &pts {
            s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
        }
        s.push_str("</DataArray>\n</Points>\n</Piece>\n</PolyData>\n</VTKFile>\n");
        std::fs::write(dir.join(&name), s).map_err(io(dir.join(&name)))?;
        pvd.push_str(&format!(
            "<DataSet timestep=\"{}\" file=\"{name}\"/>\n",
            m.time_s
        ));
    }
    pvd.push_str("</Collection>\n</VTKFile>\n");
    std::fs::write(dir.join("particles.pvd"), pvd).map_err(io(dir.join("particles.pvd")))?;
    Ok(frames.len())
}

/// The velocity vectors (for ParaView's glyphs) and the stable ids, where the frame carries them
/// (logs written before they were added carry neither; their ids are the point order).
fn vectors_and_ids(s: &mut String, cloud: &crate::reader::Cloud) {
    let n = cloud.len();
    if let (Some(x), Some(y), Some(z)) =
        (cloud.offset("vx"), cloud.offset("vy"), cloud.offset("vz"))
    {
        s.push_str(
            "<DataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        );
        for i in 0..n {
            let v = [x, y, z].map(|o| f32::from_le_bytes(cloud.word(i, o)));
            s.push_str(&format!("{} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("</DataArray>\n");
    }
    s.push_str("<DataArray type=\"UInt32\" Name=\"id\" format=\"ascii\">\n");
    let id = cloud.offset("id");
    for i in 0..n {
        let v = id
            .map(|o| u32::from_le_bytes(cloud.word(i, o)))
            .unwrap_or(i as u32);
        s.push_str(&format!("{v} "));
    }
    s.push_str("\n</DataArray>\n");
}
