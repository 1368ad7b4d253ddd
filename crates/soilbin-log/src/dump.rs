//! Particle frames as a LAMMPS text dump, one snapshot a frame in one file: what OVITO, LAMMPS's
//! Python tools and the cross-code scripts in `benches/cross-code/` read. Columns
//! `id type radius x y z speed` (type = material index + 1); `ITEM: TIME` carries the simulated time
//! (as `dump_modify time yes` writes it) and `ITEM: TIMESTEP` the frame's index in the log.

use crate::error::ExportError;
use crate::reader::{decode_particles, Message};
use std::fmt::Write as _;
use std::path::Path;

/// Writes `frames` (`/particles` messages) as one dump file. Returns the number of snapshots.
pub fn write_lammps_dump(path: &Path, frames: &[Message]) -> Result<usize, ExportError> {
    let mut s = String::new();
    for (k, m) in frames.iter().enumerate() {
        let pts = decode_particles(&m.data)?;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &pts {
            for a in 0..3 {
                lo[a] = lo[a].min(f64::from(p[a] - p[3]));
                hi[a] = hi[a].max(f64::from(p[a] + p[3]));
            }
        }
        if pts.is_empty() {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        let _ = write!(
            s,
            "ITEM: TIME\n{}\nITEM: TIMESTEP\n{k}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff\n",
            m.time_s,
            pts.len()
        );
        for a in 0..3 {
            let _ = writeln!(s, "{} {}", lo[a], hi[a]);
        }
        s.push_str("ITEM: ATOMS id type radius x y z speed\n");
        for (i, p) in pts.iter().enumerate() {
            let _ = writeln!(
                s,
                "{} {} {} {} {} {} {}",
                i + 1,
                p[5] as u32 + 1,
                p[3],
                p[0],
                p[1],
                p[2],
                p[4]
            );
        }
    }
    std::fs::write(path, s).map_err(|source| ExportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(frames.len())
}
