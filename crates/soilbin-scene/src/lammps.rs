//! Particles from another DEM code's files, so that soilbin and LAMMPS (or LIGGGHTS) start from the
//! very same bed: a LAMMPS data file (`atom_style sphere` or LIGGGHTS `granular`: `Atoms` rows
//! `id type diameter density x y z [ix iy iz]`, optional `Velocities` rows `id vx vy vz wx wy wz`)
//! or the last snapshot of a LAMMPS text dump whose `ITEM: ATOMS` header names its columns (`x y z`
//! or `xu yu zu`, `radius` or `diameter`, optionally `vx vy vz` and `omegax omegay omegaz`). Units
//! are SI (`units si`). Rows are returned in the file's order.

use glam::DVec3;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// Which kind of file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParticleFileFormat {
    /// A LAMMPS data file (`read_data`, `write_data`, the peers' `make_bed.py`).
    LammpsData,
    /// A LAMMPS text dump (`dump custom`, `write_dump`): its last snapshot.
    LammpsDump,
}

/// One particle as the file gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FileParticle {
    /// Radius (m).
    pub radius: f64,
    /// Density (kg/m³), when the file gives one.
    pub density: Option<f64>,
    /// Centre (m).
    pub position: DVec3,
    /// Velocity (m/s), zero when the file has none.
    pub velocity: DVec3,
    /// Angular velocity (rad/s), zero when the file has none.
    pub angular_velocity: DVec3,
}

/// A particle file that cannot be used: the file, the line (0 when it is about the whole file) and
/// what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleFileError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, 0 when the error is not at one line.
    pub line: usize,
    /// What was wrong.
    pub reason: String,
}

impl fmt::Display for ParticleFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "particle file {}: {}", self.path.display(), self.reason)
        } else {
            write!(
                f,
                "particle file {}:{}: {}",
                self.path.display(),
                self.line,
                self.reason
            )
        }
    }
}

impl std::error::Error for ParticleFileError {}

/// Reads the particles of `path`.
pub fn read_particle_file(
    path: &Path,
    format: ParticleFileFormat,
) -> Result<Vec<FileParticle>, ParticleFileError> {
    let text = crate::files::read_text(path).map_err(|e| ParticleFileError {
        path: path.to_path_buf(),
        line: 0,
        reason: format!("cannot be read: {e}"),
    })?;
    let err = |line: usize, reason: String| ParticleFileError {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let out = match format {
        ParticleFileFormat::LammpsData => parse_data(&text),
        ParticleFileFormat::LammpsDump => parse_dump(&text),
    }
    .map_err(|(line, reason)| err(line, reason))?;
    if out.is_empty() {
        return Err(err(0, "holds no particles".into()));
    }
    Ok(out)
}

type Parsed = Result<Vec<FileParticle>, (usize, String)>;

fn numbers(line: &str, n: usize, what: &str, at: usize) -> Result<Vec<f64>, (usize, String)> {
    let body = line.split('#').next().unwrap_or("");
    let v: Result<Vec<f64>, _> = body.split_whitespace().map(str::parse::<f64>).collect();
    match v {
        Ok(v) if v.len() >= n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err((
            at,
            format!(
                "expected {what} ({n} finite numbers), found `{}`",
                line.trim()
            ),
        )),
    }
}

/// The data file's sections: `Atoms` and `Velocities`, by atom id.
fn parse_data(text: &str) -> Parsed {
    let mut declared = None;
    let mut section = "";
    let mut atoms: Vec<(u64, FileParticle)> = Vec::new();
    let mut vel: HashMap<u64, (DVec3, DVec3)> = HashMap::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let at = k + 1;
        let t = line.split('#').next().unwrap_or("").trim();
        if t.is_empty() {
            continue;
        }
        let first = t.split_whitespace().next().unwrap_or("");
        if first.parse::<f64>().is_err() {
            section = first;
            continue;
        }
        match section {
            "" if t.ends_with(" atoms") => {
                declared = first.parse::<usize>().ok().map(|n| (n, at));
            }
            "Atoms" => {
                let f = numbers(t, 7, "id type diameter density x y z", at)?;
                if f[2] <= 0.0 || f[3] <= 0.0 {
                    return Err((
                        at,
                        format!(
                            "expected a positive diameter and density, found {} and {}",
                            f[2], f[3]
                        ),
                    ));
                }
                atoms.push((
                    f[0] as u64,
                    FileParticle {
                        radius: 0.5 * f[2],
                        density: Some(f[3]),
                        position: DVec3::new(f[4], f[5], f[6]),
                        velocity: DVec3::ZERO,
                        angular_velocity: DVec3::ZERO,
                    },
                ));
            }
            "Velocities" => {
                let f = numbers(t, 7, "id vx vy vz wx wy wz", at)?;
                vel.insert(
                    f[0] as u64,
                    (DVec3::new(f[1], f[2], f[3]), DVec3::new(f[4], f[5], f[6])),
                );
            }
            _ => {}
        }
    }
    if let Some((n, at)) = declared {
        if n != atoms.len() {
            return Err((
                at,
                format!(
                    "the header declares {n} atoms, the Atoms section holds {}",
                    atoms.len()
                ),
            ));
        }
    }
    Ok(atoms
        .into_iter()
        .map(|(id, mut p)| {
            if let Some((v, w)) = vel.get(&id) {
                p.velocity = *v;
                p.angular_velocity = *w;
            }
            p
        })
        .collect())
}

/// The columns a dump must or may give, by header name.
struct DumpColumns {
    position: [usize; 3],
    radius: (usize, f64),
    velocity: Option<[usize; 3]>,
    omega: Option<[usize; 3]>,
}

fn dump_columns(names: &[&str], at: usize) -> Result<DumpColumns, (usize, String)> {
    let find = |n: &str| names.iter().position(|c| *c == n);
    let three = |a: &str, b: &str, c: &str| Some([find(a)?, find(b)?, find(c)?]);
    let position = three("x", "y", "z")
        .or_else(|| three("xu", "yu", "zu"))
        .ok_or((
            at,
            "expected columns x y z (or xu yu zu; scaled xs ys zs are not read)".to_string(),
        ))?;
    let radius = find("radius")
        .map(|c| (c, 1.0))
        .or_else(|| find("diameter").map(|c| (c, 0.5)))
        .ok_or((at, "expected a radius or diameter column".to_string()))?;
    Ok(DumpColumns {
        position,
        radius,
        velocity: three("vx", "vy", "vz"),
        omega: three("omegax", "omegay", "omegaz"),
    })
}

/// The last snapshot of a text dump.
fn parse_dump(text: &str) -> Parsed {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .rposition(|l| l.starts_with("ITEM: TIMESTEP"))
        .ok_or((
            0,
            "expected a LAMMPS text dump (no `ITEM: TIMESTEP` line)".to_string(),
        ))?;
    let mut n = None;
    let mut k = start;
    while k < lines.len() {
        let l = lines[k];
        if l.starts_with("ITEM: NUMBER OF ATOMS") {
            let v = lines
                .get(k + 1)
                .and_then(|s| s.trim().parse::<usize>().ok());
            n = Some(v.ok_or((k + 2, "expected the number of atoms".to_string()))?);
        }
        if let Some(h) = l.strip_prefix("ITEM: ATOMS") {
            let names: Vec<&str> = h.split_whitespace().collect();
            let cols = dump_columns(&names, k + 1)?;
            let n = n.ok_or((
                k + 1,
                "expected ITEM: NUMBER OF ATOMS before ITEM: ATOMS".to_string(),
            ))?;
            let rows = &lines[k + 1..];
            if rows.len() < n {
                return Err((
                    lines.len(),
                    format!(
                        "the snapshot declares {n} atoms, the file holds {} rows",
                        rows.len()
                    ),
                ));
            }
            let mut out = Vec::with_capacity(n);
            for (j, row) in rows[..n].iter().enumerate() {
                let f = numbers(
                    row,
                    names.len(),
                    &format!("the columns `{}`", names.join(" ")),
                    k + 2 + j,
                )?;
                let v3 = |c: [usize; 3]| DVec3::new(f[c[0]], f[c[1]], f[c[2]]);
                let radius = f[cols.radius.0] * cols.radius.1;
                if radius <= 0.0 {
                    return Err((
                        k + 2 + j,
                        format!("expected a positive radius, found {radius}"),
                    ));
                }
                out.push(FileParticle {
                    radius,
                    density: None,
                    position: v3(cols.position),
                    velocity: cols.velocity.map(v3).unwrap_or(DVec3::ZERO),
                    angular_velocity: cols.omega.map(v3).unwrap_or(DVec3::ZERO),
                });
            }
            return Ok(out);
        }
        k += 1;
    }
    Err((
        start + 1,
        "the last snapshot has no ITEM: ATOMS section".to_string(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_file_atoms_and_velocities_by_id() {
        let text = "title\n\n2 atoms\n1 atom types\n\n0 1 xlo xhi\n\nAtoms # sphere\n\n\
                    2 1 0.005 2650 0.1 0.2 0.3 0 0 0\n1 1 0.004 2650.0 0.01 0.02 0.03\n\n\
                    Velocities\n\n1 1 2 3 4 5 6\n";
        let p = parse_data(text).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].radius, 0.0025);
        assert_eq!(p[0].position, DVec3::new(0.1, 0.2, 0.3));
        assert_eq!(p[0].velocity, DVec3::ZERO);
        assert_eq!(p[1].density, Some(2650.0));
        assert_eq!(p[1].velocity, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(p[1].angular_velocity, DVec3::new(4.0, 5.0, 6.0));
    }

    #[test]
    fn data_file_errors_name_the_line() {
        let short = "t\n\n1 atoms\n\nAtoms\n\n1 1 0.005 2650 0.1\n";
        let (line, why) = parse_data(short).unwrap_err();
        assert_eq!(line, 7);
        assert!(why.contains("id type diameter density x y z"), "{why}");
        let count = "t\n\n3 atoms\n\nAtoms\n\n1 1 0.005 2650 0.1 0.2 0.3\n";
        let (line, why) = parse_data(count).unwrap_err();
        assert_eq!(line, 3);
        assert!(
            why.contains("declares 3 atoms") && why.contains("holds 1"),
            "{why}"
        );
    }

    #[test]
    fn dump_reads_its_last_snapshot_by_column_name() {
        let snap = |t: u32, z: f64| {
            format!(
                "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n\
                 ITEM: ATOMS id type x y z radius vx vy vz\n1 1 0.1 0.2 {z} 0.0025 0 0 -1\n2 1 0.3 0.2 {z} 0.002 0 0 0\n"
            )
        };
        let text = snap(0, 0.5) + &snap(100, 0.05);
        let p = parse_dump(&text).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].position, DVec3::new(0.1, 0.2, 0.05));
        assert_eq!(p[0].velocity, DVec3::new(0.0, 0.0, -1.0));
        assert_eq!(p[1].radius, 0.002);
        assert_eq!(p[1].density, None);
        let scaled = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id xs ys zs radius\n1 0 0 0 1\n";
        let (line, why) = parse_dump(scaled).unwrap_err();
        assert_eq!(line, 5);
        assert!(why.contains("x y z"), "{why}");
    }
}
